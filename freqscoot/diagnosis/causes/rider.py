"""Low-frequency content the road does not make: the rider's own motion (``rider_input``) and
gravity leaking into the projected vertical of a sensor that rotates (``orientation_leak``).

Both show as an excess in the band below the model's pitch mode that the road input
cannot produce, and both are fitted with the same extension, ``P_c/(1 + (f/f_c)⁴)`` per
channel (:mod:`freqscoot.diagnosis.expected`), ``f_c`` within ``CUTOFF_RANGE``. They
differ in *where* the content is and what it is coherent with:

* ``rider_input``: a force on the vehicle (kicks, weight shifts, sway) moves the deck:
  the excess is significant on the deck channel (and at least one other); where the
  deck is not measured, on at least two channels; on a run with one channel only (a
  phone on the handlebar), on that channel when its gyroscope rules gravity leakage out
  (the fitted term above ``LEAK_MARGIN`` × the bound below) -- the low-band excess a
  road cannot make and gravity cannot leak is then the rider's (steering, sway, kicks).
* ``orientation_leak``: a sensor that turns with the handlebar (or tilts with the frame)
  sees ``g·sin θ(t)`` of gravity in its projected vertical. With the run's other axes
  (``<location>_x/_y/_z``, ``<location>_gyro_*``; :attr:`MeasuredRun.axes` where the reader
  keeps them) the excess must be coherent with them in the low band (Welch coherence,
  H0 ``P(γ̂² > x) = (1 − x)^{n_d − 1}``, n_d independent segments; Bendat & Piersol 2010,
  sec. 9.2.3); without them, it is an excess on a channel while the deck — which does
  not steer — shows none.

How large the leak can be, from the gyroscope (where the run has one, ``<location>_gyro_*``):
a sensor tilting by θ(t) about its mean attitude sees gravity at θ from the mean direction.
A vertical *projected on the mean gravity direction* (the reader's triaxial projection; the
channel has horizontals ``<location>_x``) then reads ``g·cos θ``: the leak is
``g·(1 − cos θ) ≈ g·θ²/2``, second order in the angle — the first-order ``g·sin θ`` goes into
the horizontals, so coherence with them shows the vehicle's own pitch motion, not a leak. A
single-axis sensor on a mount tilted by θ₀ reads ``g·cos(θ₀ + θ)``, whose first-order part
``g·sin θ₀·(n̂·θ)`` has a PSD bounded by ``g²·Σ_k S_θk`` (and is coherent with the rates: the coherence test
below applies). θ² is bounded by the sum of the squared integrals of
the rates about the two horizontal axes of the levelled frame (all three in raw sensor axes),
per gap-free segment with its linear trend removed (a constant gyro bias --
a BMI160's zero-rate offset is up to ±3 °/s -- integrates to a ramp; the angle random walk,
0.007 °/s/√Hz, stays below 0.1° over minutes); slow attitude changes are kept, since against
the record's mean gravity direction they leak too (a lean into a coordinated turn does not, so
the bound is conservative there). Rotation about the vertical (yaw, steering) does not tilt. A fitted low-band term
with more power in the low band than ``LEAK_MARGIN`` × the bound's is more than gravity can
leak: that channel is not accepted as ``orientation_leak`` (the bound is in the evidence); on
a projected vertical within the bound, the bound is the test (no coherence is required).

Significance: per channel, the likelihood ratio of the fitted term (2 parameters) over
the residual dispersion (quasi-likelihood) must exceed the χ²₂ point of the cause's
share of the family-wise false-alarm rate per channel (:mod:`freqscoot.diagnosis.significance`).
"""

from __future__ import annotations

import numpy as np

from ...model.assembly import assemble
from ...model.modes import mode_list
from ..expected import ModelState, low_shape
from ..road_level import Context
from ..significance import chi2_threshold, per_test_alpha
from ..spectra import _CLIP, BIN_CORRELATION
from .base import Candidate

#: Corner frequency range [Hz] of the rider's voluntary motion and steering corrections:
#: postural sway and corrections lie below ~2-3 Hz (Winter 1995, Gait & Posture 3:193-214),
#: kicks and weight shifts last 0.3-1 s. A fitted corner at the top of the range is not
#: accepted (the excess extends higher: not rider motion); the bottom lies below the
#: trusted band and cannot be resolved, so it is allowed.
CUTOFF_RANGE = (0.3, 4.0)
#: Factor [-] by which the fitted term's low-band power may exceed the gyro bound: the 95 %
#: upper chi-square point of a Welch PSD over a few bins (assumption: ≥ 40 degrees of freedom
#: in the low band, where χ²₀.₉₇₅/ν ≈ 1.5) rounded up to 2 (3 dB).
LEAK_MARGIN = 2.0
_G = 9.80665
_FC = np.geomspace(CUTOFF_RANGE[0], CUTOFF_RANGE[1], 10)
_LEVELS = np.linspace(-6.0, 8.0, 57)       # ln(P / Ŝ at the lowest bin)


