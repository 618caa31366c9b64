"""`freqscoot diagnose`: JSON contract, PDF, one-line errors for bad input."""

import argparse
import json
import tomllib

import numpy as np
import pytest

from freqscoot.diagnosis.cli import add_parser
from freqscoot.diagnosis.generator import hidden_effect_run, write_run
from freqscoot.errors import FreqscootError


def _parse(argv):
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="command")
    add_parser(sub)
    return ap.parse_args(["diagnose", *argv])


@pytest.fixture(scope="module")
def run_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    # 60 s, the generator's length: at 30 s the mode's peak does not pass the detector on half A
    # (the split-half check, acceptance.holdout_gain)
    sr = hidden_effect_run(2, "unmodelled_mode")
    csv, _ = write_run(sr, d / "RUN.csv")
    return csv, sr


def test_json_contract_and_report(run_csv, tmp_path):
    csv, sr = run_csv
    out, pdf = tmp_path / "d.json", tmp_path / "d.pdf"
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh", "--json", str(out), "--report", str(pdf)])
    args.func(args)
    res = json.loads(out.read_text())
    assert set(res["road"]) == {"class", "gd_n0", "waviness", "class_gd_n0", "class_note"}
    assert set(res["error_db"]) >= {"before", "after", "per_channel"}
    assert res["gain_db"] == pytest.approx(res["error_db"]["before"] - res["error_db"]["after"])
    for f in res["findings"]:
        assert set(f) >= {"cause", "channels", "frequency_hz", "evidence"}
    for e in res["extensions"]:
        assert set(e) >= {"name", "cause", "parameters", "gain_db"}
    assert "unmodelled_mode" in [f["cause"] for f in res["findings"]]
    assert res["config"] == "paper-2.5bar-23kmh" and isinstance(res["data_notes"], list)
    assert pdf.read_bytes()[:4] == b"%PDF"
    # Bookmarked: the summary, a page per channel, a page per finding (in acceptance order).
    from pypdf import PdfReader

    reader = PdfReader(pdf)
    outline = [x for x in reader.outline]
    tops = [x.title for x in outline if not isinstance(x, list)]
    assert tops == ["Summary", "Channels", "Findings"]
    kids = [x for x in outline if isinstance(x, list)]
    assert [k.title for k in kids[0]] == list(res["error_db"]["per_channel"])
    assert [k.title for k in kids[1]] == [f"{i + 1}. {f['cause']}" for i, f in enumerate(res["findings"])]
    assert len(reader.pages) == 1 + len(kids[0]) + len(kids[1])


def test_spectra_csv_holds_what_the_error_figure_is_computed_from(run_csv, tmp_path):
    # The CSV's measured and model columns give back the JSON's error figures (mean |dB|, df/f
    # weighted, clipped at 30 dB) per channel, before and after; the interval brackets the estimate.
    import numpy as np

    csv, sr = run_csv
    out, spec = tmp_path / "d.json", tmp_path / "d.csv"
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh", "--json", str(out), "--spectra", str(spec)])
    args.func(args)
    res = json.loads(out.read_text())
    a = np.genfromtxt(spec, delimiter=",", names=True)
    f = a["frequency_hz"]
    assert res["band_hz"][0] <= f[0] and f[-1] <= res["band_hz"][1]
    w = np.gradient(f) / f
    for c, e in res["error_db"]["per_channel"].items():
        S = a[f"{c}_measured_m2_s4_per_hz"]
        assert np.all(a[f"{c}_measured_lo95"] < S) and np.all(S < a[f"{c}_measured_hi95"])
        for when in ("before", "after"):
            r = np.minimum(np.abs(10 * np.log10(S / a[f"{c}_model_{when}"])), 30.0)
            assert np.sum(w * r) / np.sum(w) == pytest.approx(e[when], abs=0.01), (c, when)


