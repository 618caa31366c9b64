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


#: Contact-length scales [-] the physical patch fit scans (× the model's own lengths from its
#: static deflections): 0.5-2, the spread of tire contact lengths at a given load between a
#: hard and a soft tire (assumption: the model's lengths are right to a factor 2).
PATCH_SCALES = np.geomspace(0.5, 2.0, 41)
#: Shortest wavelength [m] of the road under the physical patch filter (numerical only: the
#: patch attenuates shorter ones; freqscoot.enveloping, #11), and at least 1.5× above the band.
PATCH_LAMBDA_MIN_M = 0.02


def patch_lobes_in_band(ctx: Context, state: ModelState) -> bool:
    """Whether the first zero of the longer tire's contact-patch filter (model lengths, the
    state's speed) lies inside the band: above it the filter has side lobes and zeros that
    only the physical patch describes (:func:`fit_contact_patch`)."""
    from ...enveloping import first_zero_n, pressure_of, wheel_lengths
    from ...model.assembly import static_state

    flat = ctx.flat(state.config)
    L = max(float(x) for x in wheel_lengths(flat, static_state(flat)))
    return bool(first_zero_n(L, pressure_of(flat)) * state.speed_m_s < ctx.f[-1])


def fit_contact_patch(ctx: Context, state: ModelState) -> Candidate | None:
    """Each tire's own contact-patch average (freqscoot.enveloping, parabolic pressure by
    default) in place of the Gaussian filter or the numerical cut-off, lengths scaled by one
    factor from the model's static deflections (scan of :data:`PATCH_SCALES` in one batch,
    parabolic refinement in log scale)."""
    from ...enveloping import wheel_lengths
    from ...model.assembly import static_state

    cfg = state.config
    if ctx.flat(cfg).get("short_wavelength") != "enveloping":
        cfg = cfg.replace(short_wavelength="enveloping")
    lam = min(state.lambda_min_m, PATCH_LAMBDA_MIN_M, state.speed_m_s / (1.5 * ctx.f[-1]))
    base = state.with_(config=cfg, lambda_min_m=lam, envelope_m=0.0)
    grid = float(ctx.flat(cfg).get("enveloping_scale", 1.0)) * PATCH_SCALES
    _, chi = ctx.chi2_level_batch(base, ctx.unit_batch(base, {"enveloping_scale": grid}))
    k = int(np.argmin(chi))
    if k in (0, grid.size - 1):
        return None                       # at the edge of the plausible lengths
    x, y = np.log(grid[k - 1:k + 2]), chi[k - 1:k + 2]
    curv = y[0] - 2 * y[1] + y[2]
    scale = float(np.exp(x[1] - 0.25 * (x[2] - x[0]) * (y[2] - y[0]) / curv)) if curv > 0 else float(grid[k])
    new = ctx.fit_level(base.with_(config=cfg.replace(enveloping_scale=scale)))
    flat = ctx.flat(new.config)
    Lf, Lr = wheel_lengths(flat, static_state(flat))
    return Candidate("tire_enveloping", "contact_patch", new,
                     {"enveloping_scale": scale, "contact_length_front_m": float(Lf), "contact_length_rear_m": float(Lr)},
                     _helped(ctx, state, new) or ctx.channels, None, 1,
                     {"pressure": flat.get("enveloping_pressure", "parabolic"), "lambda_min_m": lam,
                      "scales_scanned": [float(grid[0]), float(grid[-1])]})


def fit_tire_enveloping(ctx: Context, state: ModelState) -> Candidate | None:
    """The tire filters the short wavelengths: a Gaussian contact-patch filter
    ``exp(−(2π n a)²)`` on the road PSD, a [m] — or, where the patch's first zero lies in the
    band (slow runs: 23 km/h puts it above 100 Hz, 6 km/h near 30 Hz), the better of that and
    each tire's physical patch average (:func:`fit_contact_patch`), whose side lobes the
    Gaussian lacks and a resonance test would read as peaks (test-bench runs at 6 km/h on a
    class A road: false modes in 10 of 20 clean runs with the Gaussian, 0 of 20 with the
    patch). At road speeds the physical patch is not offered: it fits the bench's roll-off
    better there too, but its cleaner residual lets the bench rider's secondary resonances
    pass the mode test (false modes in 6 of 20 clean runs against 1 of 20)."""
    gauss = _fit_gaussian_patch(ctx, state)
    if not patch_lobes_in_band(ctx, state):
        return gauss
    patch = fit_contact_patch(ctx, state)
    cands = [c for c in (gauss, patch) if c is not None]
    return min(cands, key=lambda c: ctx.chi2(c.state)) if cands else None


def _fit_gaussian_patch(ctx: Context, state: ModelState) -> Candidate | None:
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
