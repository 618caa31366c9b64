"""CLI contract: subcommands, file formats, JSON keys, one-line errors, protected inputs."""

import contextlib
import csv
import hashlib
import io
import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import freqscoot as fs
from freqscoot.cli import main

CLI = [sys.executable, "-m", "freqscoot"]


def run(*args, cwd=None):
    """Run the CLI in-process (fast); same exit code and streams as the installed command."""
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        if cwd:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as exc:     # argparse: --help and usage errors
                code = exc.code
    finally:
        os.chdir(old)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def test_installed_entry_point_runs_and_fails_cleanly(tmp_path):
    r = subprocess.run(CLI + ["modes", "--config", "paper-2.5bar-23kmh", "--json"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0 and json.loads(r.stdout)["modes"]
    r = subprocess.run(CLI + ["modes", "--config", str(tmp_path / "missing.toml")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1


@pytest.mark.parametrize("sub", [[], ["config"], ["config", "show"], ["modes"], ["psd"], ["simulate"], ["metrics"],
                                 ["report"], ["calibrate"]])
def test_help_everywhere(sub):
    r = run(*sub, "--help")
    assert r.returncode == 0 and "usage:" in r.stdout


def _subcommands(parser, prefix=()):
    """Every (sub)command path of the CLI, the top level first."""
    import argparse
    yield prefix
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _subcommands(sub, prefix + (name,))


def test_help_texts_are_formatted_and_name_every_format():
    """argparse %-formats argument help but not descriptions: no help page shows a literal '%%';
    the report's help names both output formats."""
    from freqscoot.cli import build_parser
    paths = list(_subcommands(build_parser()))
    assert ("compare",) in paths and ("report",) in paths
    for path in paths:
        r = run(*path, "--help")
        assert r.returncode == 0 and "%%" not in r.stdout, path
    for path in ((), ("report",)):
        text = " ".join(run(*path, "--help").stdout.split())
        assert "PDF, or HTML with --format html" in text, path


def test_config_show_is_a_valid_config(tmp_path):
    r = run("config", "show", "paper-2.5bar-23kmh")
    assert r.returncode == 0
    p = tmp_path / "mine.toml"
    p.write_text(r.stdout)
    assert fs.load_config(p).to_dict() == fs.load_config("paper-2.5bar-23kmh").to_dict()
    j = run("config", "show", str(p), "--json")
    doc = json.loads(j.stdout)
    derived = doc.pop("derived")
    assert doc == tomllib.loads(r.stdout)
    # Values left to the rider's size are marked, and stay derived in the written file.
    assert set(derived) == {"rider.pitch_inertia_kgm2", "rider.ankle_stiffness_Nm_rad"}
    assert "# derived" in r.stdout and "pitch_inertia_kgm2" not in tomllib.loads(r.stdout)["rider"]


def test_modes_json_sorted_with_paper_labels():
    r = run("modes", "--config", "paper-1.5bar-17kmh", "--json")
    modes = json.loads(r.stdout)["modes"]
    f = [m["frequency_hz"] for m in modes]
    assert f == sorted(f) and {"pitch", "front_wheel", "rear_wheel"} <= {m["label"] for m in modes}
    assert set(modes[0]) >= {"frequency_hz", "damping_ratio", "label", "strain_energy"}     # keys kept (#11 adds some)
    assert all(abs(sum(m["strain_energy"].values()) - 1) < 1e-4 for m in modes)


def test_psd_csv_columns_and_values(tmp_path):
    out = tmp_path / "p.csv"
    r = run("psd", "--config", "paper-2.5bar-23kmh", "--fmin", "1", "--fmax", "100", "--df", "0.5",
            "--road-class", "B", "--csv", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.reader(out.open()))
    assert rows[0] == ["frequency_hz", "front_hub", "rear_hub", "deck", "handlebar"]
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (199, 5) and data[0, 0] == 1.0 and data[-1, 0] == 100.0
    ref = fs.psd("paper-2.5bar-23kmh", data[:, 0], road_class="B")
    assert np.allclose(data[:, 3], ref["deck"], rtol=1e-8)


def test_simulate_csv_and_sidecar(tmp_path):
    out = tmp_path / "run.csv"
    r = run("simulate", "--config", "paper-1.5bar-17kmh", "--duration", "2", "--fs", "500", "--seed", "5",
            "--nonlinear", "--out", str(out))
    assert r.returncode == 0, r.stderr
    header = out.open().readline().strip().split(",")
    assert header == ["time_s", "front_hub", "rear_hub", "deck", "handlebar"]
    meta = tomllib.loads((tmp_path / "run.toml").read_text())
    for k in ("speed_kmh", "tire_pressure_bar", "rider_mass_kg", "sample_rate_hz", "case", "road_class",
              "lambda_min_m", "seed"):
        assert k in meta
    assert meta["case"] == "paper-1.5bar-17kmh" and meta["seed"] == 5 and meta["sample_rate_hz"] == 500
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (1000, 5)
    # The simulate output is a valid measured run (issue: diagnosis reads it).
    from freqscoot.measured import read_run
    runobj = read_run(out)
    assert set(runobj.channels) == {"front_hub", "rear_hub", "deck", "handlebar"}


def test_calibrate_writes_config_and_reports(tmp_path):
    out = tmp_path / "cal.toml"
    r = run("calibrate", "--config", "paper-2.5bar-23kmh", "--target", "front_wheel=22", "--free", "frame.cg_x_m",
            "--out", str(out))
    assert r.returncode == 0, r.stderr
    cfg = fs.load_config(out)
    got = {m.label: m.frequency_hz for m in fs.modes(cfg)}["front_wheel"]
    assert got == pytest.approx(22.0, rel=1e-3)
    r = run("calibrate", "--config", "paper-1.5bar-17kmh", "--target", "rear_wheel=45", "--free",
            "tires.damping_rear_Ns_m", "--out", str(tmp_path / "x.toml"))
    assert r.returncode == 1 and "NOT MET" in r.stdout


def _sha(p):
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize("args,field", [
    (["modes", "--config", "nosuch"], "config"),
    (["psd", "--config", "paper-2.5bar-23kmh", "--fmin", "5", "--fmax", "2", "--csv", "x.csv"], "--fmax = "),
    (["psd", "--config", "paper-2.5bar-23kmh", "--df", "0", "--csv", "x.csv"], "--df = "),
    (["psd", "--config", "paper-2.5bar-23kmh", "--road-class", "Z", "--csv", "x.csv"], "--road-class = "),
    (["psd", "--config", "paper-2.5bar-23kmh", "--lambda-min", "500", "--csv", "x.csv"], "--lambda-min = "),
    (["simulate", "--config", "paper-2.5bar-23kmh", "--duration", "-1", "--fs", "1000", "--seed", "1",
      "--out", "r.csv"], "--duration = "),
    (["simulate", "--config", "paper-2.5bar-23kmh", "--duration", "1", "--fs", "1000", "--seed", "1",
      "--out", "r.txt"], "--out"),
    (["calibrate", "--config", "paper-2.5bar-23kmh", "--target", "nope=3", "--free", "frame.cg_x_m",
      "--out", "c.toml"], "target"),
    # A duration under two samples wrote a header-only run, exit 0 (session 14).
    (["simulate", "--config", "paper-2.5bar-23kmh", "--duration", "0.001", "--fs", "400", "--seed", "1",
      "--out", "r.csv"], "--duration = "),
    # OverflowError: cannot convert float infinity to integer, a traceback (session 14).
    (["simulate", "--config", "paper-2.5bar-23kmh", "--duration", "1e308", "--fs", "400", "--seed", "1",
      "--out", "r.csv"], "--duration = "),
    # --chunk-size 0 was taken as "not given" (the default 4096), silently (session 14).
    (["sweep", "--config", "paper-2.5bar-23kmh", "--grid", "speed_kmh=10:20:2", "--chunk-size", "0",
      "--no-progress", "--out", "s.csv"], "chunk_size"),
    # Tracebacks (session 14): NumPy's "expected non-negative integer"; distributed's "missing port number".
    (["sweep", "--config", "paper-2.5bar-23kmh", "--lhs", "3", "--range", "speed_kmh=10:20", "--seed", "-1",
      "--no-progress", "--out", "s.csv"], "seed"),
])
def test_bad_input_one_line_no_traceback(tmp_path, args, field):
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    assert r.stderr.startswith("freqscoot: error: ") and field in r.stderr
    assert not [p.name for p in tmp_path.iterdir()], "a refused command wrote nothing"


def test_a_scheduler_address_that_is_none_is_one_line(tmp_path):
    # distributed's "ValueError: missing port number in address 'bogus'" was a traceback (session 14).
    pytest.importorskip("distributed")
    r = run("sweep", "--config", "paper-2.5bar-23kmh", "--grid", "speed_kmh=10:20:2", "--scheduler", "bogus",
            "--no-progress", "--out", "s.csv", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.splitlines()[-1] == ("freqscoot: error: --scheduler = 'bogus': is not a scheduler address, e.g. "
                                         "tcp://host:8786 (missing port number in address 'bogus')")
    assert not list(tmp_path.iterdir())


def test_bad_toml_and_protected_input(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(fs.load_config("paper-2.5bar-23kmh").to_toml().replace("speed_kmh = 23.0", "speed_kmh = -3.0"))
    r = run("modes", "--config", str(cfg))
    assert r.returncode == 2 and "speed_kmh" in r.stderr and "Traceback" not in r.stderr
    good = tmp_path / "g.toml"
    good.write_text(fs.load_config("paper-2.5bar-23kmh").to_toml())
    before = _sha(good)
    for args in (["psd", "--config", str(good), "--csv", str(good)],
                 ["calibrate", "--config", str(good), "--target", "pitch=4.5", "--free", "frame.cg_x_m",
                  "--out", str(good)],
                 ["simulate", "--config", str(good), "--duration", "1", "--fs", "1000", "--seed", "1",
                  "--out", str(tmp_path / "g.csv")]):
        r = run(*args)
        # psd's output must end in .csv, so its suffix check refuses a .toml input first (the
        # input check of a .csv-named configuration is below).
        assert r.returncode == 2 and ("must end in .csv" if args[0] == "psd" else "input file") in r.stderr
    assert _sha(good) == before
    assert not list(tmp_path.glob(".*.tmp"))
    # A configuration file is an input whatever its name (load_config reads any file as TOML).
    odd = tmp_path / "g.csv"
    odd.write_text(good.read_text())
    for args in (["psd", "--config", str(odd), "--csv", str(odd)],
                 ["check", "--config", str(odd), "--expect", "pitch=4:5", "--junit", str(odd)],
                 ["compare", "paper-2.5bar-23kmh", str(odd), "--out", str(tmp_path / "g.html")]):
        if args[0] == "compare":
            odd.rename(tmp_path / "g.html")
            args[2] = str(tmp_path / "g.html")
        r = run(*args)
        assert r.returncode == 2 and "input file" in r.stderr, args
    assert _sha(tmp_path / "g.html") == before


def test_config_file_as_editors_save_it_or_not_text(tmp_path):
    # A binary file or a UTF-16 one given as --config ended in a UnicodeDecodeError traceback (session 14).
    text = fs.load_config("paper-2.5bar-23kmh").to_toml()
    want = run("modes", "--config", "paper-2.5bar-23kmh", "--json").stdout
    for name, raw in (("bom.toml", b"\xef\xbb\xbf" + text.encode()), ("u16.toml", text.encode("utf-16"))):
        (tmp_path / name).write_bytes(raw)
        r = run("modes", "--config", str(tmp_path / name), "--json")
        assert r.returncode == 0 and r.stdout == want, r.stderr
    (tmp_path / "bin.toml").write_bytes(b"\x80\x81\xfe binary")
    r = run("modes", "--config", str(tmp_path / "bin.toml"))
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    assert r.stderr.startswith(f"freqscoot: error: config = '{tmp_path / 'bin.toml'}': is not text: byte 0 is not UTF-8")


def test_metrics_json_keys():
    r = run("metrics", "--config", "paper-2.5bar-23kmh", "--json")
    j = json.loads(r.stdout)
    assert {"wk_rms", "comfort"} <= set(j["deck"]) and "wh_rms" in j["handlebar"]
    assert {"dlc", "contact_loss_probability"} <= set(j["front"]) and {"dlc", "contact_loss_probability"} <= set(j["rear"])
    r = run("metrics", "--config", "paper-2.5bar-23kmh", "--riding-time", "-1")
    assert r.returncode == 2 and "--riding-time" in r.stderr


def test_metrics_table_says_where_the_feet_and_grip_are(capsys):
    """With isolation layers deck.wk_rms is at the plate (0.51 m/s² in the design case; the frame's deck
    gives 1.41): the table said only 'deck' and 'handlebar'."""
    main(["metrics", "--config", "design-suspension-isolation"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("deck      Wk-weighted RMS at the isolation plate 0.509 m/s²")
    assert lines[2].startswith("handlebar Wh-weighted RMS at the grip sleeve 2.144 m/s²")
    main(["metrics", "--config", "paper-2.5bar-23kmh"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("deck      Wk-weighted RMS 1.873 m/s²") and "sleeve" not in lines[2]


@pytest.mark.parametrize("args,field", [
    (["psd", "--config", "paper-2.5bar-23kmh", "--fmin", "abc", "--csv", "x.csv"], "--fmin"),
    (["bogus"], "SUBCOMMAND"),
    (["simulate", "--config", "paper-2.5bar-23kmh"], "--duration"),
])
def test_usage_errors_are_one_line(tmp_path, args, field):
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and field in r.stderr and "--help" in r.stderr


def test_directory_as_config_and_as_output(tmp_path):
    r = run("modes", "--config", str(tmp_path))
    assert r.returncode == 2 and r.stderr.startswith("freqscoot: error: config = ") and "directory" in r.stderr
    r = run("psd", "--config", "paper-2.5bar-23kmh", "--csv", str(tmp_path))
    assert r.returncode == 2 and "directory" in r.stderr and r.stderr.count("\n") == 1


def test_out_of_memory_is_one_line(monkeypatch):
    import freqscoot.cli as cli

    def boom(args):
        raise MemoryError("Unable to allocate 476. GiB")

    monkeypatch.setattr(cli, "cmd_modes", boom)
    r = run("modes", "--config", "paper-2.5bar-23kmh")
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "out of memory" in r.stderr and "--duration" in r.stderr


def test_closed_pipe_is_quiet():
    """`freqscoot config show CASE | head -1`: no traceback when the reader goes away."""
    p = subprocess.Popen(CLI + ["config", "show", "paper-2.5bar-23kmh"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         bufsize=0)
    p.stdout.read(10)
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    assert "Traceback" not in err and "Error" not in err


def test_a_path_that_cannot_name_a_file_is_bad_input(tmp_path, capsys):
    # A file name longer than the system allows, or a path through a file: one line, exit 2 (bad
    # input, as every FreqscootError), not 1 (the system refusing something that is not the input).
    long_name = tmp_path / ("a" * 300 + ".csv")
    assert main(["psd", "--config", "paper-2.5bar-23kmh", "--csv", str(long_name)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "too long" in err[0].lower()
    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    assert main(["psd", "--config", str(a_file / "case.toml"), "--csv", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a directory" in err[0].lower()


@pytest.mark.parametrize("args, line", [
    # psd --csv and calibrate --out (the mode-target form) wrote any name (a CSV as out.txt, TOML as
    # new.txt); every other command refuses a wrong suffix before any work (session 15).
    (["psd", "--config", "paper-2.5bar-23kmh", "--csv", "out.txt"], "--csv = 'out.txt': must end in .csv"),
    (["psd", "--config", "paper-2.5bar-23kmh", "--csv", "out"], "--csv = 'out': must end in .csv"),
    (["calibrate", "--config", "paper-2.5bar-23kmh", "--target", "pitch=4.5", "--free", "frame.cg_x_m",
      "--out", "new.txt"], "--out = 'new.txt': must end in .toml"),
    # The --run form said the same already; it now shares the one check.
    (["calibrate", "--run", "r.csv", "--free", "frame.cg_x_m", "--out", "new.txt"],
     "--out = 'new.txt': must end in .toml"),
    (["simulate", "--config", "paper-2.5bar-23kmh", "--duration", "1", "--fs", "1000", "--seed", "1",
      "--out", "r.txt"], "--out = 'r.txt': must end in .csv (a RUN.toml sidecar is written beside it)"),
])
def test_every_output_suffix_is_checked_before_any_work(tmp_path, monkeypatch, args, line):
    import freqscoot.model.calibrate as cal

    def boom(*a, **k):
        raise AssertionError("work started")
    monkeypatch.setattr(cal, "calibrate", boom)
    monkeypatch.setattr(fs, "psd", boom)
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr == f"freqscoot: error: {line}\n" and r.stdout == ""
    assert not list(tmp_path.iterdir())


def test_psd_csv_suffix_any_case_and_a_folder_is_named_as_one(tmp_path):
    r = run("psd", "--config", "paper-2.5bar-23kmh", "--fmax", "2", "--csv", "OUT.CSV", cwd=tmp_path)
    assert r.returncode == 0 and (tmp_path / "OUT.CSV").is_file()
    (tmp_path / "d.csv").mkdir()
    for args in (["psd", "--config", "paper-2.5bar-23kmh", "--csv", "d.csv"],
                 ["calibrate", "--config", "paper-2.5bar-23kmh", "--target", "pitch=4.5", "--free", "frame.cg_x_m",
                  "--out", "d.csv"]):
        r = run(*args, cwd=tmp_path)
        assert r.returncode == 2 and r.stderr == "freqscoot: error: --%s = 'd.csv': is a directory; give a file name\n" % (
            "csv" if args[0] == "psd" else "out")


def test_calibrate_run_json_suffix_before_any_work(tmp_path):
    # The run is not read before the outputs' names are checked (it does not even exist here).
    r = run("calibrate", "--run", str(tmp_path / "RUN.csv"), "--free", "tires.damping_front_Ns_m",
            "--out", str(tmp_path / "new.toml"), "--json", str(tmp_path / "out.txt"))
    assert r.returncode == 2 and r.stderr.strip().endswith("out.txt': must end in .json"), r.stderr
    r = run("calibrate", "--run", str(tmp_path / "RUN.csv"), "--free", "tires.damping_front_Ns_m",
            "--out", str(tmp_path / "new.toml"), "--json", str(tmp_path))
    assert r.returncode == 2 and "is a directory; give a file name" in r.stderr, r.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("args,prog,hint", [
    (("psd", "--config", "paper-2.5bar-23kmh", "--csv", "x.csv", "--fmn", "3"), "freqscoot psd", "--fmin for --fmn"),
    (("config", "show", "paper-2.5bar-23kmh", "--jsn"), "freqscoot config show", "--json for --jsn"),
    (("modes", "--config", "paper-2.5bar-23kmh", "--bogus"), "freqscoot modes", None),
])
def test_an_unknown_option_is_the_subcommand_s_error_with_the_nearest_option(tmp_path, args, prog, hint):
    # Reported by the top-level parser, it read "freqscoot: error: unrecognized arguments: --fmn 3
    # (see `freqscoot --help`)", whose help lists no options, and offered no near option.
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == "" and not list(tmp_path.iterdir())
    (line,) = r.stderr.splitlines()
    assert line.startswith(f"{prog}: error: unrecognized arguments: ") and f"(see `{prog} --help`)" in line
    assert (f"did you mean {hint}?" in line) if hint else "did you mean" not in line


def test_calibrate_says_its_tolerance_and_a_parameter_stopped_on_its_bound(tmp_path):
    # 4.565 Hz against a 4.5 Hz pitch target, the inertia on its 3 kg·m² bound, was printed as
    # "met" with no tolerance and no word of the bound.
    r = run("calibrate", "--config", "paper-2.5bar-23kmh", "--target", "pitch=4.5", "--free",
            "frame.pitch_inertia_kgm2", "--out", str(tmp_path / "cal.toml"))
    got = {m.label: m.frequency_hz for m in fs.modes(fs.load_config(tmp_path / "cal.toml"))}["pitch"]
    assert abs(got / 4.5 - 1) > 0.005                      # the bound holds it off the target
    assert r.returncode == 0 and "met (within 2 %)" in r.stdout and f"({100 * (got / 4.5 - 1):+.1f} %)" in r.stdout
    assert "(bounds 0.3 .. 3; at its upper bound)" in r.stdout and "within 2 %" in r.stderr


@pytest.mark.parametrize("args,line", [
    (("simulate", "--config", "paper-2.5bar-23kmh", "--duration", "-5", "--fs", "1000", "--seed", "1", "--out", "q.csv"),
     "freqscoot: error: --duration = -5.0: must be > 0"),
    (("psd", "--config", "paper-2.5bar-23kmh", "--csv", "p.csv", "--lambda-min", "-1"),
     "freqscoot: error: --lambda-min = -1.0: must be > 0"),
    (("psd", "--config", "paper-2.5bar-23kmh", "--csv", "p.csv", "--fmin=-1"),
     "freqscoot: error: --fmin = -1.0: must be finite and > 0 Hz"),
])
def test_an_option_s_bad_value_is_named_as_the_option(tmp_path, args, line):
    # The library's field names read "duration_s = -5.0", "lambda_min_m = -1.0", "fmin = -1.0" for
    # options the user typed as --duration, --lambda-min, --fmin.
    r = run(*args, cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip() == line and not list(tmp_path.iterdir())


def test_a_field_the_user_did_not_type_keeps_its_name(tmp_path):
    # The configuration's road_class is not the --road-class option where none was given.
    cfg = tmp_path / "bad.toml"
    cfg.write_text(fs.load_config("paper-2.5bar-23kmh").to_toml().replace('road_class = "', 'road_class = "Z'))
    r = run("psd", "--config", str(cfg), "--csv", str(tmp_path / "p.csv"))
    assert r.returncode == 2 and "road_class" in r.stderr and "--road-class" not in r.stderr
