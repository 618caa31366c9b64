"""Real ride recordings in (issue #9): realistic fixtures read, noted, and diagnosed like their clean equivalents.

Every fixture is built by tests/ride_fixtures.py from the time-domain reference; the
"clean equivalent" is the same simulated ride read at exact uniform instants, vertical
only, same sensor-noise density, in the `freqscoot simulate` layout.
"""

from __future__ import annotations

import numpy as np
import pytest

from freqscoot.diagnosis import diagnose
from freqscoot.errors import FreqscootError
from freqscoot.measured import read_run

try:
    import ride_fixtures as rf
except ImportError:  # pragma: no cover
    from tests import ride_fixtures as rf

FIXTURES = {
    # name: (maker, sidecar, note kinds the reader must report)
    "comma_two_locations": (rf.comma_two_locations, "comma.toml", {"tilt", "gap", "resampled", "offset"}),
    "semicolon_decimal_comma": (rf.semicolon_decimal_comma, "semicolon.toml",
                                {"format", "tilt", "gap", "resampled", "offset", "band"}),
    "phyphox": (rf.phyphox, "phyphox.toml", {"tilt", "resampled", "offset", "ignored"}),
    "sensor_logger": (rf.sensor_logger, "sensor_logger.toml", {"orientation", "resampled", "band"}),
}
# Fixture parameters the notes must give back: (jitter [intervals rms], rotations [deg] per location).
JITTER = {"comma_two_locations": 0.02, "semicolon_decimal_comma": 0.01, "phyphox": 0.015, "sensor_logger": 0.03}
TILTS = {"comma_two_locations": [(15, 4), (8, -20)], "semicolon_decimal_comma": [(15, 0)], "phyphox": [(-10, 12)],
         "sensor_logger": [(20, 5)]}


def _true_tilt(rx, ry) -> float:
    up = rf.up_vector(rf.rotation(rx, ry))
    return float(np.degrees(np.arccos(np.max(np.abs(up)))))


@pytest.fixture(scope="module")
def rides(tmp_path_factory):
    """Each fixture read and diagnosed, with its clean equivalent."""
    d = tmp_path_factory.mktemp("rides")
    out = {}
    for name, (maker, meta, _) in FIXTURES.items():
        path, fs, locs = maker(d)
        run = read_run(path, d / meta, resolution_hz=0.5)
        clean = read_run(rf.clean_equivalent(d, fs, locs, name=f"clean_{name}"), resolution_hz=0.5)
        out[name] = (run, diagnose(run, rf.CASE).to_dict(), clean, diagnose(clean, rf.CASE).to_dict(), fs)
    return out


@pytest.mark.parametrize("name", list(FIXTURES))
def test_fixture_accepted_and_notes_say_what_was_done(rides, name):
    run, _, clean, _, fs = rides[name]
    kinds = {n.kind for n in run.notes}
    assert FIXTURES[name][2] <= kinds, (kinds, [str(n) for n in run.notes])
    assert run.locations == clean.locations
    (res,) = [n for n in run.notes if n.kind == "resampled"]
    assert res.numbers["rate_hz"] == pytest.approx(fs, rel=1e-3)
    # The fixture's jitter is Gaussian (clipped at 3 sigma: rms x 0.987) over >= 6000 samples: the
    # estimate's own scatter is < 2 %, so 6 % is a 3-sigma-plus bound.
    assert res.numbers["jitter_rms"] == pytest.approx(0.987 * JITTER[name], rel=0.06)
    tilts = [n.numbers["tilt_deg"] for n in run.notes if n.kind in ("tilt", "orientation")]
    # Gravity direction from a 60 s mean: lateral content of 0.5 m/s² rms below 15 Hz moves the mean
    # by ~0.01 m/s² (0.07°); 0.5° is far outside that.
    assert tilts == pytest.approx([_true_tilt(*r) for r in TILTS[name]], abs=0.5)
    if name == "semicolon_decimal_comma":
        (gap,) = [n for n in run.notes if n.kind == "gap"]
        assert gap.numbers["n_time_gaps"] == 1 and gap.numbers["n_nonfinite"] > 0
        # 2 s pause + one NaN burst of 19 samples; each of the 3 segments may lose up to an interval at its end.
        assert gap.numbers["record_s"] - gap.numbers["usable_s"] == pytest.approx(2.0 + 19 / 198, abs=3.5 / 198)