def _pitch_hz(cfg) -> float:
    return next((m.frequency_hz for m in mode_list(assemble(cfg.flat())) if m.label == "pitch"), 4.5)


def low_band_fit(ctx: Context, state: ModelState, cause: str) -> dict:
    """Per channel: best (P, f_c), likelihood ratio over dispersion, and threshold."""
    M = ctx.evaluate(state)
    L = low_shape(ctx.f[None, :], _FC[:, None])                        # (nfc, nb)
    thr = chi2_threshold(2, per_test_alpha(cause, len(ctx.channels)))
    out = {}
    for i, c in enumerate(ctx.channels):
        if c in state.low:
            continue
        w = ctx.weight[i]
        r0 = np.clip(ctx.lnS[i] - np.log(np.maximum(M[i], 1e-300)), -_CLIP, _CLIP)
        chi0 = np.sum(w * r0 * r0) / ctx.var / BIN_CORRELATION
        P = ctx.spectra.psd[i, 0] * np.exp(_LEVELS)                     # (nl,)
        Mt = M[i][None, None, :] + P[None, :, None] * L[:, None, :]     # (nfc, nl, nb)
        r = np.clip(ctx.lnS[i][None, None, :] - np.log(Mt), -_CLIP, _CLIP)
        chi = np.sum(w * r * r, axis=-1) / ctx.var / BIN_CORRELATION
        a, b = np.unravel_index(int(np.argmin(chi)), chi.shape)
        n_c = float(np.sum(w)) / BIN_CORRELATION
        disp = max(1.0, float(chi[a, b]) / max(n_c - 2.0, 1.0))
        out[c] = {"P": float(P[b]), "fc": float(_FC[a]), "lr": float((chi0 - chi[a, b]) / disp), "threshold": thr,
                  "at_upper_edge": a == _FC.size - 1 or b in (0, _LEVELS.size - 1)}
    return out


def _significant(fits: dict) -> list:
    return [c for c, v in fits.items() if v["lr"] > v["threshold"] and not v["at_upper_edge"]]


def _candidate(ctx, state, cause, extension, chans, fits, evidence):
    low = {**state.low, **{c: (fits[c]["P"], fits[c]["fc"]) for c in chans}}
    new = ctx.fit_level(state.with_(low=low))
    f_pitch = _pitch_hz(state.config)
    return Candidate(cause, extension, new,
                     {"level_m2_s4_per_hz": {c: fits[c]["P"] for c in chans},
                      "corner_hz": {c: fits[c]["fc"] for c in chans}},
                     tuple(chans), float(np.median([fits[c]["fc"] for c in chans])), 2 * len(chans),
                     {"likelihood_ratio": {c: fits[c]["lr"] for c in chans},
                      "likelihood_ratio_threshold": fits[chans[0]]["threshold"], "model_pitch_hz": f_pitch, **evidence})


def fit_rider_input(ctx: Context, state: ModelState) -> Candidate | None:
    """Low-frequency excess on the deck (and another channel): the rider's own motion."""
    fits = low_band_fit(ctx, state, "rider_input")
    sig = _significant(fits)
    evidence = {}
    if "deck" in ctx.channels:
        ok = "deck" in sig and len(sig) >= 2
    elif len(ctx.channels) == 1 and sig:
        ratio = _leak_ratio(ctx, sig[0], fits[sig[0]], 1.5 * _pitch_hz(state.config))
        ok = ratio is not None and ratio > LEAK_MARGIN
        evidence = {"gyro_leak_bound": {sig[0]: {"term_over_gyro_bound": ratio, "margin": LEAK_MARGIN}}}
    else:
        ok = len(sig) >= 2
    if not ok:
        return None
    return _candidate(ctx, state, "rider_input", "rider_motion", sig, fits, evidence)


def _axis_coherence(ctx: Context, channel: str, fmax: float) -> dict | None:
    """Largest Welch coherence of ``channel`` with its location's other axes below ``fmax`` [Hz],
    and the H0 threshold at the cause's share over bins × axes; None without axes."""
    from ...spectra.welch import coherence

    rec = ctx.record
    axes = getattr(rec, "axes", None) or {}
    others = [k for k in axes if k.startswith(channel + "_") and not k.endswith("_z")]
    if not others:
        return None
    x = np.asarray(rec.channels[channel], dtype=float)
    fs = rec.sample_rate_hz
    best, n_bins = 0.0, 0
    for k in others:
        f, g = coherence(x, np.asarray(axes[k], dtype=float), fs, resolution_hz=ctx.df)
        sel = (f >= ctx.f[0]) & (f <= fmax)
        n_bins += int(sel.sum())
        if sel.any():
            best = max(best, float(np.max(g[sel])))
    n_d = max(ctx.spectra.dof / 2.0, 2.0)
    alpha = per_test_alpha("orientation_leak", max(n_bins, 1) * len(ctx.channels))
    return {"max_coherence": best, "threshold": float(1.0 - alpha ** (1.0 / (n_d - 1.0))), "axes": others}


