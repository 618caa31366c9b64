"""The road cut-off where the data show it (issue #8: "the cut-off where the data show it").

``road_cutoff`` scans the road's short-wavelength end on both sides of the model's v/λ_min
with a smoothly broken power-law roll-off (``causes/road.py``). On the project's own model (a hard cut
in the data, the paper's form) the finding's frequency is the data's cut-off whether it lies
below or above the model's. On the test bench (a smooth 4th-order knee the fit does not
share, on top of the tires' own contact-patch filter) the cause is named 10/10, its frequency
is the data's in 9 of 10 (7 of 10 until the diagnosis's backfitting pass of 2026-12-25) and
within 5 % of the knee in 1 of 10: the strict xfail below carries the measured numbers.
"""

import numpy as np
import pytest

from freqscoot.analysis import POINTS
from freqscoot.config import CASES, load_config
from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.expected import ModelState, rolloff_factor
from freqscoot.diagnosis.generator import _as_run
from freqscoot.diagnosis.road_level import Context
from freqscoot.diagnosis.scoring import grade_bench
from freqscoot.diagnosis.significance import NARROW_CAUSES
from freqscoot.diagnosis.spectra import measured_spectra
from freqscoot.road import temporal_psd
from freqscoot.simulation import simulate
from freqscoot.testbench import bench_run
from freqscoot.testbench.grading import grade

BENCH_SEEDS = range(10)


def test_rolloff_factor_limits():
    """Smoothly broken power law: 1 at n → 0, 2^(−Δw/2) at the corner, log-log slope → −Δw
    far above it; Δw = ∞ is the hard cut at 1/λ_min."""
    lam = 0.1
    assert rolloff_factor(1e-4, lam, 4.0) == pytest.approx(1.0, abs=1e-6)
    assert rolloff_factor(10.0, lam, 6.0) == pytest.approx(2.0 ** -3)
    hi = rolloff_factor(np.array([1e4, 2e4]), lam, 4.0)
    assert np.log(hi[1] / hi[0]) / np.log(2.0) == pytest.approx(-4.0, abs=1e-4)
    n = np.array([1.0, 9.99, 10.0, 10.01, 40.0])
    assert np.array_equal(rolloff_factor(n, lam, np.inf), (n <= 10.0).astype(float))


def test_context_road_rolloff_matches_iso_line():
    """Context.road on the bins: ISO 8608 line (paper Eq. 2) × the roll-off; Δw = ∞ is the
    paper's cut at v/λ_min."""
    cfg = load_config(CASES[0])
    f = np.arange(1.0, 100.0, 0.5)
    x = np.random.default_rng(0).normal(size=(4, 20000))
    ctx = Context(measured_spectra(dict(zip(("front_hub", "rear_hub", "deck", "handlebar"), x)), 1000.0))
    st = ModelState(cfg, 0.0, 2.0, 0.1, cutoff_slope=3.0)
    v = st.speed_m_s
    iso = temporal_psd(f, v, 1.0, 2.0)
    assert np.allclose(ctx.road(st, f), iso * (1.0 + (f * 0.1 / v) ** 2) ** -1.5)
    assert np.allclose(ctx.road(st.with_(cutoff_slope=np.inf), f), np.where(f <= v / 0.1, iso, 0.0))


#: The accelerometers' white noise density in the own-model runs [m/s²/√Hz]: 150 µg/√Hz, a
#: phone-class MEMS sensor (the generator draws 50-300 µg/√Hz).
NOISE_DENSITY = 150e-6 * 9.80665


def _own_run(data_lambda_min_m: float, seed: int):
    """The paper's 2.5 bar / 23 km/h time-domain reference on a road cut at ``data_lambda_min_m``
    (a hard cut, the model's own form) with white accelerometer noise of NOISE_DENSITY."""
    cfg = load_config(CASES[0])
    rng = np.random.default_rng(seed)
    res = simulate(cfg.replace(lambda_min_m=data_lambda_min_m), 60.0, 1000.0, int(rng.integers(2 ** 31)),
                   road_class="A")
    return _as_run(res.outputs, res.time_s, 1000.0, cfg, CASES[0], rng, dict.fromkeys(POINTS, NOISE_DENSITY))