def test_spectra_csv_is_for_one_run(run_csv, tmp_path):
    from freqscoot.errors import FreqscootError

    csv, _ = run_csv
    args = _parse([str(csv), str(csv), "--json", str(tmp_path / "j.json"), "--spectra", str(tmp_path / "s.csv")])
    with pytest.raises(FreqscootError, match="--spectra = .*is for one run"):
        args.func(args)


def test_data_notes_reach_the_json_and_stderr(run_csv, tmp_path, capsys):
    """A gravity offset is removed *and said* (issue #4 item 2), not only inside read_run."""
    csv, _ = run_csv
    lines = csv.read_text().splitlines()
    col = lines[0].split(",").index("deck")
    shifted = [lines[0]] + [",".join(str(float(v) + 9.81) if i == col else v for i, v in enumerate(r.split(",")))
                            for r in lines[1:]]
    g = tmp_path / "grav.csv"
    g.write_text("\n".join(shifted) + "\n")
    g.with_suffix(".toml").write_text(csv.with_suffix(".toml").read_text())
    out = tmp_path / "g.json"
    args = _parse([str(g), "--json", str(out)])
    args.func(args)
    notes = json.loads(out.read_text())["data_notes"]
    assert any("deck" in n and "offset" in n for n in notes)
    assert "note: deck" in capsys.readouterr().err


@pytest.mark.parametrize("argv, field", [
    (["{csv}", "--config", "no-such-case", "--json", "{tmp}/o.json"], "config"),
    (["{csv}", "--json", "{csv}"], "--json"),
    (["{tmp}/missing.csv", "--json", "{tmp}/o.json"], "path"),
    (["{csv}", "--json", "{tmp}/o.json", "--report", "{meta}"], "--report"),
    (["{csv}", "--json", "{tmp}/o.json", "--resolution", "0"], "--resolution"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmin", "-1"], "--fmin"),     # named the band (fuzz, session 12)
    # A NaN or reversed band was blamed on the run's sample rate (fuzz, session 12).
    (["{csv}", "--json", "{tmp}/o.json", "--fmin", "nan"], "--fmin"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmax", "nan"], "--fmax"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmax", "0.5"], "--fmax"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmin", "50", "--fmax", "20"], "--fmax"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmin", "200"], "--fmin"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmax", "5000"], "--fmax"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmax", "100", "--fs", "200"], "--fmax"),   # the default's value, given
    # A rate too low for the band names --fs (it named resolution_hz or the band the user never gave).
    (["{csv}", "--json", "{tmp}/o.json", "--fs", "0.198"], "--fs"),
    (["{csv}", "--json", "{tmp}/o.json", "--fs", "5"], "--fs"),
    (["{csv}", "{csv2}", "--json", "{tmp}/o.json", "--fs", "5"], "--fs"),
    # A band too narrow for the resolution was blamed on the run's rate, with a rate that would not
    # have helped ("sample rate ... 1000 Hz is too low ... 2e+03 Hz or more gives them"; session 14).
    (["{csv}", "--json", "{tmp}/o.json", "--resolution", "50"], "--resolution"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmin", "1", "--fmax", "2", "--resolution", "1"], "--resolution"),
    (["{csv}", "--json", "{tmp}/o.json", "--fmin", "1", "--fmax", "2"], "--fmax"),
])
def test_bad_input_one_line(run_csv, tmp_path, argv, field):
    csv, _ = run_csv
    csv2 = tmp_path / "second.csv"
    csv2.write_text(csv.read_text())
    csv2.with_suffix(".toml").write_text(csv.with_suffix(".toml").read_text())
    fill = {"csv": str(csv), "csv2": str(csv2), "meta": str(csv.with_suffix(".toml")), "tmp": str(tmp_path)}
    args = _parse([a.format(**fill) for a in argv])
    with pytest.raises(FreqscootError) as exc:
        args.func(args)
    assert exc.value.field == field and "\n" not in str(exc.value)
    if "Welch bins" in str(exc.value) and field != "--fs":
        # A band too narrow: the advice is a finer --resolution or a wider band, not a faster rate.
        assert "is too low" not in str(exc.value) and "give --resolution" in str(exc.value)