@pytest.mark.parametrize("name", list(FIXTURES))
def test_diagnosis_agrees_with_the_clean_equivalent(rides, name):
    _, res, _, ref, _ = rides[name]
    assert sorted(f["cause"] for f in res["findings"]) == sorted(f["cause"] for f in ref["findings"])
    assert abs(10 * np.log10(res["road"]["gd_n0"] / ref["road"]["gd_n0"])) < 1.0
    for c, e in res["error_db"]["per_channel"].items():
        for when in ("before", "after"):
            assert abs(e[when] - ref["error_db"]["per_channel"][c][when]) < 0.5, (c, when, e,
                                                                                 ref["error_db"]["per_channel"][c])


@pytest.fixture(scope="module")
def varying(tmp_path_factory):
    """The varying-speed ride diagnosed with its trace (through the CLI) and with only its mean speed."""
    import json

    from freqscoot.cli import main
    d = tmp_path_factory.mktemp("varying")
    path, trace, mean_kmh = rf.varying_speed_ride(d)
    # Band to 70 Hz: above the fastest piece's road cut-off (26 km/h / 0.1 m = 72 Hz) a noise-free
    # record holds only the timestamps' rounding floor (README: use --fmax below v/λ_min).
    out = d / "d.json"
    assert main(["diagnose", str(path), "--meta", str(d / "varying.toml"), "--speed", str(trace), "--config", rf.CASE,
                 "--fmax", "70", "--json", str(out)]) == 0
    with_trace = read_run(path, d / "varying.toml", speed=trace, resolution_hz=0.5)
    mean_only = read_run(path, d / "varying_mean.toml", resolution_hz=0.5)
    return (with_trace, json.loads(out.read_text()), diagnose(mean_only, rf.CASE, band=(1.0, 70.0)).to_dict(),
            mean_kmh)


def test_varying_speed_with_its_trace_finds_nothing(varying):
    run, res, _, mean_kmh = varying
    assert res["findings"] == [], [(f["cause"], f["frequency_hz"]) for f in res["findings"]]
    dist = res["operating_point"]["speed_distribution"]
    # GPS noise of 0.15 m/s = 0.54 km/h per fix, averaged over 60 fixes: sigma 0.07 km/h; 0.25 is 3.5 sigma.
    assert dist["mean_kmh"] == pytest.approx(mean_kmh, abs=0.25)
    assert dist["p10_kmh"] < 15.0 and dist["p90_kmh"] > 25.0 and dist["share_excluded"] == 0.0
    assert any(n.kind == "speed" for n in run.notes)


def test_varying_speed_with_only_the_mean_is_worse(varying):
    _, res, res_mean, _ = varying
    assert res_mean["findings"], "one mean speed should not explain a 14-26 km/h ride"
    assert res_mean["error_db"]["before"] > res["error_db"]["before"]


# --- speed traces that cannot be used: one clear line each ------------------------------------


def _run_with_trace(tmp_path, trace_text, suffix=".csv", meta_extra=None):
    import tomli_w
    t = np.arange(4000) / 1000.0
    x = np.random.default_rng(0).standard_normal(t.size)
    run = tmp_path / "r.csv"
    np.savetxt(run, np.column_stack([t, x]), delimiter=",", header="time_s,deck", comments="", fmt="%.6f")
    run.with_suffix(".toml").write_text(tomli_w.dumps({**rf.OP, **(meta_extra or {})}))
    trace = tmp_path / f"trace{suffix}"
    trace.write_text(trace_text)
    return run, trace


@pytest.mark.parametrize(("text", "match"), [
    ("time [s],Speed [m/s]\n0,5\n1,-1\n2,5\n3,5\n", "speed must be >= 0"),
    ("time [s],Speed [m/s]\n0,\n1,\n2,NaN\n3,\n", "no finite value"),
    ("time [s],speed\n0,5\n1,5\n2,5\n", "needs its unit in the header"),
    # A unit it does not read was said to be missing ("needs its unit in the header") on a header that has one.
    ("time [s],speed [knots]\n0,5\n1,5\n2,5\n", r"'knots' is not a speed unit freqscoot reads \(it reads m/s, km/h"),
])
def test_bad_speed_trace_one_line(tmp_path, text, match):
    run, trace = _run_with_trace(tmp_path, text)
    with pytest.raises(FreqscootError, match=match) as err:
        read_run(run, speed=trace)
    assert "\n" not in str(err.value)


