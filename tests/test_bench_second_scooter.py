"""benchmarks/bench_second_scooter.py: skips without data, and runs end to end on clips in the
oakwood44267/scooter layout (written by tests/ride_fixtures.py; no recording is shipped)."""

from __future__ import annotations

import json

import pytest

try:
    import benchmark_scripts
    import ride_fixtures as rf
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts
    from tests import ride_fixtures as rf


bench = benchmark_scripts.module_fixture("bench_second_scooter")


def test_runs_on_clips_in_the_sets_layout(bench, tmp_path, capsys):
    # 10 street clips of the reference at 23 km/h and 6 parked ones of white noise at 5 mm/s²/√Hz:
    # the raw files go through the reader (headerless, 10 ms stamps), the standing floor is the
    # fixture's density, the diagnosis runs at the speed given.
    rf.pi_logger_session(tmp_path, "street", clips=10)
    rf.pi_logger_session(tmp_path, "standing", clips=6, moving=False, seed=4)
    (tmp_path / "sidewalk" / "good").mkdir(parents=True)
    out_json = tmp_path / "res.json"
    assert bench.main(["--data", str(tmp_path), "--speeds", "23", "--mass", "80", "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    res = json.loads(out_json.read_text())
    (name,) = res["sessions"]
    r = res["sessions"][name]
    assert "error" not in r, r
    assert r["clips"] == 10 and "quantised_clock" in r["notes"]
    (floor,) = res["standing"].values()
    # The median of a chi-square PSD over ~110 bins of ~2·65 windows each: within 5 % of the truth.
    assert floor["median_m_s2_rthz"] == pytest.approx(0.005, rel=0.05)
    # The parked run diagnosed: a white floor, fitted at the fixture's density (no road to speak of).
    assert floor["diagnosis"]["findings"] == ["sensor_noise"], floor["diagnosis"]
    assert floor["diagnosis"]["floor_m_s2_rthz"] == [pytest.approx(0.005, rel=0.1)]
    assert "no session got a sensor_noise finding" in out
    assert "Consistency over 1 rides" in out

