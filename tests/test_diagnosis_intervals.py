"""Calibration intervals of the diagnosis are those of its final model (issue #8 items 4, 7).

Runs of the project's own model (:func:`freqscoot.diagnosis.generator.hidden_effect_run`,
60 s at 1 kHz) with a road cut-off the model lacks and a tire stiffness mismatch: the
diagnosis accepts the cut-off and the stiffness, and the stiffness's interval must be
computed with the fitted cut-off in the model (a nuisance), contain the reported estimate,
be the profile's own level set, and cover the generator's value at the nominal rate.
"""

import numpy as np
import pytest
from scipy.stats import binom

from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.causes.calibration import CALIBRATION_CAUSES
from freqscoot.diagnosis.generator import hidden_effect_run
from freqscoot.identification.intervals import CHI2_95

SEEDS = range(16)
EFFECTS = ("road_cutoff", "stiffness_mismatch")
#: Fewest covered runs of len(SEEDS) at a nominal 95 % coverage: below it the count has
#: binomial probability ≤ 1 % (13 of 16).
COVERAGE_PASS = max(k for k in range(len(SEEDS) + 1) if binom.cdf(k - 1, len(SEEDS), 0.95) <= 0.01)


@pytest.fixture(scope="module")
def runs():
    out = []
    for s in SEEDS:
        sr = hidden_effect_run(s, EFFECTS)
        out.append((sr, diagnose(sr.run, sr.config)))
    return out


def _calibrations(d):
    return [(f, e) for f, e in zip(d.findings, d.extensions) if f["cause"] in CALIBRATION_CAUSES]


def _chi2(d, path, value):
    """The diagnosis's misfit of its final model with ``path`` at ``value``, road level re-fitted."""
    st = d.state_after
    return d.context.chi2(d.context.fit_level(st.with_(config=st.config.replace(**{path: value}))))


def test_estimate_inside_its_interval_of_the_final_model(runs):
    n_cutoff = 0
    for sr, d in runs:
        for f, e in _calibrations(d):
            ev = f["evidence"]
            path = ev["parameter"]
            est = e["parameters"][path]
            assert est == pytest.approx(float(d.state_after.config[path]), rel=1e-12)   # the final model's value
            assert ev["identifiable"] is True, ev["interval_note"]
            lo, hi = ev["interval_95"]
            assert lo < est < hi, (sr.truth, est, ev["interval_95"])
            assert "lacks" not in ev["interval_note"]
            if "road_cutoff" in d.causes:
                n_cutoff += 1
                assert "road lambda_min" in ev["interval_nuisance"]
    assert n_cutoff >= len(SEEDS) // 2           # the runs test what they are meant to


def test_interval_is_the_profile_level_set(runs):
    """At each end the profiled misfit has risen by λ·χ²₁,₀.₉₅ (ends interpolated in √Δχ²
    between grid points σ apart: exact for a quadratic profile; 10 % allows the cubic term),
    and the estimate is the profile's minimum (a step of a tenth of the half-width either
    way does not lower the misfit beyond the χ² of rounding)."""
    for _, d in runs[:4]:
        for f, e in _calibrations(d):
            ev = f["evidence"]
            path = ev["parameter"]
            est = e["parameters"][path]
            chi_hat = d.context.chi2(d.state_after)
            crit = ev["interval_scale"] * CHI2_95
            for end in ev["interval_95"]:
                assert _chi2(d, path, end) - chi_hat == pytest.approx(crit, rel=0.1), (path, end)
            lo, hi = ev["interval_95"]
            for v in (est - 0.1 * (est - lo), est + 0.1 * (hi - est)):
                assert _chi2(d, path, v) - chi_hat > -1e-3 * crit, (path, v)


def test_coverage_of_the_generators_value(runs):
    covered, n = 0, 0
    for sr, d in runs:
        truth = next(t for t in sr.truth if t["cause"] == "stiffness_mismatch")
        path = f"tires.stiffness_scale_{truth['wheel']}"
        true_value = truth["factor"] * float(sr.config[path])
        hit = [f for f, _ in _calibrations(d) if f["evidence"]["parameter"] == path]
        n += 1
        if hit and hit[0]["evidence"]["interval_95"] is not None:
            lo, hi = hit[0]["evidence"]["interval_95"]
            covered += lo <= true_value <= hi
    assert covered >= COVERAGE_PASS, f"{covered}/{n} intervals cover the generator's value"


