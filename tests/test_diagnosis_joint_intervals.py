"""Shared calibrations and the shared road exponent of a joint diagnosis carry a 95 % interval
pooled over the rides, and are set apart where it holds the model's value (issue #8 items 4
and 7; :func:`freqscoot.diagnosis.joint.refit_shared`)."""

import numpy as np
import pytest
from scipy.stats import binom

from freqscoot.diagnosis.causes.calibration import LEVEL_LABEL, _jacobian, deviance_scale, single_block
from freqscoot.diagnosis.generator import one_scooter_rides
from freqscoot.diagnosis.joint import _pooled_blocks, diagnose_rides, interval_clause, joint_text, refit_shared

PATH = "tires.damping_front_Ns_m"
SEEDS = range(41, 51)
#: Coverage pass mark of a nominal 95 % interval over len(SEEDS) seeds: the binomial 1 % point.
COVERAGE_PASS = max(k for k in range(len(SEEDS) + 1) if binom.cdf(k - 1, len(SEEDS), 0.95) <= 0.01)


def _rides(seed):
    return one_scooter_rides(seed, (15.0, 23.0), ("A", "B"))


@pytest.fixture(scope="module")
def damped():
    """Per seed: (truth [N·s/m], joint result dict) with the model's front-tire damping twice the truth."""
    out = []
    for seed in SEEDS:
        rs = _rides(seed)
        cfg = rs[0].config
        out.append((float(cfg[PATH]), diagnose_rides([r.run for r in rs], cfg.replace(**{PATH: 2 * cfg[PATH]})).to_dict()))
    return out


@pytest.fixture(scope="module")
def plain():
    """Two rides diagnosed with the model that made them (only its road end differs): the joint result."""
    rs = _rides(41)
    return diagnose_rides([r.run for r in rs], rs[0].config)


def test_pooled_scale_of_two_identical_records_halves_the_variance(plain):
    # Closed form: the same record twice, its parameters shared and its level its own, doubles the
    # information and the score variance: σ² halves and λ = σ²/σ²_cond is unchanged.
    ctx, state = plain.alone[0].context, plain.states[0]
    J, S, labels = _jacobian(ctx, state, [PATH])
    one = deviance_scale(single_block(ctx, J, S), labels + [LEVEL_LABEL])
    two = deviance_scale(*_pooled_blocks([ctx, ctx], [(J, S, labels)] * 2, ["a", "b"]))
    assert one[2] == two[2] == ""
    assert two[0] ** 2 == pytest.approx(one[0] ** 2 / 2, rel=1e-6)
    assert two[1] == pytest.approx(one[1], rel=1e-6)
    # A ride's own low-frequency terms and its level are its own columns; the rest are shared.
    _, lab = _pooled_blocks([ctx, ctx], [(J, S, labels + ["low-frequency power handlebar"])] * 2, ["a", "b"])
    assert lab.count(PATH) == 1 and f"{LEVEL_LABEL} (a)" in lab and f"{LEVEL_LABEL} (b)" in lab
    assert "low-frequency power handlebar (a)" in lab and "low-frequency power handlebar (b)" in lab


def test_shared_calibration_interval_covers_the_truth(damped):
    named, covered = 0, 0
    for truth, d in damped:
        f = [(f, e) for f, e in zip(d["findings"], d["extensions"]) if f["evidence"].get("parameter") == PATH]
        if not f:
            continue
        named += 1
        fd, ex = f[0]
        iv = fd["evidence"]["interval_95"]
        assert fd["evidence"]["identifiable"] and iv[0] <= ex["parameters"][PATH] <= iv[1]
        assert fd["evidence"]["plausible_range"][0] <= iv[0] and iv[1] <= fd["evidence"]["plausible_range"][1]
        assert fd["evidence"]["interval_scale"] > 0 and fd["evidence"]["mode"] == "front_wheel"
        covered += iv[0] <= truth <= iv[1]
        assert "95 % interval over the rides" in interval_clause(fd)
    assert named == len(SEEDS) and covered >= COVERAGE_PASS, (named, covered)


def test_pooled_interval_is_narrower_than_each_rides_own(damped):
    # Two independent records of one parameter: the pooled interval is narrower than either ride's.
    for _, d in damped:
        fd = next(f for f in d["findings"] if f["evidence"].get("parameter") == PATH)
        w = np.diff(fd["evidence"]["interval_95"])[0]
        row = next(r for r in d["consistency"] if r["quantity"] == PATH)
        own = [np.diff(p["interval_95"])[0] for p in row["rides"] if p["interval_95"]]
        assert own and w < min(own), (w, own)


def _forced(plain, cause, value):
    """A shared finding of ``cause`` forced onto the joint model at ``value`` (the front-tire
    damping [N·s/m], or the road exponent w [-]) though the data hold the model's value."""
    ctxs = [d.context for d in plain.alone]
    if cause == "damping_mismatch":
        v0 = float(plain.states[0].config[PATH])
        states = [c.fit_level(s.with_(config=s.config.replace(**{PATH: value}))) for c, s in zip(ctxs, plain.states)]
        ext = {"name": "damping_calibration", "cause": cause, "parameters": {PATH: value, "model_value": v0}}
    else:
        states = [c.fit_level(s.with_(waviness=value)) for c, s in zip(ctxs, plain.states)]
        ext = {"name": "road_exponent", "cause": cause, "parameters": {"waviness": value}}
    fd = {"cause": cause, "channels": list(ctxs[0].channels), "frequency_hz": None, "evidence": {"delta_chi2": 1.0}}
    return ctxs, states, [fd], [ext]


@pytest.mark.parametrize("cause, value, model", [("damping_mismatch", 101.0, 100.0), ("road_waviness", 2.01, 2.0)])
def test_a_shared_value_the_rides_do_not_tell_from_the_models_is_set_apart(plain, cause, value, model):
    ctxs, states, findings, extensions = _forced(plain, cause, value)
    new, apart = refit_shared(ctxs, states, findings, extensions, ["a", "b"])
    assert findings == [] and extensions == []
    (rec,) = apart
    assert rec["cause"] == cause and rec["model_value"] == model
    assert rec["interval_95"] is None or rec["interval_95"][0] <= model <= rec["interval_95"][1]
    assert "holds the model's" in rec["statement"]
    # The joint model keeps the fitted value (as a single run's final model does).
    got = float(new[0].config[PATH]) if cause == "damping_mismatch" else float(new[0].waviness)
    assert got == pytest.approx(rec["best_value"])


def test_a_shared_value_forced_far_off_is_refitted_to_the_data(plain):
    # The same forced finding at 1.5× the value the data hold: the pooled profile's re-fit goes
    # downhill back to it, so the interval holds the model's value and the finding is set apart.
    ctxs, states, findings, extensions = _forced(plain, "damping_mismatch", 150.0)
    new, apart = refit_shared(ctxs, states, findings, extensions, ["a", "b"])
    assert apart and not findings         # the refit finds the model's 100 N·s/m again
    assert abs(apart[0]["best_value"] / 100.0 - 1) < 0.05


def test_joint_text_lists_the_set_apart_and_the_interval(plain):
    ctxs, states, findings, extensions = _forced(plain, "road_waviness", 2.01)
    _, apart = refit_shared(ctxs, states, findings, extensions, ["a", "b"])
    d = plain.to_dict()
    d["consistent_with_model"] = apart
    text = joint_text(d)
    assert "Shared, consistent with the model (not findings):" in text and "road_waviness" in text
    d0 = plain.to_dict()
    assert d0["consistent_with_model"] == [] and "consistent with the model" not in joint_text(d0)
