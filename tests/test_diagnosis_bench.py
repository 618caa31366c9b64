"""The diagnosis on data its own model did not make (issue #8): the test bench (freqscoot.testbench).

Runs are 60 s at 1 kHz; the bench draws its scooter, road and sensors per seed, so every
run differs from the model by calibration differences (masses, positions, tires, rider)
besides any named effect. Only :func:`freqscoot.diagnosis.scoring.grade_bench` reads the
truth. The false-alarm design rate is 1 % per run (:mod:`freqscoot.diagnosis.significance`):
over 20 runs the issue's "at most one run with a narrow finding" then fails by chance with
probability < 2 % if the design holds.

Seeds: 20 without a named effect under each riding condition used (23 km/h on a class A/B
road; 6 km/h on a class A road, :data:`~freqscoot.diagnosis.scoring.QUIET`, where a plausible
sensor floor shows), 10 per named effect. Every criterion of the issue is asserted for every
named effect of the bench; where the diagnosis falls short the test is a strict xfail whose
reason gives the measured count (``python benchmarks/bench_diagnosis.py`` prints the same
table), so a change that meets it shows as an unexpected pass. The road cut-off has its own
file (tests/test_diagnosis_road_cutoff.py).
"""

import numpy as np
import pytest

from freqscoot.diagnosis.scoring import BENCH_CONDITIONS, QUIET, run_bench

from shortfall import known

CLEAN_SEEDS = range(100, 120)
EFFECT_SEEDS = range(10)
EFFECTS = ("periodic_excitation", "speed_mismatch", "unmodelled_mode", "sensor_noise", "rider_input",
           "orientation_leak")
#: Effects with a frequency of their own (the true wheel rotation, the wheelbase ripple at the
#: true speed, the coupled mode).
WITH_FREQUENCY = ("periodic_excitation", "speed_mismatch", "unmodelled_mode")

#: (criterion, cause) -> the measured shortfall (strict xfail), seeds as above, 60 s at 1 kHz.
SHORTFALL = {
    ("hit", "unmodelled_mode"): "2/10: the battery pack's coupled mode (ζ 0.07-0.21, above the templates' 1-4 %) shows as a "
                                "peak followed by a notch on the rear hub and a notch on the deck of up to 10 dB, "
                                "with the wheelbase ripple above it changed; within a template's window of 5 ζ·f₀ "
                                "its log peak is nearly the quadratic continuum, and calibrations take its energy",
    ("frequency", "unmodelled_mode"): "0/10 within 5 % of the coupled mode",
    ("hit", "rider_input"): "0/10: through the bench's structure the drawn 30-60 N pushes (ankle 7.5-15 N·m) change "
                            "the channels' PSDs by -0.1 to +0.9 dB at 1-4 Hz (benchmarks/bench_low_band.py): a "
                            "scooter on tires follows the road below its bounce mode, so the push is not in the "
                            "data at the drawn sizes",
    ("criterion", "speed_mismatch"): "0/10: the speed step gains 0.9-2.2 dB over its band (5.2-6.3 -> 3.3-4.7 dB; "
                                     "1.2-2.9 dB judged on the final model: 4.2-5.7 dB without it, 2.3-3.1 dB with "
                                     "it; 2026-12-22): the bench's structural differences that no calibration of the "
                                     "model covers stay in the band",
    ("criterion", "unmodelled_mode"): "0/10 (2 found)",
    ("criterion", "rider_input"): "0/10 (none found)",
    ("criterion", "orientation_leak"): "8/10 (9 found; seed 4 gains 2.96 dB over the finding band from 3.70 dB "
                                       "before, 0.74 dB after; seed 1's leak, rigid-frame share 0.71 against 0.65, "
                                       "buys less than its information-criterion price in the model's band)",
}


def _known(criterion, causes):
    return known(SHORTFALL, criterion, causes)


@pytest.fixture(scope="module")
def clean():
    # The road runs with the final model's intervals (the road exponent's set-apart is tested on them).
    road = [run_bench(s, ())[:2] for s in CLEAN_SEEDS]
    return {"road": [g for g, _ in road], "road_results": [r for _, r in road],
            "quiet": [run_bench(s, (), intervals=False, **QUIET)[0] for s in CLEAN_SEEDS]}


@pytest.fixture(scope="module")
def named():
    return {c: [run_bench(s, (c,), intervals=False, **BENCH_CONDITIONS.get(c, {}))[0]["named"][0]
                for s in EFFECT_SEEDS] for c in EFFECTS}


@pytest.mark.parametrize("condition", _known("clean", ["road", "quiet"]))
def test_no_named_effect_at_most_one_run_with_a_narrow_finding(clean, condition):
    runs = [g["narrow_findings"] for g in clean[condition]]
    assert sum(bool(r) for r in runs) <= 1, runs


