"""A resonance the model lacks (``unmodelled_mode``): an added base-excited modal DOF."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import find_peaks

from ..expected import AddedMode, ModelState
from ..road_level import Context
from ..spectra import BIN_CORRELATION
from .base import _DB, Candidate, _helped


def _residual_peaks(ctx: Context, state: ModelState, n_max: int = 3) -> list[float]:
    """Frequencies [Hz] where the 3-bin-smoothed residual rises 5 σ above the model."""
    r = ctx.residual(state)
    k = np.ones(3) / 3
    rs = np.array([np.convolve(x, k, mode="same") for x in r])
    sigma = np.sqrt(ctx.var * BIN_CORRELATION / 3)
    found = []
    for x in rs:
        idx, props = find_peaks(x, height=5 * sigma, prominence=5 * sigma)
        found += [(float(props["prominences"][n]), float(ctx.f[i])) for n, i in enumerate(idx)]
    found.sort(reverse=True)
    out: list[float] = []
    for _, f0 in found:
        if all(abs(f0 / g - 1) > 0.05 for g in out):
            out.append(f0)
        if len(out) == n_max:
            break
    return out


def fit_unmodelled_mode(ctx: Context, state: ModelState) -> Candidate | None:
    """An added base-excited modal DOF at the channels that show a resonance the model lacks."""
    peaks = _residual_peaks(ctx, state)
    if not peaks:
        return None
    nch = len(ctx.channels)
    sqrt_w = np.sqrt(ctx.weight)
    best = None
    for f0 in peaks:
        i0 = int(np.argmin(np.abs(ctx.f - f0)))
        h = np.exp(np.clip(ctx.residual(state)[:, i0], 0, None))

        def unpack(x):
            return AddedMode(float(np.exp(x[0])), float(np.exp(x[1])), {c: float(x[2 + i]) for i, c in enumerate(ctx.channels)})

        def resid(x):
            st = ctx.fit_level(state.with_(modes=state.modes + (unpack(x),)), iterations=2)
            return (sqrt_w * ctx.residual(st)).ravel()

        lo = np.r_[np.log(f0 / 1.15), np.log(0.005), np.full(nch, -0.5)]
        hi = np.r_[np.log(f0 * 1.15), np.log(0.3), np.full(nch, 2.0)]
        # Two starts in ζ (light / moderate damping): from one start the trust region can
        # stall in the valley where a wider, detuned mode trades f_n against ζ.
        sol = None
        for z0 in (0.02, 0.05):
            p_start = np.clip(2 * z0 * np.sqrt(h) * (h > 1.5), 0.0, 1.5)
            x0 = np.r_[np.log(f0), np.log(z0), p_start]
            s = least_squares(resid, np.clip(x0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), x_scale="jac", max_nfev=80)
            if sol is None or s.cost < sol.cost:
                sol = s
        mode = unpack(sol.x)
        new = ctx.fit_level(state.with_(modes=state.modes + (mode,)))
        chans = _helped(ctx, state, new)
        if not chans:
            continue
        # Channels that do not pay for their participation get none.
        mode = AddedMode(mode.frequency_hz, mode.damping_ratio, {c: p for c, p in mode.participation.items() if c in chans})
        new = ctx.fit_level(state.with_(modes=state.modes + (mode,)))
        chi = ctx.chi2(new)
        if best is None or chi < best[0]:
            best = (chi, new, mode, chans, f0)
    if best is None:
        return None
    _, new, mode, chans, f0 = best
    return Candidate("unmodelled_mode", "added_mode", new,
                     {"frequency_hz": mode.frequency_hz, "damping_ratio": mode.damping_ratio,
                      "participation": dict(mode.participation)},
                     chans, mode.frequency_hz, 2 + len(chans),
                     {"residual_peak_hz": f0, "peak_residual_db": float(_DB * np.max(ctx.residual(state)[:, int(np.argmin(np.abs(ctx.f - f0)))]))})
