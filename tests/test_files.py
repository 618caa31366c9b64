"""Atomic outputs: replace in one step, keep links and permissions, never replace a non-file."""

import os
import stat

import pytest

from freqscoot.errors import FreqscootError
from freqscoot.files import atomic_open, write_text


def test_new_file_gets_the_umask_mode_and_no_temporary_is_left(tmp_path):
    p = write_text(tmp_path / "sub" / "a.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert p.read_text() == "x" and stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask
    assert [q.name for q in p.parent.iterdir()] == ["a.txt"]


def test_replacing_keeps_the_mode_and_follows_a_link(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old")
    real.chmod(0o640)
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new" and stat.S_IMODE(real.stat().st_mode) == 0o640


def test_a_device_is_written_not_replaced():
    before = os.stat(os.devnull)
    write_text(os.devnull, "discarded")
    after = os.stat(os.devnull)
    assert stat.S_ISCHR(after.st_mode) and after.st_ino == before.st_ino


def test_failure_leaves_the_old_file(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("keep")
    with pytest.raises(RuntimeError):
        with atomic_open(p) as fh:
            fh.write("half")
            raise RuntimeError("crash")
    assert p.read_text() == "keep" and [q.name for q in tmp_path.iterdir()] == ["a.txt"]


def test_unwritable_targets_name_the_field(tmp_path):
    with pytest.raises(FreqscootError, match="--out = .*is a directory"):
        with atomic_open(tmp_path, field="--out"):
            pass
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(FreqscootError, match="--out = .*its folder .*file' is a file, not a folder"):
        with atomic_open(blocker / "x.csv", field="--out"):
            pass


def test_outputs_are_checked_before_any_work(tmp_path):
    # check_not_input, which every command runs on its outputs before reading anything, also refuses an
    # output that could not be written at the end (a newcomer's --json under a missing system folder was
    # refused only after a 6 s diagnosis). A missing folder below a writable one passes the check but is
    # made only by the write, so a run refused after the check leaves no empty folder; no file is left behind.
    from freqscoot.files import check_not_input

    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(FreqscootError, match="--json = .*its folder .*file' is a file, not a folder"):
        check_not_input("--json", blocker / "sub" / "o.json", [])
    with pytest.raises(FreqscootError, match="--json = .*is a directory"):
        check_not_input("--json", tmp_path, [])
    assert check_not_input("--json", tmp_path / "new" / "dir" / "o.json", []) == tmp_path / "new" / "dir" / "o.json"
    assert not (tmp_path / "new").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["file"]
    with atomic_open(tmp_path / "new" / "dir" / "o.json", field="--json") as fh:
        fh.write("{}")
    assert (tmp_path / "new" / "dir" / "o.json").read_text() == "{}"
    with pytest.raises(FreqscootError, match="--json = '/proc/nope/o.json': cannot be written"):
        check_not_input("--json", "/proc/nope/o.json", [])          # a virtual file system (the newcomer's case)


def test_a_file_where_the_folder_should_be_is_named(tmp_path):
    """`psd --csv f/x.csv` with f a file: the message says f is a file, not a folder (it said
    "cannot be written (File exists)"), in one line naming the option."""
    from tests.test_cli import run

    (tmp_path / "f").write_text("")
    r = run("psd", "--config", "paper-2.5bar-23kmh", "--csv", "f/x.csv", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith("freqscoot: error: --csv = 'f/x.csv': its folder ") and "is a file, not a folder" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


@pytest.mark.parametrize("target", ["loop_b", "nowhere.toml"])
def test_an_input_link_to_nothing_is_one_line_not_a_traceback(tmp_path, capsys, target):
    # A symbolic-link loop given as --config, --meta, --speed or a run raised RuntimeError ("Symlink loop")
    # in check_not_input, a traceback; a broken link read "not found" though `ls` lists it (session 14).
    from freqscoot.cli import main
    from freqscoot.files import check_not_input

    link = tmp_path / "loop_a"
    link.symlink_to(tmp_path / target)
    if target == "loop_b":
        (tmp_path / "loop_b").symlink_to(link)
    assert check_not_input("--csv", tmp_path / "out.csv", [link]) == tmp_path / "out.csv"
    (tmp_path / "run.csv").write_text("time_s,deck\n0,1\n0.001,2\n")
    assert main(["psd", "--config", str(link), "--csv", str(tmp_path / "out.csv")]) == 2
    assert main(["diagnose", str(tmp_path / "run.csv"), "--meta", str(link), "--json", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "".join(err)
    assert err[-1].startswith(f"freqscoot: error: meta = '{link}': is a symbolic link to nothing")
    assert not (tmp_path / "out.csv").exists() and not (tmp_path / "o.json").exists()


def test_a_refused_run_leaves_no_output_folder(tmp_path, capsys):
    # The outputs' check ran first and made their folder; the run was then refused (a file with a
    # header and no rows), and the empty folder stayed behind.
    from freqscoot.cli import main

    run = tmp_path / "run.csv"
    run.write_text("time,deck\n")
    run.with_suffix(".toml").write_text("speed_kmh = 20.0\ntire_pressure_bar = 2.5\nrider_mass_kg = 75.0\n")
    assert main(["diagnose", str(run), "--json", str(tmp_path / "new" / "d.json")]) == 2
    assert "error" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_a_device_as_an_input_is_named_as_one(tmp_path):
    # /dev/null as --meta read "sidecar TOML not found", though it exists.
    from freqscoot.files import missing_input

    assert missing_input("/dev/null", "sidecar TOML") == \
        "is not a regular file (a device, pipe or socket), not a sidecar TOML"
    assert missing_input(tmp_path / "absent.toml", "sidecar TOML") == "sidecar TOML not found"
