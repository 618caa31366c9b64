"""benchmarks/bench_real_rides.py: skips without data, and runs end to end on a session in the
public pavement set's layout (written by tests/ride_fixtures.py; no recording is shipped)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

try:
    import ride_fixtures as rf
except ImportError:  # pragma: no cover
    from tests import ride_fixtures as rf

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_real_rides.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_real_rides", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_skips_cleanly_without_data(bench, tmp_path, capsys):
    assert bench.main(["--data", str(tmp_path / "absent")]) == 0
    assert "skip:" in capsys.readouterr().out


def test_runs_on_a_session_in_the_sets_layout(bench, tmp_path, capsys):
    name = "20990101_000000"
    session = tmp_path / "pavement_data" / name
    session.mkdir(parents=True)
    rf.pavement_session(session, name=name, duration_s=40.0)
    (session / f"{name}.toml").unlink()          # the script writes its own sidecar
    out_json = tmp_path / "res.json"
    assert bench.main(["--data", str(session.parent), "--sensitivity", "0", "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    row = next(line for line in out.splitlines() if line.startswith(f"| {name} |"))
    assert "FAILED" not in row, row
    import json
    res = json.loads(out_json.read_text())["sessions"][name]
    # The script read what the fixture holds: 198 Hz, ~36 s at 23 km/h after the 4 s standing start,
    # gyro axes present, tilt 15.3° (rotation(15, 3)).
    assert abs(res["data"]["rate_hz"] - 197.8) < 0.5
    assert 30 < res["data"]["duration_s"] < 37
    assert abs(res["speed"]["mean_kmh"] - 23.0) < 0.5
    assert "handlebar_gyro_x" in res["data"]["axes"]
    assert abs(res["data"]["tilt"][0] - rf_tilt()) < 0.3
    assert "Consistency over 1 rides" in out


def rf_tilt() -> float:
    import numpy as np
    up = rf.up_vector(rf.rotation(15, 3))
    return float(np.degrees(np.arccos(np.max(np.abs(up)))))
