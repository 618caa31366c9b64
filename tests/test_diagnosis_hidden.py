"""Hidden-effect tests: the diagnosis must find what the generator hid (issue #4, item 8-9).

The generator's answer (``truth``) is read only by :func:`freqscoot.diagnosis.scoring.grade`.
Runs are 60 s at 1 kHz (the band of interest is 1-100 Hz); results are computed once
per module and shared by the tests.
"""

import numpy as np
import pytest

from freqscoot.diagnosis import CAUSES, diagnose
from freqscoot.diagnosis.generator import hidden_effect_run, paper_case_run
from freqscoot.diagnosis.scoring import grade, issue_band_errors, run_seed
from freqscoot.diagnosis.significance import NARROW_CAUSES

from shortfall import known

SEEDS = range(10)
#: Known shortfalls, measured on SEEDS (strict: a pass fails the test, so the mark goes
#: when the diagnosis improves). The mode detector is built for the test bench's false-
#: alarm rate (tests/test_diagnosis_bench.py: at most 1 of 20 clean runs with a narrow
#: finding, at most 1 of 10 speed-error runs with another narrow finding). Its templates
#: (ζ ≤ 4 %, participation 1, 0.5, 0.25: a resonance, or a resonance with the antiresonance
#: above it) find seed 3's 28 Hz mode on two channels (+20 dB, with a −22 dB notch at 55 Hz;
#: the pure-peak templates alone did not), late and 3.9 % off; seed 1's wide (p ≈ 0.9,
#: ζ ≈ 4 %) peak is placed on its flank (56.7 Hz against 37.3 Hz) and seed 6's 88.6 Hz mode,
#: whose windows leave the band, is missed. Measured alternatives, each failing a bench
#: test: windows of 8 ζ·f₀ instead of 5 (own model 10/10 named and 9/10 within 5 %; false
#: modes at the bench rider's 13-18 Hz leg resonance in 2 of 60 clean runs, 0/60 with 5);
#: templates of ζ = 8 % (own model 10/10, a false mode on a clean bench run); the wheelbase
#: ripple removed with two harmonics instead of four (own model 9/10, false modes in 3 of
#: 10 bench speed runs).
SHORTFALL = {
    ("named", "unmodelled_mode"): "7/10: seeds 1, 4 and 6 missed. Seed 1's 37.3 Hz handlebar mode (participation "
                                  "0.91, ζ 0.037) is broad in the log residual (+10 dB at 30 Hz, +23 dB at 37, +7 at "
                                  "45): its matched-filter z is about 1 against the local continuum and the tire "
                                  "derivatives. Seed 4's 40.5 Hz handlebar mode (19.6 km/h) sits on a zero of the "
                                  "model's wheelbase filter there, where a 0.46 rad front-rear phase uncertainty moves "
                                  "the model by 3.1 dB: not tested there since 2026-12-25 (causes.modes."
                                  "PHASE_SENSITIVE_DB; clean bench runs at 18 km/h got false deck modes at such zeros). "
                                  "Until 2026-12-24 a 56.7 Hz mode fitted from a 62.4 Hz peak onto its "
                                  "frequency bound counted as a hit (frequency error 52 %)",
    ("frequency", "unmodelled_mode"): "7/10 within 5 % (seeds 1, 4 and 6 missed)",
    ("criterion", "unmodelled_mode"): "7/10 (seeds 1, 4, 6)",
}


def _known(criterion, causes):
    return known(SHORTFALL, criterion, causes)
#: The generator's effects (the earlier vocabulary; rider_input/orientation_leak/frame_mismatch are
#: the test bench's, tests/test_diagnosis_bench.py).
EFFECTS = [c for c in CAUSES if c not in ("rider_input", "orientation_leak", "frame_mismatch")]


@pytest.fixture(scope="module")
def results():
    out = {}
    for cause in EFFECTS:
        out[cause] = [run_seed(s, cause)[0][0] for s in SEEDS]
    out[None] = [run_seed(s, None)[1] for s in SEEDS]
    return out


@pytest.mark.parametrize("cause", _known("named", EFFECTS))
def test_cause_named(results, cause):
    hits = sum(r["hit"] for r in results[cause])
    assert hits >= 9, f"{cause}: named in {hits}/10"


def test_a_named_mode_is_where_the_mode_is(results):
    """An added mode named is the hidden one, not a resonance placed elsewhere: within the ±10 % a
    mode fit may move from its peak (a mode named at the wrong place is a finding that is not there
    beside a miss: seed 1 got one at 56.7 Hz against the true 37.3 Hz until the fit's frequency bound
    was made a refusal, causes/modes.py)."""
    errs = [r["frequency_error"] for r in results["unmodelled_mode"] if r["hit"]]
    assert errs and all(e <= 0.10 for e in errs), errs


