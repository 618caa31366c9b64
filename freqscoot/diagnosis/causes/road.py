"""Road causes: the road spectrum's exponent (``road_waviness``), extent (``road_cutoff``) and
the tire's short-wavelength filter (``tire_enveloping``)."""

from __future__ import annotations

import numpy as np

from ..expected import ModelState
from ..road_level import Context
from .base import _DB, Candidate, _helped, _scan


def fit_road_waviness(ctx: Context, state: ModelState) -> Candidate | None:
    """Road exponent w: the residual tilts in log-log (ISO 8608 ``(n/n0)^(−w)``)."""
    def obj(w):
        return ctx.chi2(ctx.fit_level(state.with_(waviness=float(w))))

    w, _ = _scan(obj, np.linspace(0.8, 3.8, 31))
    new = ctx.fit_level(state.with_(waviness=w))
    # Detector evidence: the slope of the mean residual against log10 f [dB/decade].
    r = ctx.residual(state).mean(axis=0) * _DB
    slope = float(np.polyfit(np.log10(ctx.f), r, 1)[0])
    return Candidate("road_waviness", "road_exponent", new, {"waviness": w, "gd_n0_m3": new.gd_n0},
                     ctx.channels, None, 1, {"residual_slope_db_per_decade": slope})


def fit_road_cutoff(ctx: Context, state: ModelState) -> Candidate | None:
    """Smaller λ_min: the data has road content above the model's v/λ_min (paper Section 4)."""
    v = state.speed_m_s
    f_cut = v / state.lambda_min_m
    if f_cut >= ctx.f[-1]:
        return None
    above = ctx.f > f_cut
    excess = float(np.mean(ctx.residual(state)[:, above]) * _DB)
    # Candidate cut-offs from just above the model's to beyond the band (= no cut-off in band).
    grid = v / np.geomspace(f_cut * 1.02, ctx.f[-1] * 1.5, 40)

    def obj(lmin):
        return ctx.chi2(ctx.fit_level(state.with_(lambda_min_m=float(lmin))))

    vals = [obj(x) for x in grid]
    lmin = float(grid[int(np.argmin(vals))])
    new = ctx.fit_level(state.with_(lambda_min_m=lmin))
    return Candidate("road_cutoff", "lambda_min", new, {"lambda_min_m": lmin, "model_lambda_min_m": state.lambda_min_m},
                     _helped(ctx, state, new) or ctx.channels, f_cut,
                     1, {"model_cutoff_hz": f_cut, "excess_above_cutoff_db": excess})


def fit_tire_enveloping(ctx: Context, state: ModelState) -> Candidate | None:
    """Gaussian contact-patch filter ``exp(−(2π n a)²)`` on the road PSD, a [m]."""
    def obj(a):
        return ctx.chi2(ctx.fit_level(state.with_(envelope_m=float(a))))

    a, _ = _scan(obj, np.linspace(0.0, 0.08, 41))
    if a <= 0:
        return None
    new = ctx.fit_level(state.with_(envelope_m=a))
    f3 = state.speed_m_s * np.sqrt(np.log(2.0)) / (2 * np.pi * a)
    r = ctx.residual(state).mean(axis=0) * _DB
    hi = ctx.f > 0.5 * ctx.f[-1]
    return Candidate("tire_enveloping", "contact_patch_filter", new, {"patch_sigma_m": a},
                     ctx.channels, None, 1,
                     {"minus_3db_frequency_hz": float(f3), "residual_upper_half_band_db": float(r[hi].mean())})