def test_low_rate_check_agrees_with_the_spectra():
    """The CLI's rate check refuses exactly the rates whose capped default band holds fewer than the
    16 bins measured_spectra needs (no rate passes the check and then fails in the fit)."""
    import argparse

    from freqscoot.diagnosis.cli import _check_rate
    from freqscoot.diagnosis.spectra import BAND_HZ, measured_spectra
    args = argparse.Namespace(fmax=None)
    x = {"deck": np.random.default_rng(0).standard_normal(4096)}
    for fs in (5.0, 12.0, 16.0, 16.5, 17.0, 18.0, 40.0):    # refused up to 16.x Hz at 0.5 Hz bins
        try:
            _check_rate(args, fs, BAND_HZ, 0.5)
            refused = False
        except FreqscootError as e:
            refused = True
            assert e.field == "--fs" and "16 Welch bins" in str(e)
        try:
            measured_spectra(x, fs, resolution_hz=0.5)
            fails = False
        except FreqscootError:
            fails = True
        assert refused == fails, fs


def test_no_channel_mapped(tmp_path):
    from freqscoot.diagnosis.spectra import measured_spectra
    with pytest.raises(FreqscootError, match="no channel"):
        measured_spectra({"seat": [0.0] * 4000}, 1000.0)


def test_band_above_0_4_fs_refused_only_the_default_capped():
    from freqscoot.diagnosis.spectra import BAND_HZ, measured_spectra
    x = {"deck": np.random.default_rng(0).standard_normal(8000)}
    with pytest.raises(FreqscootError, match=r"^band = \(1\.0, 5000\.0\): .*<= 0\.4·fs = 80 Hz$"):
        measured_spectra(x, 200.0, band=(1.0, 5000.0))
    assert measured_spectra(x, 200.0).band == (BAND_HZ[0], 80.0)           # the default serves a 200 Hz run
    assert measured_spectra(x, 200.0, band=(1.0, 80.0)).band == (1.0, 80.0)


def test_report_pages_name_the_run(run_csv, tmp_path, monkeypatch):
    import freqscoot.diagnosis.report as report
    csv, _ = run_csv
    seen = []
    monkeypatch.setattr(report, "write_report", lambda d, path, run=None: seen.append((path, run)))
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh", "--json", str(tmp_path / "d.json"),
                   "--report", str(tmp_path / "d.pdf")])
    args.func(args)
    assert seen == [(str(tmp_path / "d.pdf"), csv.name)]


def test_any_one_output_is_enough_and_none_is_refused(run_csv, tmp_path):
    from freqscoot.errors import FreqscootError

    csv, _ = run_csv
    pdf = tmp_path / "only.pdf"
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh", "--report", str(pdf)])
    args.func(args)
    assert pdf.read_bytes()[:4] == b"%PDF" and not list(tmp_path.glob("*.json"))
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh"])
    with pytest.raises(FreqscootError, match="give at least one output: --json OUT.json, --report OUT.pdf or --spectra"):
        args.func(args)


def test_bound_lines_state_the_low_band_bounds():
    from freqscoot.diagnosis.report import bound_lines

    ev = {"gyro_leak_bound": {"handlebar": {"term_over_gyro_bound": 403.0, "margin": 2.0}},
          "rider_force": {"handlebar": {"rms_N": 150.0, "at": "handlebar"}}, "rider_force_bound_N": 260.0,
          "corner_interval_95_hz": {"handlebar": [1.19, 4.0]}}
    lines = bound_lines(ev)
    assert len(lines) == 3 and "403× the most gravity could leak" in lines[0] and "150 N rms at the handlebar" in lines[1]
    assert "accepted up to 368 N" in lines[1] and "1.19-4.00 Hz" in lines[2]
    assert bound_lines({}) == []


