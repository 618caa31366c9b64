"""How well the logged speed is known (``speed_tolerance``, ``--speed-tolerance``): the speed scan's range.

The speed scan (``speed_mismatch``) looks for a speedometer's error, up to ±25 % (a wrong wheel-size
setting). A GNSS speed is good to about ±3 %, below the 5 % a speed error must reach to be named:
given that, no speed error is sought, and a ripple that would want one is left to the frame's
wheelbase calibration (the public phone rides, whose speed is GNSS, named a speed error in 24 of 565
rides with ratios of −21 to +23 %).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.acceptance import Record
from freqscoot.diagnosis.causes.calibration import SPEED_RANGE, SPEED_TOLERANCE, speed_range, speed_tolerance_of
from freqscoot.errors import FreqscootError
from freqscoot.identification.synthetic import reference_run

CASE = "paper-2.5bar-23kmh"


def _record(tol):
    return Record({"deck": np.zeros(4)}, 100.0, speed_tolerance=tol)


def test_the_scan_range_is_one_plus_minus_the_tolerance():
    assert speed_range(_record(None)) == pytest.approx(SPEED_RANGE)
    assert speed_tolerance_of(None) == pytest.approx(0.25)
    assert speed_range(_record(0.1)) == pytest.approx((0.9, 1.1))
    # A speed known better than the smallest error named gets no scan at all.
    assert speed_range(_record(0.03)) is None
    assert speed_range(_record(SPEED_TOLERANCE)) == pytest.approx((0.95, 1.05))


@pytest.fixture(scope="module")
def slow_run():
    # The paper case ridden 12 % slower than logged (own-model reference run, 60 s at 1 kHz).
    return reference_run(CASE, {"speed_kmh": 23.0 * 0.88}, 0, 60.0, 1000.0)


def _speed_findings(d):
    return [f for f in d["findings"] if f["cause"] == "speed_mismatch"]


def test_a_gnss_speed_is_not_searched_for_a_speedometer_error(slow_run):
    default = diagnose(slow_run, CASE, intervals=False).to_dict()
    (f,) = _speed_findings(default)
    assert f["evidence"]["speed_ratio"] == pytest.approx(0.88, abs=0.01)
    assert f["evidence"]["speed_tolerance"] == pytest.approx(0.25)
    assert default["operating_point"]["speed_tolerance"] == pytest.approx(0.25)
    gnss = diagnose(slow_run, CASE, intervals=False, speed_tolerance=0.03).to_dict()
    assert _speed_findings(gnss) == []
    assert gnss["operating_point"]["speed_tolerance"] == pytest.approx(0.03)
    # The CLI's and the report's model line say it; at the default they say nothing more.
    from freqscoot.diagnosis.report import operating_point_text
    assert "known to ±3 %; no speed error sought" in operating_point_text(gnss)
    assert "known to" not in operating_point_text(default)
    # A tolerance that does not reach the error leaves it unnamed too (the scan's minimum on its edge).
    narrow = diagnose(slow_run, CASE, intervals=False, speed_tolerance=0.08).to_dict()
    assert _speed_findings(narrow) == []


def test_speed_tolerance_range_is_checked():
    run = SimpleNamespace(channels={"deck": np.zeros(10)}, sample_rate_hz=100.0)
    with pytest.raises(FreqscootError, match=r"speed_tolerance = 0\.5: must be within \[0, 0\.4\]"):
        diagnose(run, CASE, speed_tolerance=0.5)


def test_cli_speed_tolerance_refused_before_the_run_is_read(tmp_path, capsys):
    from freqscoot.cli import main

    code = main(["diagnose", str(tmp_path / "RUN.csv"), "--speed-tolerance", "-0.1", "--json", str(tmp_path / "o.json")])
    err = capsys.readouterr().err
    assert code == 2 and "--speed-tolerance = -0.1: must be within [0, 0.4]" in err and "Traceback" not in err


def test_a_gpx_track_is_a_gnss_speed_and_a_csv_is_not(tmp_path, capsys):
    pytest.importorskip("gpxpy")
    from freqscoot.measured import read_run
    from test_measured_rides import _gpx, _run_with_trace

    times = [f"2021-07-15T13:19:{s:02d}Z" for s in range(0, 8)]
    run, trace = _run_with_trace(tmp_path, _gpx(times), ".gpx", {"start_time": "2021-07-15T13:19:02Z"})
    assert read_run(run, speed=trace).speed_profile.gnss
    from freqscoot.cli import main
    assert main(["inspect", str(run), "--speed", str(trace)]) in (0, None)
    assert "a GNSS track: diagnose takes it as known" in capsys.readouterr().out
    (tmp_path / "csv").mkdir()
    run, trace = _run_with_trace(tmp_path / "csv", "time [s],Speed [m/s]\n0,5\n1,5\n2,5\n3,5\n4,5\n")
    assert not read_run(run, speed=trace).speed_profile.gnss
    main(["inspect", str(run), "--speed", str(trace)])
    assert "GNSS track" not in capsys.readouterr().out


def test_a_gnss_track_defaults_to_a_gnss_tolerance_and_says_so(slow_run):
    import dataclasses

    from freqscoot.measured.speed import SpeedProfile

    t = np.array([0.0, 60.0])
    v = np.full(2, slow_run.speed_kmh / 3.6)
    gnss = dataclasses.replace(slow_run, speed_profile=SpeedProfile(t, v, "ride.gpx", gnss=True))
    d = diagnose(gnss, CASE, intervals=False).to_dict()
    assert _speed_findings(d) == [] and d["operating_point"]["speed_tolerance"] == pytest.approx(0.03)
    (n,) = [r for r in d["data_note_kinds"] if r["kind"] == "speed"]
    assert n["numbers"]["speed_tolerance"] == pytest.approx(0.03) and "ride.gpx" in n["text"]
    # Told otherwise, the user is obeyed: a speedometer error is sought and found, and no note.
    d = diagnose(gnss, CASE, intervals=False, speed_tolerance=0.25).to_dict()
    assert len(_speed_findings(d)) == 1
    assert not [r for r in d["data_note_kinds"] if r["kind"] == "speed"]
