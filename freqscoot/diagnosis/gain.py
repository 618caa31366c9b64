"""Stage 5 of the diagnosis: how much an accepted extension improves the fit.

Gain figures
------------
The error figure is ``e = mean |10·log10(Ŝ/S_model)|`` [dB], df/f weighted, clipped at
30 dB (:func:`~freqscoot.diagnosis.road_level.error_db`).

* ``gain_db`` (JSON top level): overall error before − after, full band, mean over all
  channels. An extension's ``gain_db``: the same on the finding's channels.
* The finding's gain, ``evidence.gain_db_finding_band`` (the issue-#4 figure): error
  before − after on the finding's channels over the *finding band*, the bins where the
  accepted extension itself changes the model by more than the upper half-width of the
  Welch estimate's 95 % chi-square interval, ``10·log10(χ²_{0.975,ν}/ν)`` (1.08 dB for a
  60 s record at 0.5 Hz). "Itself": the change ``10·log10(S_after/S_before)`` less its
  df/f-weighted median over all channels and bins, which is the shift of the shared road
  level (``evidence.road_level_shift_db``) that any extension's re-fit makes. The
  threshold depends on ν only, never on the run or the answer. ``finding_band_fraction``
  is the share of the finding's channel-bins in the band.
* The issue-#8 criterion (``evidence.gain_criterion_met``): gain ≥ 3 dB, or, where the
  error before is below 3 dB plus the estimator floor, the error after at the floor
  (:func:`~freqscoot.diagnosis.significance.gain_criterion`; the floor from the Welch ν
  and the band's independent bins, ``evidence.estimator_floor_db``,
  ``finding_band_independent_bins``).
* ``evidence.gain_db_affected_band`` (kept for continuity): as above but the road-level
  shift is not removed, so a level shift > 1.08 dB puts the whole band in.
"""

from __future__ import annotations

import numpy as np

from .expected import ModelState
from .road_level import Context
from .significance import effective_bins, estimator_floor_db, floor_upper_db, gain_criterion
from .spectra import BIN_CORRELATION, CLIP_DB


def affected_band_gain_db(ctx: Context, before: ModelState, after: ModelState, channels) -> float:
    """Error gain [dB] over the bins the extension actually changes, on its channels.

    A bin counts as affected where the model moves by more than the half-width of the
    95 % chi-square interval of the Welch estimate; the gain there is the df/f-weighted
    mean of ``|r_before| − |r_after|`` (r the clipped residual in dB). This complements
    the full-band ``gain_db``, which dilutes a narrow effect (a line, a cut-off near the
    band's top) over the whole 1-100 Hz band.
    """
    from scipy.stats import chi2

    nu = ctx.spectra.dof
    half = 10 * np.log10(chi2.ppf(0.975, nu) / nu)
    Mb, Ma = ctx.evaluate(before), ctx.evaluate(after)
    rb, ra = np.abs(ctx.residual(before, Mb)), np.abs(ctx.residual(after, Ma))
    w = np.gradient(ctx.f) / ctx.f
    num = den = 0.0
    for c in channels:
        i = ctx.channels.index(c)
        sel = np.abs(10 * np.log10(np.maximum(Ma[i], 1e-300) / np.maximum(Mb[i], 1e-300))) > half
        num += np.sum(w[sel] * (rb[i, sel] - ra[i, sel]))
        den += np.sum(w[sel])
    return float(10 / np.log(10) * num / den) if den > 0 else 0.0


def finding_band_threshold_db(dof: float) -> float:
    """Per-bin threshold [dB] of the finding band: the upper half-width of the 95 % chi-square
    interval of a Welch estimate with ``dof`` degrees of freedom, ``10·log10(χ²_{0.975,ν}/ν)``
    (1.08 dB for ν = 108, a 60 s record at 0.5 Hz)."""
    from scipy.stats import chi2

    return float(10 * np.log10(chi2.ppf(0.975, dof) / dof))