def test_estimate_follows_a_later_extension(runs):
    """Where an extension accepted after the calibration moves its optimum, the reported value
    is the final model's (and the acceptance-time value is kept as evidence)."""
    moved = [(f, e) for _, d in runs for f, e in _calibrations(d)
             if not np.isclose(f["evidence"]["estimate_at_acceptance"], e["parameters"][f["evidence"]["parameter"]],
                               rtol=1e-3)]
    assert moved, "no run where a later extension moved a calibration"
    for f, e in moved:
        ev = f["evidence"]
        assert ev[{"stiffness_mismatch": "stiffness_ratio", "damping_mismatch": "damping_ratio",
                   "frame_mismatch": "frame_ratio"}[f["cause"]]] == pytest.approx(
            e["parameters"][ev["parameter"]] / e["parameters"]["model_value"])


def test_a_calibration_the_final_model_does_not_identify_gets_no_number():
    """Issue #8 item 4: a parameter the data cannot identify is said to be so, not given a number.
    A calibration accepted earlier (information criterion, held-out half) can lose its
    identifiability in the final model, where other calibrations of the same mode trade against
    it (a parked second scooter's clips got "378.3 fits the data" beside "its 95 % profile interval
    covers the plausible range"). Test-bench seed 102 (30 s, no named effect): the ankle damping's
    profile interval covers its plausible range, so it holds the model's value too and is no
    finding (``consistent_with_model``, no interval); a calibration unidentifiable otherwise
    (confounded with a nuisance) keeps its finding but gets no number (the statement below)."""
    from freqscoot.diagnosis.causes.calibration import _estimate_entries
    from freqscoot.diagnosis.report import finding_summary
    from freqscoot.diagnosis.scoring import run_bench

    _, res, _ = run_bench(102, (), duration_s=30.0)
    cal = [(f, e) for f, e in zip(res["findings"], res["extensions"]) if f["cause"] in CALIBRATION_CAUSES]
    wide = [c for c in res["consistent_with_model"] if c["interval_95"] is None]
    assert [c["parameter"] for c in wide] == ["rider.ankle_damping_Nms_rad"], res["consistent_with_model"]
    assert "covering its plausible range" in wide[0]["statement"]
    assert cal and all(f["evidence"]["identifiable"] is True for f, _ in cal)
    for f, e in cal:
        value = e["parameters"][f["evidence"]["parameter"]]
        assert f["evidence"]["estimate"] == value and f"{value:.4g} fits the data" in finding_summary(f, e)
    # the unidentifiable statement itself: no number for the value the final model holds
    ev = {"statement": None, "interval_95": None, "interval_note": "confounded with wheelbase_m (r = 0.995)",
          **_estimate_entries("frame_mismatch", "frame.cg_x_m", "front_wheel", 0.5, 0.536, 0.4123, identifiable=False)}
    text = finding_summary({"evidence": ev, "cause": "frame_mismatch", "description": ""},
                           {"parameters": {"frame.cg_x_m": 0.4123, "model_value": 0.536}})
    assert ev["estimate"] is None and "no estimate" in text and "0.4123" not in text and "fits the data" not in text
    assert "frame.cg_x_m" in text and ev["interval_note"] in text


def test_a_calibration_whose_interval_holds_the_model_value_is_no_finding(runs):
    """A calibration finding says the model's parameter differs from the data's. Where its 95 %
    interval in the final model holds the model's own value (or covers the plausible range) the
    data do not show that, whatever the acceptance's information criterion said (it counts
    Welch-independent bins; the interval is widened for correlated residuals): the finding is
    set apart, reported under ``consistent_with_model``; the final model keeps its fitted value
    (its best fit). Before, 249 of 1001 calibration findings of the 608 public phone sessions read
    "... which holds the model's value: consistent with the model"."""
    from freqscoot.diagnosis.causes.calibration import holds_model_value

    set_apart = 0
    for sr, d in runs:
        res = d.to_dict()
        named = {f["evidence"]["parameter"] for f, _ in _calibrations(d)}
        for f, e in _calibrations(d):
            assert not holds_model_value(f["evidence"], e["parameters"]["model_value"]), f["evidence"]["statement"]
        for c in res["consistent_with_model"]:
            iv = c["interval_95"]
            assert iv is None or iv[0] <= c["model_value"] <= iv[1], c
            assert "holds the model's" in c["statement"]
            if c["cause"] not in CALIBRATION_CAUSES:       # a road exponent (tests/test_diagnosis_waviness_interval.py)
                continue
            set_apart += 1
            assert c["parameter"] not in named
            # the final model keeps the value it fitted (the record's best value), not the model's
            assert float(d.state_after.config[c["parameter"]]) == pytest.approx(c["best_value"], rel=1e-12)
    assert set_apart >= 1, "no run where a calibration was set apart: the test does not test it"
