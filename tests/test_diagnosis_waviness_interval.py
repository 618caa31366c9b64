"""The road exponent's finding gets a 95 % interval in the final model, as the calibrations do,
and is set apart where that interval holds the model's own w (issue #8 items 3, 4, 7).

Runs of the project's own model (:func:`freqscoot.diagnosis.generator.hidden_effect_run`,
60 s at 1 kHz) with a road exponent w drawn in 1.2-1.5 or 2.6-3.0 instead of the model's 2:
the diagnosis names ``road_waviness``, and its interval (the profile of the misfit over w,
deviance scaled to the sandwich variance, :func:`freqscoot.diagnosis.causes.road.refit_waviness`)
must contain the estimate, be the profile's own level set and cover the generator's w at the
nominal rate. The test bench's runs, whose road has w = 2 exactly, are in
tests/test_diagnosis_bench.py.
"""

import numpy as np
import pytest
from scipy.stats import binom

from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.causes.calibration import consistent_record, holds_model_value, profiled_value
from freqscoot.diagnosis.generator import hidden_effect_run
from freqscoot.identification.intervals import CHI2_95

SEEDS = range(10)
#: Fewest covered runs of len(SEEDS) at a nominal 95 % coverage: below it the count has
#: binomial probability ≤ 1 % (7 of 10).
COVERAGE_PASS = max(k for k in range(len(SEEDS) + 1) if binom.cdf(k - 1, len(SEEDS), 0.95) <= 0.01)


@pytest.fixture(scope="module")
def runs():
    out = []
    for s in SEEDS:
        sr = hidden_effect_run(s, "road_waviness")
        out.append((sr, diagnose(sr.run, sr.config)))
    return out


def _waviness(d):
    return [(f, e) for f, e in zip(d.findings, d.extensions) if f["cause"] == "road_waviness"]


def _chi2(d, w):
    """The final model's misfit with the road exponent at ``w``, road level re-fitted."""
    return d.context.chi2(d.context.fit_level(d.state_after.with_(waviness=w)))


def test_named_with_its_interval_holding_the_estimate(runs):
    for sr, d in runs:
        (f, e), = _waviness(d)
        ev = f["evidence"]
        w = e["parameters"]["waviness"]
        assert w == pytest.approx(float(d.state_after.waviness), rel=1e-12)     # the final model's value
        assert d.to_dict()["road"]["waviness"] == pytest.approx(w, rel=1e-12)
        assert ev["identifiable"] is True and ev["estimate"] == w, ev["interval_note"]
        lo, hi = ev["interval_95"]
        assert lo < w < hi
        assert not holds_model_value(ev, ev["road_parameter_model_value"])      # so it stays a finding
        assert ev["road_parameter"] == "waviness" and ev["road_parameter_model_value"] == 2.0
        assert f"w = {w:.3g}" in ev["statement"]
        assert "road roll-off" not in ev["interval_nuisance"] or np.isfinite(d.state_after.cutoff_slope)


def test_interval_is_the_profile_level_set(runs):
    """At each end the profiled misfit has risen by λ·χ²₁,₀.₉₅ (10 % allows the cubic term between
    grid points), and the estimate is the profile's minimum."""
    for _, d in runs[:3]:
        (f, e), = _waviness(d)
        ev = f["evidence"]
        w = e["parameters"]["waviness"]
        chi_hat = d.context.chi2(d.state_after)
        crit = ev["interval_scale"] * CHI2_95
        for end in ev["interval_95"]:
            assert _chi2(d, end) - chi_hat == pytest.approx(crit, rel=0.1), end
        lo, hi = ev["interval_95"]
        for v in (w - 0.1 * (w - lo), w + 0.1 * (hi - w)):
            assert _chi2(d, v) - chi_hat > -1e-3 * crit, v


def test_coverage_of_the_generators_exponent(runs):
    covered = 0
    for sr, d in runs:
        truth = sr.truth[0]["waviness"]
        (f, _), = _waviness(d)
        lo, hi = f["evidence"]["interval_95"]
        covered += lo <= truth <= hi
    assert covered >= COVERAGE_PASS, f"{covered}/{len(SEEDS)} intervals cover the generator's w"


def test_an_exponent_whose_interval_holds_the_models_is_set_apart():
    """The record the diagnosis reports under ``consistent_with_model`` for a road exponent: the
    value the final model keeps, the interval and the model's w in words."""
    f = {"cause": "road_waviness", "channels": ["deck"], "evidence": {
        "road_parameter": "waviness", "road_parameter_model_value": 2.0, "interval_95": [1.49, 3.73],
        "interval_scale": 812.0, "interval_note": "", "delta_chi2": 2900.0}}
    e = {"name": "road_exponent", "parameters": {"waviness": 2.61, "gd_n0_m3": 3e-5}}
    assert profiled_value(f, e) == ("road_waviness", 2.0, 2.61)
    assert holds_model_value(f["evidence"], 2.0)
    rec = consistent_record(f, e)
    assert (rec["parameter"], rec["model_value"], rec["best_value"]) == ("road_waviness", 2.0, 2.61)
    assert "the road's PSD exponent" in rec["statement"] and "1.49-3.73" in rec["statement"]
    # A long-wave break: its extra exponent Δw_L, whose model value 0 is its range's end. With the
    # exponent fitted beside it (k = 3), it is consistent with the model only where w's interval holds 2 too.
    ev = {"road_parameter": "longwave_slope", "road_parameter_model_value": 0.0, "interval_95": [0.0, 0.9],
          "interval_note": "the interval reaches the plausible range's lower end"}
    e = {"name": "road_exponent_break", "parameters": {"waviness": 1.8, "longwave_slope": 0.28, "break_n_cycles_m": 0.9}}
    assert profiled_value({"cause": "road_waviness", "evidence": ev}, e) == ("longwave_slope", 0.0, 0.28)
    assert holds_model_value(ev, 0.0)
    assert holds_model_value({**ev, "waviness_check": {"model_value": 2.0, "interval_95": [1.5, 2.2]}}, 0.0)
    assert not holds_model_value({**ev, "waviness_check": {"model_value": 2.0, "interval_95": [1.5, 1.9]}}, 0.0)
    assert "long-wave break" in consistent_record({"cause": "road_waviness", "channels": [], "evidence": ev},
                                                  e)["statement"]
    # No profiled road parameter (an older diagnosis, or one run without intervals): not profiled.
    assert profiled_value({"cause": "road_waviness", "evidence": {}}, {"parameters": {"waviness": 2.0}}) is None


def test_report_page_shows_the_exponent_with_its_interval(runs):
    import matplotlib.pyplot as plt

    from freqscoot.diagnosis.report import finding_figure

    _, d = runs[0]
    k = [f["cause"] for f in d.findings].index("road_waviness")
    fig = finding_figure(d, k)
    ax2 = fig.axes[-1]
    labels = ax2.get_legend_handles_labels()[1]
    assert "95 % interval (final model)" in labels and "model value" in labels
    assert ax2.get_xscale() == "linear" and ax2.get_xlabel() == "road_waviness"
    plt.close(fig)