def test_a_truncated_last_row_does_not_make_the_speed_trace_another_rides(tmp_path):
    # A logger stopped mid-write leaves a last row of a cut-off stamp and no values ("690991312141").
    # The reader counts it as a missing sample, but the trace's overlap check took the run's span from
    # the first to the last finite stamp, "the run's 0--690217 s", and refused the trace as another ride's.
    import tomli_w
    t_ns = 690_000_000_000_000 + np.arange(4000) * 1_000_000
    x = np.random.default_rng(0).standard_normal(t_ns.size)
    run = tmp_path / "r.csv"
    rows = "\n".join(f"{a},{b:.6f}" for a, b in zip(t_ns, x))
    run.write_text("TimestampAcc [ns],deck\n" + rows + f"\n{str(t_ns[-1])[:12]},\n")
    run.with_suffix(".toml").write_text(tomli_w.dumps(rf.OP))
    trace = tmp_path / "gnss.csv"
    trace.write_text("TimestampGNSS [ns],Speed [m/s]\n" + "\n".join(f"{t_ns[0] + k * 10 ** 9},5" for k in range(5)) + "\n")
    r = read_run(run, speed=trace)
    assert r.speed_kmh == pytest.approx(18.0) and r.duration_s == pytest.approx(4.0, abs=0.01)


GPX = """<?xml version="1.0" encoding="UTF-8"?>
<gpx version="1.1" creator="freqscoot tests" xmlns="http://www.topografix.com/GPX/1/1">
<trk><trkseg>{points}</trkseg></trk></gpx>
"""


def _gpx(times, lat0=40.0):
    pts = "".join(f'<trkpt lat="{lat0 + 4.5e-5 * i:.7f}" lon="-111.6"><time>{t}</time></trkpt>'
                  for i, t in enumerate(times))
    return GPX.format(points=pts)


def test_gpx_trace_aligned_by_start_time(tmp_path):
    pytest.importorskip("gpxpy")
    times = [f"2021-07-15T13:19:{s:02d}Z" for s in range(0, 8)]
    run, trace = _run_with_trace(tmp_path, _gpx(times), ".gpx", {"start_time": "2021-07-15T13:19:02Z"})
    r = read_run(run, speed=trace)
    # 4.5e-5 degrees of latitude per second = 5.0 m/s = 18 km/h.
    assert r.speed_kmh == pytest.approx(18.0, rel=0.01)
    assert r.speed_profile.time_s[0] == pytest.approx(-2.0)


def test_gpx_non_monotonic_time_one_line(tmp_path):
    pytest.importorskip("gpxpy")
    times = ["2021-07-15T13:19:00Z", "2021-07-15T13:19:01Z", "2021-07-15T13:19:00Z", "2021-07-15T13:19:03Z"]
    run, trace = _run_with_trace(tmp_path, _gpx(times), ".gpx", {"start_time": "2021-07-15T13:19:00Z"})
    with pytest.raises(FreqscootError, match="GPX time must increase") as err:
        read_run(run, speed=trace)
    assert "\n" not in str(err.value) and "point 2" in str(err.value)


def test_gpx_without_gpxpy_says_how_to_install(tmp_path, monkeypatch):
    import sys
    run, trace = _run_with_trace(tmp_path, _gpx(["2021-07-15T13:19:00Z", "2021-07-15T13:19:01Z"]), ".gpx",
                                 {"start_time": "2021-07-15T13:19:00Z"})
    monkeypatch.setitem(sys.modules, "gpxpy", None)  # makes `import gpxpy` fail
    with pytest.raises(ImportError, match=r"--speed = .*needs the optional package gpxpy.*'freqscoot\[gpx\]'") as err:
        read_run(run, speed=trace)
    assert isinstance(err.value, FreqscootError) and "\n" not in str(err.value)


