"""benchmarks/bench_gyro_units.py: skips without data, and runs on a session in the public pavement
set's layout (tests/ride_fixtures.py; no recording is shipped)."""

from __future__ import annotations

import json

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts


bench = benchmark_scripts.module_fixture("bench_gyro_units")


def test_runs_on_a_session_in_the_sets_layout(bench, tmp_path, capsys):
    name = "20990101_000000"
    data = benchmark_scripts.pavement_data(tmp_path, 30.0, name)
    out_json = tmp_path / "res.json"
    assert bench.main(["--data", str(data), "--json", str(out_json)]) == 0
    assert f"| {name} |" in capsys.readouterr().out
    res = json.loads(out_json.read_text())
    r = res["sessions"][name]
    # The fixture's gyro rates are low-pass noise unrelated to its (static) accelerometer: the fit
    # finds no turning (s = 0 within 4 standard errors) and no unit can be told, either way round.
    assert abs(r["scale"]) < 4 * r["se"]
    assert r["notes"] == [] and r["swapped_deg"] is None and r["swapped_rad"] is None
    assert res["summary"]["fitted"] == 1 and res["summary"]["notes"] == 0
