"""benchmarks/bench_real_rides.py: skips without data, and runs end to end on a session in the
public pavement set's layout (written by tests/ride_fixtures.py; no recording is shipped)."""

from __future__ import annotations

import numpy as np
import pytest

try:
    import benchmark_scripts
    import ride_fixtures as rf
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts
    from tests import ride_fixtures as rf


bench = benchmark_scripts.module_fixture("bench_real_rides")


def test_runs_on_a_session_in_the_sets_layout(bench, tmp_path, capsys):
    name = "20990101_000000"
    data = benchmark_scripts.pavement_data(tmp_path, 40.0, name)
    out_json = tmp_path / "res.json"
    assert bench.main(["--data", str(data), "--sensitivity", "0", "--json", str(out_json)]) == 0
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
    # Its speed is the GNSS trace's, and the diagnosis was told how good that is.
    assert res["speed_tolerance"] == pytest.approx(bench.GNSS_SPEED_TOLERANCE)
    assert "handlebar_gyro_x" in res["data"]["axes"]
    assert abs(res["data"]["tilt"][0] - rf_tilt()) < 0.3
    assert "Consistency over 1 rides" in out


def rf_tilt() -> float:
    import numpy as np
    up = rf.up_vector(rf.rotation(15, 3))
    return float(np.degrees(np.arccos(np.max(np.abs(up)))))


def _trend_rides(rng, day_offsets, slope_hz_per_kmh, n_per_day=6):
    """Rides of three days, each with a front wheel-hop calibration at f = 24 + day offset +
    slope·(v − 18) + scatter (0.3 Hz rms)."""
    ok = {}
    for d, off in enumerate(day_offsets):
        for k in range(n_per_day):
            v = float(rng.uniform(12.0, 26.0))
            f = 24.0 + off + slope_hz_per_kmh * (v - 18.0) + float(rng.normal(0.0, 0.3))
            ok[f"2021090{d + 1}_{k:06d}"] = {"speed": {"mean_kmh": v}, "findings": [
                {"cause": "frame_mismatch", "mode": "front_wheel", "frequency_hz": f}]}
    return ok


def test_mode_speed_trend_tells_a_speed_trend_from_a_day_offset(bench, capsys):
    """A trend within days is found within days; a day-to-day offset that happens to line up with
    the days' speeds is a strong trend across rides but not within days."""
    rng = np.random.default_rng(3)
    within = bench.mode_speed_trend(_trend_rides(rng, (0.0, 0.0, 0.0), -0.25))["front_wheel"]
    assert within["spearman_rho"] < -0.5 and within["within_day_permutation_p"] < 0.01
    assert within["slope_hz_per_kmh"] == pytest.approx(-0.25, abs=0.08)
    # No speed effect, but the fast day's frequencies are 2.5 Hz lower: speeds by day.
    ok = {}
    for d, (off, lo, hi) in enumerate(((0.0, 12.0, 16.0), (-1.0, 16.0, 21.0), (-2.5, 21.0, 26.0))):
        for k in range(6):
            ok[f"2021090{d + 1}_{k:06d}"] = {"speed": {"mean_kmh": float(rng.uniform(lo, hi))}, "findings": [
                {"cause": "frame_mismatch", "mode": "front_wheel", "frequency_hz": 24.0 + off + float(rng.normal(0, 0.3))}]}
    days = bench.mode_speed_trend(ok)["front_wheel"]
    assert days["spearman_rho"] < -0.7 and days["p"] < 0.01
    assert days["within_day_permutation_p"] > 0.05
    assert "front wheel mode" in capsys.readouterr().out


def test_ripple_summary_gives_the_wheelbase_a_speed_finding_stands_for(bench, capsys):
    ok = {"a": {"config": "paper-2.5bar-23kmh", "findings": [
              {"cause": "speed_mismatch", "parameters": {"speed_kmh": 24.38, "logged_speed_kmh": 23.0}}]},
          "b": {"config": "paper-2.5bar-23kmh", "findings": [
              {"cause": "frame_mismatch", "parameter": "wheelbase_m", "parameters": {"wheelbase_m": 0.77}}]}}
    out = bench.ripple_summary(ok)
    assert out["speed_mismatch_rides"] == 1 and out["wheelbase_rides"] == 1
    assert out["equivalent_wheelbase_m_quartiles"][1] == pytest.approx(0.8 * 23.0 / 24.38)
    assert out["wheelbase_m_quartiles"] == pytest.approx([0.77, 0.77, 0.77])
    assert "a wheelbase of 0.755 m" in capsys.readouterr().out
    assert bench.ripple_summary({"c": {"config": "paper-2.5bar-23kmh", "findings": []}}) == {}


def test_mode_trend_needs_more_than_one_speed(bench):
    # All rides at one sidecar speed (no speed trace): there is no trend to test (a Spearman ρ of a
    # constant is NaN, and went into the table).
    ok = {f"2021090{d}_{k:06d}": {"speed": {"mean_kmh": 12.0}, "findings": [
        {"cause": "frame_mismatch", "mode": "rear_wheel", "frequency_hz": 40.0 + np.sin(k)}]}
        for d in (1, 2) for k in range(4)}
    assert bench.mode_speed_trend(ok) == {}


def test_calibration_consistency_is_also_given_over_the_split_robust_findings(bench, capsys):
    # Three rides' front-tire damping: two split-robust estimates that agree, one marginal outlier
    # whose interval excludes them; over all rides 1 of 3 pairs agree, over the robust ones 1 of 1.
    def ride(est, iv, robust):
        finding = {"cause": "damping_mismatch", "frequency_hz": 23.0, "channels": ["handlebar"],
                   "parameter": "tires.damping_front_Ns_m",
                   "parameters": {"tires.damping_front_Ns_m": est, "model_value": 100.0}, "interval_95": iv,
                   "model_value": 100.0, "split_robust": robust, "mode": "front_wheel", "model_mode_hz": 20.9,
                   "gain_criterion_met": False}
        return {"part": "bmi160", "speed": {"mean_kmh": 20.0}, "road": {"class": "A"},
                "error_db": {"before": 4.0, "after": 2.0}, "seconds": 3.0, "findings": [finding]}

    res = {"sessions": {"a": ride(150.0, [100.0, 220.0], True), "b": ride(170.0, [120.0, 240.0], True),
                        "c": ride(430.0, [300.0, 800.0], False)}}
    out = bench.consistency(res)["calibration"]["tires.damping_front_Ns_m"]
    assert out["consistent_pairs"] == [1, 3] and out["consistent_pairs_split_robust"] == [1, 1]
    assert "split-robust only (2 rides, 150-170): consistent pairs 1/1" in capsys.readouterr().out