def test_a_road_exponent_the_data_do_not_tell_from_the_models_is_no_finding(clean):
    """The bench's road has ISO 8608's w = 2 exactly (its scooter differs from the model, its road
    does not). Where the final model's 95 % interval of the fitted w holds 2, the exponent is set
    apart as consistent with the model (``causes.road.refit_waviness``), so at a nominal coverage of
    95 % at most ``len(CLEAN_SEEDS) − COVERAGE_PASS`` runs name it (binomial, 1 %). Until
    2026-12-25 the information criterion alone named it in 18 of 20 runs, at w = 1.70-2.76. A
    long-wave break is judged by its extra exponent Δw_L, whose model value is 0."""
    from scipy.stats import binom

    n = len(CLEAN_SEEDS)
    coverage_pass = max(k for k in range(n + 1) if binom.cdf(k - 1, n, 0.95) <= 0.01)
    named = [[e["name"] for e in r["extensions"] if e["cause"] == "road_waviness"] for r in clean["road_results"]]
    assert sum(bool(x) for x in named) <= n - coverage_pass, named
    for r in clean["road_results"]:
        for c in r["consistent_with_model"]:
            if c["cause"] == "road_waviness":
                assert c["model_value"] == {"road_waviness": 2.0, "longwave_slope": 0.0}[c["parameter"]]
                assert c["interval_95"] is None or c["interval_95"][0] <= c["model_value"] <= c["interval_95"][1]


@pytest.mark.parametrize("cause", _known("hit", EFFECTS))
def test_right_cause(named, cause):
    assert sum(r["hit"] for r in named[cause]) >= 9, [r["hit"] for r in named[cause]]


@pytest.mark.parametrize("cause", _known("frequency", WITH_FREQUENCY))
def test_frequency_from_the_data_within_5_percent(named, cause):
    """Against the bench's true frequency (wheel rotation at the true speed and rolling
    radius; the wheelbase ripple at the true speed; the coupled mode), not the logged v/(πD) or v/p."""
    ok = sum(r["frequency_error"] is not None and r["frequency_error"] <= 0.05 for r in named[cause])
    assert ok >= 9, [r["frequency_error"] for r in named[cause]]


@pytest.mark.parametrize("cause", _known("floor", ["sensor_noise"]))
def test_sensor_floor_fitted_at_the_true_density(named, cause):
    """Grade what the fit returns: the floors within FLOOR_AGREEMENT of the sensors' densities."""
    assert sum(r["floor_right"] for r in named[cause]) >= 9, [r["floor_right"] for r in named[cause]]


@pytest.mark.parametrize("cause", _known("other", EFFECTS))
def test_no_other_narrow_finding(named, cause):
    assert sum(not r["extra_narrow_findings"] for r in named[cause]) >= 9, [r["extra_narrow_findings"]
                                                                              for r in named[cause]]


@pytest.mark.parametrize("cause", _known("criterion", EFFECTS))
def test_gain_criterion(named, cause):
    ok = sum(r["criterion_met"] for r in named[cause])
    assert ok >= 9, [(r["judged_gain_db"], r["finding_band_error_before_db"], r["finding_band_error_after_db"])
                     for r in named[cause]]


def test_lines_not_at_the_logged_wheel_frequency(named):
    """The bench's wheel turns at v_true/(2π R_e), not at v/(πD) of the model: the reported
    fundamental is estimated from the data, within 0.5 % of the true one (median)."""
    errs = [r["frequency_error"] for r in named["periodic_excitation"] if r["frequency_error"] is not None]
    assert np.median(errs) < 0.005


def test_a_floor_accepted_before_the_road_end_is_refitted():
    """Quiet seed 5: the floors are accepted first, against the model's road cut at 17 Hz, on all
    four channels. Re-fitted after the contact patch is in, the deck's (no added noise: 59 µg/√Hz,
    fitted 4.8× that without the re-fit) is gone, the three noisy channels' are at their density."""
    from freqscoot.diagnosis import diagnose
    from freqscoot.testbench import bench_run
    from freqscoot.testbench.grading import floor_is_the_sensors

    b = bench_run(5, ("sensor_noise",), None, duration_s=60.0, fs=1000.0, **QUIET)
    res = diagnose(b.run, None, axes=b.axes, intervals=False).to_dict()
    assert res["findings"][0]["cause"] == "sensor_noise"
    ext = next(e for e in res["extensions"] if e["cause"] == "sensor_noise")
    named = next(e for e in b.truth.to_dict()["named"] if e["cause"] == "sensor_noise")
    assert set(ext["parameters"]["floor_m2_s4_per_hz"]) == set(named["parameters"]["channels"])
    assert floor_is_the_sensors(b.truth, res)