@pytest.mark.parametrize("cause", _known("frequency", [c for c in EFFECTS
                                                        if c not in ("road_waviness", "tire_enveloping", "sensor_noise")]))
def test_frequency_within_5_percent(results, cause):
    ok = sum(r["frequency_error"] is not None and r["frequency_error"] <= 0.05 for r in results[cause])
    assert ok >= 9, f"{cause}: frequency within 5 % in {ok}/10"


@pytest.mark.parametrize("cause", _known("criterion", EFFECTS))
def test_gain_criterion(results, cause):
    """Issue #8 item 5 in >= 9/10 seeds: gain >= 3 dB, or, where the error before is itself below
    3 dB + the estimator floor (E|10·log10(χ²_ν/ν)|), the error after at the floor (its 95 % upper
    bound over the band's independent bins). The band is fixed per cause in advance
    (:data:`~freqscoot.diagnosis.scoring.ROAD_CAUSES`); nothing here is read off the seeds."""
    judged = [issue_band_errors(cause, r) for r in results[cause]]
    ok = sum(j["criterion_met"] for j in judged)
    assert ok >= 9, f"{cause}: criterion met in {ok}/10: {judged}"


@pytest.mark.parametrize("cause", [c for c in EFFECTS if c in NARROW_CAUSES])
def test_no_other_narrow_finding(results, cause):
    """extra_findings asserted: an effect present brings no other narrow finding in >= 9/10."""
    clean = sum(not r["extra_narrow_findings"] for r in results[cause])
    assert clean >= 9, [r["extra_narrow_findings"] for r in results[cause]]


@pytest.mark.parametrize("cause", _known("full_band", EFFECTS))
def test_gain_full_band(results, cause):
    """Every accepted extension improves the overall error."""
    gains = [r["gain_db"] for r in results[cause] if r["gain_db"] is not None]
    assert all(g > 0.2 for g in gains), f"{cause}: an accepted extension gained <= 0.2 dB: {gains}"


def test_no_effect_no_finding(results):
    clean = sum(not r["findings"] for r in results[None])
    assert clean >= 9, [r["findings"] for r in results[None]]


@pytest.mark.parametrize("pair", [("unmodelled_mode", "periodic_excitation"), ("sensor_noise", "road_cutoff")])
def test_two_effects_both_found(pair):
    rows, _ = run_seed(3, pair)
    assert all(r["hit"] for r in rows), rows


def test_paper_road_cutoff():
    sr = paper_case_run("road_cutoff", seed=1)
    res = diagnose(sr.run, sr.config).to_dict()
    (row,) = grade(sr.truth, res)
    assert row["hit"] and row["frequency_error"] < 0.05
    f = next(x for x in res["findings"] if x["cause"] == "road_cutoff")
    assert f["frequency_hz"] == pytest.approx(23 / 3.6 / 0.1)        # v/λ_min of the paper's model
    ext = next(e for e in res["extensions"] if e["cause"] == "road_cutoff")
    assert ext["parameters"]["lambda_min_m"] < 0.1 and ext["gain_db"] > 1.0


def test_paper_rear_wheel_45hz():
    sr = paper_case_run("rear_wheel_45hz", seed=1)
    res = diagnose(sr.run, sr.config).to_dict()
    f = res["findings"][0]
    assert f["cause"] == "stiffness_mismatch" and f["evidence"]["wheel"] == "rear"
    assert f["frequency_hz"] == pytest.approx(45.3, rel=0.05)
    assert "tires.stiffness_scale_rear" in res["extensions"][0]["parameters"]


def test_generator_is_seeded():
    a, b = hidden_effect_run(5, "random", duration_s=10), hidden_effect_run(5, "random", duration_s=10)
    assert a.truth == b.truth
    assert np.array_equal(a.run.channels["deck"], b.run.channels["deck"])


def test_final_model_gain_of_the_last_finding_is_its_step_gain():
    """``evidence.final_model_*`` removes one finding's extension from the final model; for
    the last accepted finding that is the state it was accepted on, so both judgements agree
    (an invariant of ``_without_step``), and every finding carries both. Without intervals no
    calibration is set apart (``diagnose.set_apart_consistent``), so the last finding is the last
    step's."""
    sr = hidden_effect_run(2, ("stiffness_mismatch", "periodic_excitation"))
    res = diagnose(sr.run, sr.config, intervals=False).to_dict()
    assert res["consistent_with_model"] == []
    assert len(res["findings"]) >= 2
    for f in res["findings"]:
        assert {"final_model_gain_db", "final_model_gain_criterion_met"} <= set(f["evidence"])
    ev = res["findings"][-1]["evidence"]
    assert ev["final_model_gain_db"] == pytest.approx(ev["gain_db_finding_band"], abs=0.05)
    assert ev["final_model_error_after_db"] == pytest.approx(ev["finding_band_error_after_db"], abs=0.05)