def test_gpx_needs_start_time(tmp_path):
    pytest.importorskip("gpxpy")
    run, trace = _run_with_trace(tmp_path, _gpx(["2021-07-15T13:19:00Z", "2021-07-15T13:19:01Z"]), ".gpx")
    with pytest.raises(FreqscootError, match="start_time") as err:
        read_run(run, speed=trace)
    assert err.value.field == "start_time"


def test_diagnose_cli_json_with_a_speed_trace(varying):
    _, doc, _, _ = varying
    assert set(doc["operating_point"]["speed_distribution"]) == {"mean_kmh", "p10_kmh", "p90_kmh", "share_excluded"}
    assert {"speed", "resampled", "gap"} <= {n["kind"] for n in doc["data_note_kinds"]}


def test_calibrate_run_takes_the_speed_trace(tmp_path, capsys):
    # `calibrate --run` follows a diagnosis up on the same ride: it takes the same --speed (the
    # sidecar then needs no speed_kmh) and models the spectrum as the mixture over its speeds.
    import json

    from freqscoot.cli import main
    path, trace, mean_kmh = rf.varying_speed_ride(tmp_path)
    out, js = tmp_path / "cal.toml", tmp_path / "cal.json"
    assert main(["calibrate", "--run", str(path), "--meta", str(tmp_path / "varying.toml"), "--speed", str(trace),
                 "--config", rf.CASE, "--fmax", "70", "--free", "tires.damping_front_Ns_m", "--out", str(out),
                 "--json", str(js)]) == 0
    notes = json.loads(js.read_text())["notes"]
    assert any(n.startswith("speed trace: the spectrum modelled as the time-weighted mixture") for n in notes), notes
    assert main(["calibrate", "--run", str(path), "--meta", str(tmp_path / "varying.toml"), "--config", rf.CASE,
                 "--free", "tires.damping_front_Ns_m", "--out", str(tmp_path / "b.toml")]) == 2
    assert "speed_kmh" in capsys.readouterr().err


def test_identification_models_the_speed_mixture(tmp_path):
    """With a speed trace the identification's expected spectrum is the time-weighted mixture of the
    steady-speed spectra (as the diagnosis's), and on a ride at 14-26 km/h it fits better than the
    model at the mean speed (it was modelled at the mean speed only, with a note saying so)."""
    from freqscoot.config import load_config
    from freqscoot.diagnosis.road_level import speed_ratios
    from freqscoot.identification.identify import identify_spectra, run_spectra
    from freqscoot.identification.likelihood import SpectralModel, profile_loglik
    from freqscoot.measured import read_run

    path, trace, mean_kmh = rf.varying_speed_ride(tmp_path)
    run = read_run(path, tmp_path / "varying.toml", speed=trace)
    data = run_spectra(run, band=(1.0, 70.0))
    cfg = load_config(rf.CASE).replace(speed_kmh=float(run.speed_kmh))
    ratios, weights = speed_ratios(run)
    path_ = "tires.damping_front_Ns_m"
    x = np.array([[100.0], [150.0]])
    mixed = SpectralModel(data, cfg, [path_], speed_bins=(ratios, weights)).unit_psd(x)[0]
    parts = [SpectralModel(data, cfg.replace(speed_kmh=float(run.speed_kmh) * r), [path_]).unit_psd(x)[0]
             for r in ratios]
    np.testing.assert_allclose(mixed, np.einsum("k,knij->nij", weights, np.stack(parts)), rtol=1e-9)
    # The mixture explains the ride better than its mean speed does, at the case's own parameters.
    steady = SpectralModel(data, cfg, [path_]).unit_psd(x[:1])[0]
    assert profile_loglik(data, mixed[:1])[0][0] > profile_loglik(data, steady)[0][0]
    # Both tire dampings (truth: the case's 100 N·s/m) inside their 95 % intervals with the mixture;
    # at the mean speed the front one came out unidentifiable and the rear one at 252 [78, 500].
    res = identify_spectra(data, cfg, ["tires.damping_front_Ns_m=20:500", "tires.damping_rear_Ns_m=20:500"],
                           speed_bins=(ratios, weights))
    for p in res.parameters.values():
        assert p.identifiable and p.interval_95[0] <= 100.0 <= p.interval_95[1], p
    assert res.to_dict()["error_db"]["before"] < 1.0      # the model at the mean speed misses by 2.5 dB