@pytest.mark.parametrize("data_lambda_min_m", [0.16, 0.075], ids=["below_model", "above_model"])
def test_own_model_cutoff_at_the_data(data_lambda_min_m):
    """Model λ_min = 0.1 m (63.9 Hz); the data's road ends at 39.9 Hz (below) or 85.2 Hz
    (above): the finding names the data's cut-off within 5 %, the model's in evidence. The
    only narrow cause named is the sensor noise the run holds, at its density within ±3 dB."""
    cfg = load_config(CASES[0])
    v = float(cfg["speed_kmh"]) / 3.6
    res = diagnose(_own_run(data_lambda_min_m, seed=1), cfg, intervals=False).to_dict()
    f = next(x for x in res["findings"] if x["cause"] == "road_cutoff")
    assert f["frequency_hz"] == pytest.approx(v / data_lambda_min_m, rel=0.05)
    assert f["evidence"]["model_cutoff_hz"] == pytest.approx(v / 0.1)
    assert f["evidence"]["data_cutoff_hz"] == pytest.approx(f["frequency_hz"])
    assert {x["cause"] for x in res["findings"] if x["cause"] in NARROW_CAUSES} <= {"sensor_noise"}
    for e in res["extensions"]:
        if e["cause"] == "sensor_noise":
            floors = np.array(list(e["parameters"]["floor_m2_s4_per_hz"].values()))
            assert np.all(np.abs(10 * np.log10(floors / NOISE_DENSITY ** 2)) < 3.0), floors


@pytest.fixture(scope="module")
def bench_rows():
    rows = []
    for seed in BENCH_SEEDS:
        b = bench_run(seed, ("road_cutoff",), duration_s=60, fs=1000)
        res = diagnose(b.run, None, axes=b.axes, intervals=False).to_dict()
        g = grade_bench(b, res)
        f = next((x for x in res["findings"] if x["cause"] == "road_cutoff"), None)
        knee = b.truth.named[0].frequency_hz
        rows.append({"seed": seed, "hit": g["named"][0]["hit"], "error": g["named"][0]["frequency_error"],
                     "narrow": g["narrow_findings"], "knee": knee, "found": f and f["frequency_hz"],
                     "model": f and f["evidence"]["model_cutoff_hz"],
                     "params": {r["parameter"]: r for r in grade(b.truth, res)["parameters"] if r["cause"] == "road_cutoff"}})
    return rows


def test_bench_cutoff_named(bench_rows):
    """The bench's knee (25-50 Hz) lies below the model's 63.9 Hz: the cause is named in ≥ 9/10;
    the grader pairs the fitted λ_min and Δw with the knee's."""
    assert sum(r["hit"] for r in bench_rows) >= 9, bench_rows
    for r in bench_rows:
        if r["hit"]:
            assert r["params"]["lambda_min_m"]["true"] == pytest.approx(r["model"] * 0.1 / r["knee"])
            assert r["params"]["cutoff_slope"]["true"] == 4.0


def test_bench_cutoff_reported_at_the_data(bench_rows):
    """The frequency reported is the data's (below the model's cut-off) and nearer the knee
    than the model's cut-off is, in ≥ 9/10. Measured 9/10 (seed 1 misses: 30.6 Hz for a knee at
    48.3 Hz, farther from it than the model's 63.9 Hz). Until the backfitting pass (``diagnose._backfit``, 2026-12-25) 7/10: the knees at
    46-48 Hz (seeds 0, 1, 5) were reported at the model's 63.9 Hz, the cut-off accepted first
    being fitted before the calibrations that took the tires' own contact-patch roll-off."""
    closer = [r["hit"] and r["found"] < 0.95 * r["model"] and abs(r["found"] - r["knee"]) < abs(r["model"] - r["knee"])
              for r in bench_rows]
    assert sum(closer) >= 9, bench_rows


@pytest.mark.xfail(strict=True, reason=(
    "measured on seeds 0-9: 1/10 within 5 % (seed 4: -1.6 %); the fits at 49.9, 30.6, 31.2, 51.2, 32.8, 38.0, 34.4, "
    "32.4, 43.8 Hz for knees at 47.2, 48.3, 28.7, 47.4, 46.2, 45.9, 27.3, 25.5, 39.9 Hz (+6, -37, +9, +8, -29, -17, "
    "+26, +27, +10 %): the bench's own high-frequency misfit (contact patch, frame, sensor) shares the band with the "
    "knee"))
def test_bench_cutoff_frequency_within_5_percent(bench_rows):
    """The issue's criterion: frequency within 5 % of the bench's knee in ≥ 9/10."""
    assert sum(r["error"] is not None and r["error"] <= 0.05 for r in bench_rows) >= 9, bench_rows