def test_summary_page_and_stderr_say_the_operating_point_and_the_road_class(run_csv, tmp_path, capsys):
    # The report's summary said only "Model: paper-2.5bar-23kmh": a user who assumed 12 km/h read the
    # case's 23 km/h there and could not find the speed, pressure or rider mass the run was diagnosed at.
    from pypdf import PdfReader

    csv, sr = run_csv
    op = tomllib.loads(csv.with_suffix(".toml").read_text())
    out, pdf = tmp_path / "d.json", tmp_path / "d.pdf"
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh", "--json", str(out), "--report", str(pdf)])
    args.func(args)
    res = json.loads(out.read_text())
    at = (f"paper-2.5bar-23kmh at {op['speed_kmh']:g} km/h, {op['tire_pressure_bar']:g} bar, "
          f"{op['rider_mass_kg']:g} kg")
    page = " ".join(PdfReader(pdf).pages[0].extract_text().split())
    assert at in page and "gave them); band 1" in page
    from freqscoot.diagnosis.report import findings_text      # wrapped as the Data lines are, not cut at the edge

    lines = findings_text(res).splitlines()
    model = lines[[k for k, x in enumerate(lines) if x.startswith("Model:")][0]:
                  [k for k, x in enumerate(lines) if x.startswith("Channels:")][0]]
    assert len(model) >= 1 and max(len(x) for x in model) <= 95
    assert f"Channels: {', '.join(res['error_db']['per_channel'])}" in page
    err = capsys.readouterr().err
    assert f"model: {at};" in err
    assert f"road class {res['road']['class']}; error" in err


def test_findings_table_marks_a_marginal_finding(run_csv, tmp_path):
    # The report's findings table gives each finding's split robustness (acceptance.split_robustness):
    # "marginal" where the held-out check fails at a 40 % or 60 % split, "robust" where it holds.
    from freqscoot.diagnosis.report import findings_text

    csv, _ = run_csv
    out = tmp_path / "d.json"
    args = _parse([str(csv), "--config", "paper-2.5bar-23kmh", "--json", str(out)])
    args.func(args)
    res = json.loads(out.read_text())
    assert res["findings"], "the fixture run has findings"
    for f in res["findings"]:
        assert set(f["evidence"]["holdout_delta_chi2_other_splits"]) == {"0.4", "0.6"}
        assert isinstance(f["evidence"]["split_robust"], bool)
    res["findings"][0]["evidence"]["split_robust"] = False
    row = next(x for x in findings_text(res).splitlines() if x.startswith("1  "))
    assert "marginal" in row and res["findings"][0]["cause"] in row


def test_fmin_alone_caps_the_default_top_at_0_4_fs(run_csv, tmp_path):
    """``--fmin 5`` without --fmax on a 100 Hz run: the default top is capped at 0.4·fs = 40 Hz, as
    without --fmin and as the --fmax help says (it was refused as the band (5, 100) never asked for)."""
    csv, _ = run_csv
    out = tmp_path / "o.json"
    args = _parse([str(csv), "--json", str(out), "--fs", "100", "--fmin", "5"])
    args.func(args)
    assert json.loads(out.read_text())["band_hz"] == pytest.approx([5.0, 40.0])


def test_fmin_alone_on_rides_of_different_rates_names_fmax(run_csv, tmp_path):
    # Rides at 1000 Hz and 100 Hz: one band serves both, so the capped default top is refused, naming --fmax.
    csv, _ = run_csv
    lines = csv.read_text().splitlines()
    slow = tmp_path / "slow.csv"                # every 10th sample: the error comes before any spectrum
    slow.write_text("\n".join(lines[:1] + lines[1::10]) + "\n")
    meta = tomllib.loads(csv.with_suffix(".toml").read_text())
    meta.pop("sample_rate_hz", None)
    import tomli_w
    slow.with_suffix(".toml").write_text(tomli_w.dumps(meta))
    args = _parse([str(csv), str(slow), "--json", str(tmp_path / "o.json"), "--fmin", "5"])
    with pytest.raises(FreqscootError, match="rides of different rates.*40 Hz of slow.csv") as exc:
        args.func(args)
    assert exc.value.field == "--fmax" and not (tmp_path / "o.json").exists()