def leak_bound_psd(ctx: Context, channel: str) -> np.ndarray | None:
    """Upper bound [(m/s²)²/Hz] at ``ctx.f`` on the gravity leak into ``channel`` from its gyro (module
    docstring), or None when the run has no rates for the channel's location."""
    from scipy.integrate import cumulative_trapezoid
    from scipy.signal import detrend

    from ...spectra.welch import pooled_welch_psd

    rec = ctx.record
    axes = getattr(rec, "axes", None) or {}
    # In the reader's levelled frame (horizontals ``_x``/``_y``, no ``_z``) only the rates about the
    # horizontal axes tilt the sensor; in raw sensor axes (a ``_z`` axis) all three count (a bound).
    levelled = f"{channel}_x" in axes and f"{channel}_z" not in axes
    names = "xy" if levelled else "xyz"
    rates = [np.asarray(axes[k], dtype=float) for k in (f"{channel}_gyro_{a}" for a in names) if k in axes]
    if not rates:
        return None
    fs = rec.sample_rate_hz
    projected = f"{channel}_x" in axes
    n = rates[0].size
    ranges = tuple(getattr(rec, "segment_ranges", ())) or ((0, n),)
    pieces = []
    for a, b in ranges:
        if b - a < 16:
            continue
        # Trapezoidal integral, linear trend (the bias) removed.
        theta = np.stack([detrend(cumulative_trapezoid(w[a:b], dx=1.0 / fs, initial=0.0)) for w in rates])
        # Projected: g(1 − cos|θ|). Single-axis: the first-order leak g·(n·θ) with |n| = sin θ₀ ≤ 1 has
        # PSD ≤ g²·Σ_k S_θk (Cauchy-Schwarz), so the rows are g·θ_k and their PSDs are summed.
        pieces.append(_G * (1.0 - np.cos(np.sqrt(np.sum(theta ** 2, axis=0))))[None, :] if projected else _G * theta)
    if not pieces:
        return None
    w = pooled_welch_psd(pieces, fs, resolution_hz=ctx.df)
    psd = np.asarray(w.psd).reshape(-1, np.asarray(w.frequency_hz).size).sum(axis=0)
    return np.interp(ctx.f, w.frequency_hz, psd)


def _leak_ratio(ctx: Context, channel: str, fit: dict, f_top: float) -> float | None:
    """Low-band (≤ ``f_top``) power of the fitted term over that of :func:`leak_bound_psd` [-], or None."""
    bound = leak_bound_psd(ctx, channel)
    if bound is None:
        return None
    sel = ctx.f <= f_top
    term = fit["P"] * low_shape(ctx.f[sel], fit["fc"])
    return float(np.sum(term) / max(float(np.sum(bound[sel])), 1e-300))


def fit_orientation_leak(ctx: Context, state: ModelState) -> Candidate | None:
    """Low-frequency excess on a rotating sensor: coherent with its other axes, or absent on the deck."""
    fits = low_band_fit(ctx, state, "orientation_leak")
    sig = _significant(fits)
    f_top = 1.5 * _pitch_hz(state.config)
    chans, ev, bounds = [], {}, {}
    for c in sig:
        ratio = _leak_ratio(ctx, c, fits[c], f_top)
        if ratio is not None:
            bounds[c] = {"term_over_gyro_bound": ratio, "margin": LEAK_MARGIN}
            if ratio > LEAK_MARGIN:
                continue                      # more than gravity can leak at the measured rotation
            if f"{c}_x" in (getattr(ctx.record, "axes", None) or {}):
                chans.append(c)               # projected vertical: a θ² leak is not coherent with θ; the bound decides
                continue
        coh = _axis_coherence(ctx, c, f_top)
        if coh is not None:
            ev[c] = coh
            if coh["max_coherence"] > coh["threshold"]:
                chans.append(c)
        elif c != "deck" and "deck" in ctx.channels and "deck" not in sig:
            chans.append(c)
    if not chans:
        return None
    return _candidate(ctx, state, "orientation_leak", "gravity_leak", chans, fits,
                      {"axis_coherence": ev, "detector": "axis coherence" if ev else "excess absent on the deck",
                       "gyro_leak_bound": {c: bounds[c] for c in chans if c in bounds}})
