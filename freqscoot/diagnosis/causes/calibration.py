"""Calibration causes: a model parameter that differs from the scooter's (tire stiffness and
damping, ``stiffness_mismatch``, ``damping_mismatch``) or from the logged operating point
(``speed_mismatch``)."""

from __future__ import annotations

import numpy as np

from ..expected import ModelState
from ..road_level import Context
from .base import Candidate, _helped, _scan, _wheel_mode_hz


def _calibrate(ctx: Context, state: ModelState, cause: str, extension: str, params: dict, values) -> Candidate | None:
    """Fit one of ``params`` {wheel: config path}: scan ``values`` (log grid), refine, keep the better wheel."""
    best = None
    for wheel, path in params.items():
        v0 = float(state.config[path])
        lo_b, hi_b = float(values[0]), float(values[-1])

        def st_for(logv):
            val = float(np.clip(np.exp(logv), lo_b, hi_b))
            return ctx.fit_level(state.with_(config=state.config.replace(**{path: val})))

        logv, chi = _scan(lambda x: ctx.chi2(st_for(x)), np.log(values))
        logf = logv
        if best is None or chi < best[0]:
            best = (chi, wheel, path, v0, st_for(logf))
    _, wheel, path, v0, new = best
    f_model = _wheel_mode_hz(state.config, wheel)
    f_fit = _wheel_mode_hz(new.config, wheel)
    return Candidate(cause, extension, new, {path: float(new.config[path]), "model_value": v0},
                     _helped(ctx, state, new) or ctx.channels, f_fit, 1,
                     {"wheel": wheel, "model_mode_hz": f_model, "fitted_mode_hz": f_fit})


def fit_stiffness_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """A wheel-hop peak at the wrong frequency: calibrate one tire's stiffness scale."""
    return _calibrate(ctx, state, "stiffness_mismatch", "stiffness_calibration",
                      {"front": "tires.stiffness_scale_front", "rear": "tires.stiffness_scale_rear"},
                      np.geomspace(0.201, 5.0, 29))   # the schema bounds (0.2, 5] on the scale


def fit_damping_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """A wheel-hop peak of the wrong height/width: calibrate one tire's radial damping."""
    return _calibrate(ctx, state, "damping_mismatch", "damping_calibration",
                      {"front": "tires.damping_front_Ns_m", "rear": "tires.damping_rear_Ns_m"},
                      np.geomspace(10.0, 3000.0, 29))  # N·s/m


def fit_speed_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """Speed from the wheelbase-filter ripple (spacing v/p), the cut-off and the level together.

    The speed is fitted by minimising the log-PSD misfit directly (no ripple-spacing
    estimator, whose group-delay offset would need its own model).
    """
    v0 = float(state.config["speed_kmh"])

    def st_for(x):
        return ctx.fit_level(state.with_(config=state.config.replace(speed_kmh=float(v0 * x))))

    x, _ = _scan(lambda x: ctx.chi2(st_for(x)), np.linspace(0.75, 1.25, 51))
    new = st_for(x)
    p = float(state.config["wheelbase_m"])
    return Candidate("speed_mismatch", "speed_estimate", new, {"speed_kmh": v0 * x, "logged_speed_kmh": v0},
                     ctx.channels, v0 * x / 3.6 / p, 1,
                     {"ripple_spacing_logged_hz": v0 / 3.6 / p, "ripple_spacing_fitted_hz": v0 * x / 3.6 / p,
                      "speed_ratio": x})