def _weighted_median(x: np.ndarray, w: np.ndarray) -> float:
    o = np.argsort(x, kind="stable")
    c = np.cumsum(w[o])
    return float(x[o][min(int(np.searchsorted(c, 0.5 * c[-1])), x.size - 1)])


def finding_band_mask(ctx: Context, before: ModelState, after: ModelState) -> tuple:
    """``(mask (n_channels, nb) bool, road_level_shift_db)``: the channel-bins where the
    extension itself changes the model by more than :func:`finding_band_threshold_db`
    (:func:`finding_band_gain`)."""
    Mb, Ma = ctx.evaluate(before), ctx.evaluate(after)
    d = np.clip(10 * np.log10(np.maximum(Ma, 1e-300) / np.maximum(Mb, 1e-300)), -CLIP_DB, CLIP_DB)
    w = np.gradient(ctx.f) / ctx.f
    shift = _weighted_median(d.ravel(), np.broadcast_to(w, d.shape).ravel())
    return np.abs(d - shift) > finding_band_threshold_db(ctx.spectra.dof), shift


def finding_band_gain(ctx: Context, before: ModelState, after: ModelState, channels) -> dict:
    """The finding's gain [dB]: error before − error after over the finding band (module docstring).

    The model change is ``Δ_c(f) = 10·log10(S_after/S_before)`` [dB] (road level re-fitted,
    as accepted). Its common part, the df/f-weighted median of Δ over all channels and
    bins, is a pure road-level shift (``road_level_shift_db``); the finding band is where
    ``|Δ − shift|`` exceeds :func:`finding_band_threshold_db`, on the finding's channels.
    There the df/f-weighted mean of ``|e_before| − |e_after|`` is returned, e the clipped
    ``10·log10(Ŝ/S_model)`` of the error figure. ``fraction`` is the share of the finding's
    channel-bins in the band; ``gain_db`` is None if the band is empty. ``error_before_db``
    and ``error_after_db`` are the two errors over the band: the "before" error is the
    ceiling of any extension's gain there (the "after" error cannot go below zero, and a
    converged fit leaves the estimator's own scatter, ≈ 0.2 dB for ν ≈ 108).
    """
    thr = finding_band_threshold_db(ctx.spectra.dof)
    Mb, Ma = ctx.evaluate(before), ctx.evaluate(after)
    S = ctx.spectra.psd
    k = 10.0 ** (CLIP_DB / 10.0)

    def err(M):
        return np.abs(10 * np.log10(S / np.clip(M, S / k, S * k)))

    eb, ea = err(Mb), err(Ma)
    mask, shift = finding_band_mask(ctx, before, after)
    w = np.gradient(ctx.f) / ctx.f
    nb = na = den = tot = 0.0
    ws = []
    for c in channels:
        i = ctx.channels.index(c)
        sel = mask[i]
        nb += np.sum(w[sel] * eb[i, sel])
        na += np.sum(w[sel] * ea[i, sel])
        den += np.sum(w[sel])
        tot += np.sum(w)
        ws.append(w[sel])
    mean = (lambda x: float(x / den)) if den > 0 else (lambda x: None)
    n_ind = effective_bins(np.concatenate(ws), BIN_CORRELATION) if ws else 0.0
    dof = ctx.spectra.dof
    g, b_, a_ = mean(nb - na), mean(nb), mean(na)
    return {"gain_db": g, "error_before_db": b_, "error_after_db": a_,
            "fraction": float(den / tot) if tot > 0 else 0.0, "threshold_db": thr, "road_level_shift_db": shift,
            "independent_bins": n_ind, "estimator_floor_db": estimator_floor_db(dof),
            "floor_upper_db": floor_upper_db(dof, n_ind) if n_ind > 0 else None,
            "criterion_met": gain_criterion(g, b_, a_, dof, n_ind)}


def full_band_independent_bins(ctx: Context) -> float:
    """Independent bins [-] of the full-band, all-channel error figure (df/f weights)."""
    w = np.gradient(ctx.f) / ctx.f
    return effective_bins(np.tile(w, len(ctx.channels)), BIN_CORRELATION)
