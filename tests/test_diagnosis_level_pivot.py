"""The road exponent's interval does not depend on where the road level is read
(``causes.calibration.deviance_scale``, ``level_pivot``)."""

import numpy as np
import pytest

from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.causes.calibration import LEVEL_LABEL, deviance_scale, single_block
from freqscoot.diagnosis.causes.road import road_parameter_jacobian
from freqscoot.diagnosis.generator import one_scooter_rides


@pytest.fixture(scope="module")
def jacobian():
    """(ctx, J, S, labels) of w on an own-model ride's final model, w moved off the model's 2."""
    r = one_scooter_rides(41, (15.0,), ("A",))[0]
    d = diagnose(r.run, r.config, intervals=False)
    ctx = d.context
    state = ctx.fit_level(d.state_after.with_(waviness=2.1))
    J, S, labels = road_parameter_jacobian(ctx, state, [], "waviness")
    return ctx, J, S, labels + [LEVEL_LABEL]


def test_moving_the_level_pivot_leaves_w_s_variance_and_scale(jacobian):
    # ∂ln S/∂w at another level pivot is w's column plus c times the level's: the same parameter
    # w with the level read elsewhere. Its sandwich σ and λ are invariant (the level is a nuisance).
    ctx, J, S, labels = jacobian
    s0 = deviance_scale(single_block(ctx, J, S), labels, level_pivot=True)
    for c in (-3.0, 0.7, 5.0):
        J2 = J.copy()
        J2[..., 0] = J[..., 0] + c * J[..., -1]
        s2 = deviance_scale(single_block(ctx, J2, S), labels, level_pivot=True)
        assert s2[2] == s0[2] == ""
        assert s2[0] == pytest.approx(s0[0], rel=1e-6) and s2[1] == pytest.approx(s0[1], rel=1e-6)


def test_w_is_not_judged_confounded_with_the_level(jacobian):
    # A pivot far from the data makes w's column nearly the level's: "confounded" by the
    # correlation, though w's σ is that of any pivot. With level_pivot the level is no partner
    # (the other nuisances still are: column_errors' partners).
    ctx, J, S, labels = jacobian
    J2 = J.copy()
    J2[..., 0] = J[..., 0] + 100.0 * J[..., -1]
    plain = deviance_scale(single_block(ctx, J2, S), labels)
    pivot = deviance_scale(single_block(ctx, J2, S), labels, level_pivot=True)
    assert "confounded with road level" in plain[2] and plain[0] is None
    assert pivot[2] == "" and pivot[0] == pytest.approx(deviance_scale(single_block(ctx, J, S), labels,
                                                                        level_pivot=True)[0], rel=1e-4)
    assert np.isfinite(pivot[1])


def test_column_errors_judges_only_the_partners_given():
    from freqscoot.identification.intervals import column_errors

    I = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    I[0, 2] = I[2, 0] = 0.9999          # column 0 nearly column 2: correlation -0.9999 in I⁻¹
    labels = ["a", "b", "level"]
    tested = np.array([True, True, False])
    assert "confounded with level" in column_errors(I, I, labels, tested)[4][0]
    sd, _, _, _, why = column_errors(I, I, labels, tested, partners=tested)
    assert why[0] == "" and np.isfinite(sd[0])