def test_the_sidecars_gyro_file_is_an_input_no_output_overwrites(run_csv, tmp_path):
    """The ``[gyro] file`` a sidecar names is read like the run: ``--spectra`` on it was written over
    it (a user's gyroscope recording replaced by a spectrum CSV). Refused before any work, for one
    run, for several and for ``calibrate --run``, and the file is left as it was."""
    from freqscoot.identification.cli import cmd_calibrate_run

    csv, _ = run_csv
    runs, gyros = [], {}
    for name, gyro in (("A", "A_Gyro.csv"), ("B", "B_Gyro.pdf"), ("C", "C_Gyro.json")):
        (tmp_path / f"{name}.csv").write_bytes(csv.read_bytes())
        (tmp_path / f"{name}.toml").write_text(csv.with_suffix(".toml").read_text() + f'\n[gyro]\nfile = "{gyro}"\n')
        gyros[name] = tmp_path / gyro
        gyros[name].write_text(f"the gyro recording {name}\n")
        runs.append(str(tmp_path / f"{name}.csv"))
    cases = [([runs[0], "--spectra", str(gyros["A"])], "--spectra"),
             ([runs[0], runs[1], "--json", str(tmp_path / "o.json"), "--report", str(gyros["B"])], "--report")]
    for argv, field in cases:
        args = _parse(argv)
        with pytest.raises(FreqscootError, match="would overwrite an input file") as exc:
            args.func(args)
        assert exc.value.field == field and "\n" not in str(exc.value)
    args = argparse.Namespace(run=runs[2], meta=None, config=None, speed=None, target=None, free=["speed_kmh"],
                              out=str(tmp_path / "new.toml"), json=str(gyros["C"]))
    with pytest.raises(FreqscootError, match="would overwrite an input file") as exc:
        cmd_calibrate_run(args)
    assert exc.value.field == "--json"
    assert all(g.read_text() == f"the gyro recording {n}\n" for n, g in gyros.items())


def test_a_road_far_below_class_a_is_said_to_be_one(run_csv, tmp_path, capsys):
    # A parked scooter with the ride's sidecar (second scooter's standing clips: G_d(n0) 7e-9 to 7e-7 m³)
    # was reported as "road class A" and nothing else: ISO 8608 gives class A no lower limit, so the
    # class stays A, and the JSON, stderr and report say how far below the classes the level lies.
    from freqscoot.diagnosis.report import findings_text

    rng = np.random.default_rng(5)
    fs, n = 200.0, 12000
    t = np.arange(n) / fs
    # A sensor floor alone: 6 mm/s²/√Hz white, on the deck (the parked sessions' measured median).
    deck = 6e-3 * np.sqrt(fs / 2) * rng.standard_normal(n)
    csv = tmp_path / "parked.csv"
    np.savetxt(csv, np.column_stack([t, deck]), delimiter=",", header="time_s,deck", comments="", fmt="%.9g")
    csv.with_suffix(".toml").write_text('speed_kmh = 12.0\ntire_pressure_bar = 2.5\nrider_mass_kg = 45.0\n')
    out = tmp_path / "parked.json"
    args = _parse([str(csv), "--json", str(out)])
    args.func(args)
    res = json.loads(out.read_text())
    road = res["road"]
    assert road["class"] == "A" and road["class_gd_n0"] < 1e-6
    assert road["class_note"].startswith(f"the road level {road['class_gd_n0']:.2g} m³ lies ")
    assert f"road: {road['class_note']}" in capsys.readouterr().err
    assert any(x.startswith("Road: the road level") for x in findings_text(res).splitlines())
    # A ride's road gets no note.
    args = _parse([str(run_csv[0]), "--json", str(tmp_path / "ride.json")])
    args.func(args)
    assert json.loads((tmp_path / "ride.json").read_text())["road"]["class_note"] is None
    assert "road: " not in capsys.readouterr().err
