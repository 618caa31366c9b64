"""Narrow lines at the wheel rotation frequency and its harmonics (``periodic_excitation``)."""

from __future__ import annotations

import numpy as np

from ..expected import Lines, ModelState
from ..road_level import Context
from ..spectra import _CLIP, BIN_CORRELATION
from .base import _DB, Candidate


def fit_periodic_excitation(ctx: Context, state: ModelState, *, search: float = 0.03) -> Candidate | None:
    """Lines at k·f_w, f_w = v/(πD): out-of-round or non-uniform wheel, hub-motor cogging.

    The fundamental is scanned within ±``search`` of v/(πD) (wheel diameter and speed are
    known to a few per cent); per channel and order the line variance is fitted on a log
    grid, and a line is kept only if it pays its BIC cost on its own.
    """
    f_w0 = state.speed_m_s / (np.pi * float(state.config["wheel_diameter_m"]))
    base = ctx.evaluate(state)                       # (nch, nb)
    lnS = ctx.lnS
    df = ctx.df
    cost = np.log(ctx.n_eff)
    orders = np.arange(1, int(ctx.f[-1] / (f_w0 * (1 + search))) + 1)
    if orders.size == 0:
        return None
    half = 3
    levels = np.arange(-2.0, 12.01, 0.25)            # ln(P / (S_model·Δf))
    best = None
    for fw in f_w0 * np.linspace(1 - search, 1 + search, 121):
        fk = orders * fw
        idx0 = np.rint((fk - ctx.f[0]) / df).astype(int)
        ok = (idx0 - half >= 0) & (idx0 + half < ctx.f.size)
        if not ok.any():
            continue
        idx = idx0[ok][:, None] + np.arange(-half, half + 1)[None, :]          # (K, 7)
        kern = ctx.line_shapes(1.0, fk[ok])[np.arange(ok.sum())[:, None], idx]  # κ at those bins (K, 7)
        Mb = np.maximum(base[:, idx], 1e-300)                                    # (nch, K, 7)
        Pref = np.maximum(base[:, idx0[ok]], np.exp(lnS[:, idx0[ok]]) * 1e-3) * df   # (nch, K)
        P = Pref[..., None] * np.exp(levels)                                     # (nch, K, L)
        M = Mb[:, :, None, :] + P[..., None] * kern[None, :, None, :]            # (nch, K, L, 7)
        r0 = np.clip(lnS[:, idx] - np.log(Mb), -_CLIP, _CLIP)
        r = np.clip(lnS[:, idx][:, :, None, :] - np.log(M), -_CLIP, _CLIP)
        wt = ctx.weight[:, idx]                                                  # (nch, K, 7)
        gain = (np.sum(wt * r0 ** 2, axis=-1)[..., None] - np.sum(wt[:, :, None, :] * r ** 2, axis=-1)) / ctx.var / BIN_CORRELATION
        j = np.argmax(gain, axis=-1)                                             # (nch, K)
        g = np.take_along_axis(gain, j[..., None], -1)[..., 0]
        keep = g > cost
        total = float(np.sum(np.where(keep, g - cost, 0.0)))
        if best is None or total > best[0]:
            Pfit = np.where(keep, np.take_along_axis(P, j[..., None], -1)[..., 0], 0.0)
            best = (total, fw, orders[ok], Pfit, keep)
    if best is None or best[0] <= 0:
        return None
    total, fw, ords, Pfit, keep = best
    chans = tuple(c for i, c in enumerate(ctx.channels) if keep[i].any())
    power = {c: Pfit[i] for i, c in enumerate(ctx.channels) if keep[i].any()}
    new = ctx.fit_level(state.with_(lines=Lines(float(fw), tuple(int(k) for k in ords), power)))
    line_db = {c: float(_DB * np.log(np.sum(power[c]))) for c in chans}
    return Candidate("periodic_excitation", "wheel_lines", new,
                     {"fundamental_hz": float(fw), "orders": [int(k) for k, kp in zip(ords, keep.any(axis=0)) if kp],
                      "line_variance_m2_s4": {c: [float(x) for x in power[c]] for c in chans}},
                     chans, float(fw), int(keep.sum()) + 1,
                     {"wheel_frequency_logged_hz": float(f_w0), "lines_kept": int(keep.sum()),
                      "total_line_power_db_re_1_m2_s4": line_db})