def test_without_step_puts_back_every_road_shape_field():
    # Removing an accepted step from the final model restores whatever road-shape field the step set;
    # the cut-off's roll-off Δw (cutoff_slope) was left at the step's value before.
    import dataclasses

    from freqscoot.config import load_config
    from freqscoot.diagnosis.diagnose import _ROAD_SHAPE_FIELDS, _without_step
    from freqscoot.diagnosis.expected import ModelState

    before = ModelState(load_config("paper-2.5bar-23kmh"), 0.0, 2.0, 0.1)
    scalars = {f.name for f in dataclasses.fields(ModelState)} - {"config", "log_gd", "modes", "lines", "noise", "low"}
    assert set(_ROAD_SHAPE_FIELDS) == scalars and "cutoff_slope" in scalars
    for name in scalars:
        after = before.with_(**{name: 0.0123})
        final = after.with_(waviness=2.2 if name != "waviness" else 0.0123)
        back = _without_step(final, before, after)
        assert getattr(back, name) == getattr(before, name), name


def test_a_speed_finding_names_the_wheelbase_that_would_explain_it_too():
    """The ripple sees v/p only: each speed_mismatch finding states the wheelbase that explains the
    same spacing at the logged speed, p/x, and whether it lies in the wheelbase's plausible ±7 % (on
    the public rides 33 of 559 named a speed error of median +6.5 %, i.e. a 0.751 m wheelbase, where
    90 others calibrated the wheelbase to 0.776 m)."""
    from freqscoot.diagnosis.report import finding_summary
    from freqscoot.diagnosis.scoring import run_seed

    _, res = run_seed(0, "speed_mismatch")
    i = next(k for k, f in enumerate(res["findings"]) if f["cause"] == "speed_mismatch")
    fd, ex = res["findings"][i], res["extensions"][i]
    ev, x = fd["evidence"], fd["evidence"]["speed_ratio"]
    p = 0.8
    assert ev["equivalent_wheelbase_m"] == pytest.approx(p / x)
    lo, hi = ev["wheelbase_plausible_range_m"]
    assert (lo, hi) == pytest.approx((0.93 * p, 1.07 * p))
    assert ev["equivalent_wheelbase_plausible"] == (lo <= p / x <= hi)
    text = finding_summary(fd, ex)
    assert f"a wheelbase of {p / x:.3f} m" in text and "cannot tell them apart" in text


def test_a_ripple_a_plausible_wheelbase_explains_is_no_speed_error():
    """``speed_mismatch`` is named only where the data tell the speed from the wheelbase: the ripple
    sees v/p alone, and 33 of 565 public GNSS rides named a speed error of median +6.5 % (a 0.751 m
    wheelbase) where 92 others calibrated the wheelbase. A run whose wheelbase is 0.75 m (the model's
    0.8 m; logged speed right) gets no speed candidate; a run 6 % slower than logged, whose equivalent
    wheelbase 0.851 m moves the frame's modes as the speed does not, keeps it."""
    from freqscoot.diagnosis.acceptance import speed_ratios
    from freqscoot.diagnosis.causes.calibration import fit_speed_mismatch
    from freqscoot.diagnosis.road_level import Context, operating_config
    from freqscoot.diagnosis.spectra import BAND_HZ, RESOLUTION_HZ, measured_spectra
    from freqscoot.identification.synthetic import reference_run

    case = "paper-2.5bar-23kmh"

    def candidate(truth):
        run = reference_run(case, truth, 0, 60.0, 1000.0)
        ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=BAND_HZ, resolution_hz=RESOLUTION_HZ),
                      {}, run, speed_ratios(run))
        return fit_speed_mismatch(ctx, ctx.fit_level(ctx.initial_state(operating_config(case, run))))

    assert candidate({"wheelbase_m": 0.75}) is None
    # ... and its wheelbase finding says the other reading of the ripple.
    from freqscoot.diagnosis.report import finding_summary
    res = diagnose(reference_run(case, {"wheelbase_m": 0.75}, 0, 60.0, 1000.0), case).to_dict()
    (i,) = [k for k, f in enumerate(res["findings"]) if f["evidence"].get("parameter") == "wheelbase_m"]
    text = finding_summary(res["findings"][i], res["extensions"][i])
    assert "sees v/p" in text and "% off the logged one" in text, text
    c = candidate({"speed_kmh": 23.0 * 0.94})
    assert c is not None and c.evidence["speed_ratio"] == pytest.approx(0.94, abs=0.01)
    assert c.evidence["likelihood_ratio_over_equivalent_wheelbase"] > c.evidence["likelihood_ratio_threshold"]
