"""Low-frequency content the road does not make: the rider's own motion (``rider_input``) and
gravity leaking into the projected vertical of a sensor that rotates (``orientation_leak``).

Both show as an excess in the band below the model's pitch mode that the road input
cannot produce, and both are fitted with the same extension, ``P_c/(1 + (f/f_c)⁴)`` per
channel (:mod:`freqscoot.diagnosis.expected`), ``f_c`` within ``CUTOFF_RANGE`` (a kinematic
leak's up to ``LOW_BAND_TOP`` × the pitch mode, :func:`rigid_residual`). They
differ in *where* the content is and what it is coherent with:

* ``rider_input``: a force on the vehicle (kicks, weight shifts, sway) moves the deck:
  the excess is significant on the deck channel (and at least one other); where the
  deck is not measured, on at least two channels; on a run with one channel only (a
  phone on the handlebar), on that channel when its gyroscope rules gravity leakage out
  (the fitted term above ``LEAK_MARGIN`` × the bound below) -- the low-band excess a
  road cannot make and gravity cannot leak is then the rider's (steering, sway, kicks).
  On every run the term must be one a rider can make: through the model, the smallest rms
  force at the deck or the handlebar that produces it (:func:`rider_force_rms`) may not
  exceed ``RIDER_FORCE_RMS_FRACTION`` of the rider's weight (by more than ``LEAK_MARGIN``
  in power); a larger term is not accepted as ``rider_input``.
* ``orientation_leak``: a sensor that turns with the handlebar (or tilts with the frame)
  sees ``g·sin θ(t)`` of gravity in its projected vertical. On a single-axis frame sensor
  (deck, handlebar) of a run that measures both hubs, the detector is kinematic
  (:func:`rigid_residual`): the axles sit on the frame, so a frame point's true vertical is
  the interpolation of the hubs along the wheelbase; more than half of the channel's power
  below half the pitch mode outside that interpolation (significantly, the 3 dB of the gain
  criterion) is what a tilted or turning axis adds, and the term is that part's own fit. A
  road, a rider's force or a calibration difference moves the frame and so stays inside the
  interpolation. With the run's other axes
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
from ..significance import chi2_threshold, normal_threshold, per_test_alpha, quasi_dispersion
from ..spectra import _CLIP, BIN_CORRELATION
from .base import Candidate

#: Corner frequency range [Hz] of the rider's voluntary motion and steering corrections:
#: postural sway and corrections lie below ~2-3 Hz (Winter 1995, Gait & Posture 3:193-214),
#: kicks and weight shifts last 0.3-1 s. A fitted corner at the top of the range is not
#: accepted (the excess extends higher: not rider motion); the bottom lies below the
#: trusted band and cannot be resolved, so it is allowed.
CUTOFF_RANGE = (0.3, 4.0)
#: Factor [-] by which the fitted term's low-band power may exceed a bound (the gyro's on gravity
#: leakage, the rider's force's squared on the rider's motion): the 95 %
#: upper chi-square point of a Welch PSD over a few bins (assumption: ≥ 40 degrees of freedom
#: in the low band, where χ²₀.₉₇₅/ν ≈ 1.5) rounded up to 2 (3 dB).
LEAK_MARGIN = 2.0
#: Largest rms vertical force [-, as a fraction of the rider's weight m·g] a rider applies to one
#: interface, the deck or the handlebar, in the rider band: the first harmonic of the vertical
#: force of walking, whose dynamic load factor reaches 0.5 at fast pacing (Bachmann & Ammann 1987,
#: *Vibrations in Structures Induced by Man and Machines*, IABSE Structural Engineering Documents 3e,
#: ch. 2), as an rms, 0.5/√2. A rider standing on a deck shifts weight less than a walker, so this
#: bounds kicks, weight shifts and steering pushes from above.
RIDER_FORCE_RMS_FRACTION = 0.5 / np.sqrt(2.0)
#: The points the rider's force acts at (the frame points under the feet and the hands).
RIDER_INTERFACES = ("deck", "handlebar")
_G = 9.80665
_FC = np.geomspace(CUTOFF_RANGE[0], CUTOFF_RANGE[1], 10)
#: Top of the low band [-, × the model's pitch-mode frequency]: the rider's force is integrated,
#: the gyro's bound compared and the axes' coherence sought up to it, and a leak's corner may reach
#: it (a sensor on the frame turns with the frame's pitch motion as well as with the rider's
#: steering, so the rotation that leaks gravity has content up to the pitch mode and through it).
LOW_BAND_TOP = 1.5
_LEVELS = np.linspace(-6.0, 8.0, 29)       # ln(P / Ŝ at the lowest bin); the profile refines it
_FC_FINE = np.geomspace(CUTOFF_RANGE[0], CUTOFF_RANGE[1], 49)   # 5.5 % steps: the corner's profile
#: ln-level offsets [-] of the profile about the coarse best level at each corner: ±1.5 (3× the
#: coarse step) in steps of 0.25 (28 %); the parabola through the best three places the level
#: between them (χ² is smooth in ln P), as the corner's between the corners of :data:`_FC_FINE`.
_LEVEL_OFFSETS = np.arange(-1.5, 1.5 + 1e-9, 0.25)


def _parabola_min(x, y) -> tuple:
    """``(x*, y*)``: the vertex of the parabola through the smallest of ``y`` and its neighbours
    (the grid point itself at an end or where the three are not convex)."""
    k = int(np.argmin(y))
    if k in (0, len(y) - 1):
        return float(x[k]), float(y[k])
    (x0, x1, x2), (y0, y1, y2) = x[k - 1:k + 2], y[k - 1:k + 2]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    A = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
    B = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
    if A <= 0:
        return float(x1), float(y1)
    xv = float(np.clip(-B / (2 * A), x0, x2))
    return xv, float(min(y1, y1 + A * (xv - x1) ** 2 + (2 * A * x1 + B) * (xv - x1)))


def _profile(chi, levels) -> tuple:
    """Per row of ``chi`` (corners × levels) with the ln levels ``levels`` (same shape): the minimum
    over the levels and the ln level there (parabolic)."""
    out = np.array([_parabola_min(lv, row) for lv, row in zip(levels, chi)])
    return out[:, 1], out[:, 0]


def _pitch_hz(cfg) -> float:
    return next((m.frequency_hz for m in mode_list(assemble(cfg.flat())) if m.label == "pitch"), 4.5)


def _chi_grid(ctx: Context, i: int, M_i, fc, P) -> np.ndarray:
    """χ² [-] of channel ``i`` with the term ``P·low_shape(f, f_c)`` added, (nfc, nl): on the grid
    ``fc`` × ``P`` for ``P`` of shape (nl,), or per corner for ``P`` of shape (nfc, nl).

    Bins where even the largest term of the grid is below 1e-9 of the model (the term falls as
    f⁻⁴ above its corner) change ln M by less than 1e-9: their share of χ² is the model's own,
    summed once, so the grid is evaluated on the low bins only (exact to that 1e-9)."""
    fc, P = np.asarray(fc, dtype=float), np.asarray(P, dtype=float)
    f, w, lnS = ctx.f, ctx.weight[i], ctx.lnS[i]
    live = np.max(P) * low_shape(f, np.max(fc)) > 1e-9 * M_i
    r0 = np.clip(lnS[~live] - np.log(np.maximum(M_i[~live], 1e-300)), -_CLIP, _CLIP)
    fixed = np.sum(w[~live] * r0 * r0)
    L = low_shape(f[None, live], fc[:, None])                             # (nfc, n_live)
    Mt = M_i[None, None, live] + (P[None, :, None] if P.ndim == 1 else P[:, :, None]) * L[:, None, :]
    r = np.clip(lnS[None, None, live] - np.log(Mt), -_CLIP, _CLIP)
    return (np.sum(w[live] * r * r, axis=-1) + fixed) / ctx.var / BIN_CORRELATION


def _corner_interval(fc, profile, disp) -> list:
    """95 % profile-likelihood interval [Hz] of the corner: where ``(χ²_prof − min)/disp`` ≤ χ²₁(0.95),
    interpolated linearly in ln f_c at the crossings; an end that does not cross is the grid's end
    (the corner range, :data:`CUTOFF_RANGE`)."""
    o = np.argsort(fc)
    x, y = np.log(np.asarray(fc)[o]), (np.asarray(profile)[o] - np.min(profile)) / disp - chi2_threshold(1, 0.05)
    k = int(np.argmin(y))
    ends = []
    for step in (-1, 1):
        j = k
        while 0 <= j + step < x.size and y[j + step] <= 0:
            j += step
        if 0 <= j + step < x.size:
            t = y[j] / (y[j] - y[j + step])
            ends.append(float(np.exp(x[j] + t * (x[j + step] - x[j]))))
        else:
            ends.append(float(np.exp(x[j])))
    return ends


def low_band_fit(ctx: Context, state: ModelState, cause: str) -> dict:
    """Per channel: best (P, f_c), likelihood ratio over dispersion, threshold, and the corner's 95 %
    profile interval.

    A scan over :data:`_FC` × :data:`_LEVELS` (one batched array; steps of 33 % in f_c and 65 % in
    P, coarser than the 5 % by which rides are compared), refined on the corner's profile
    likelihood within two coarse steps of the best corner (the corners of :data:`_FC_FINE`, the
    level minimised per corner about the coarse best); parabolic vertices place the corner and the
    level between grid points. The interval reads the fine profile where it was computed and the
    coarse one (the level minimised on the coarse grid) beyond. A best coarse point on the
    corner's top or a level's edge, or a refined corner at the top, is ``at_upper_edge`` (the
    excess is not a low-band term there)."""
    M = ctx.evaluate(state)
    thr = chi2_threshold(2, per_test_alpha(cause, len(ctx.channels)))
    out = {}
    for i, c in enumerate(ctx.channels):
        if c in state.low:
            continue
        w = ctx.weight[i]
        r0 = np.clip(ctx.lnS[i] - np.log(np.maximum(M[i], 1e-300)), -_CLIP, _CLIP)
        chi0 = np.sum(w * r0 * r0) / ctx.var / BIN_CORRELATION
        lv = np.log(ctx.spectra.psd[i, 0]) + _LEVELS                     # ln P grid
        chi = _chi_grid(ctx, i, M[i], _FC, np.exp(lv))
        a, b = np.unravel_index(int(np.argmin(chi)), chi.shape)
        # Profile over the corner near the coarse best: per corner the level minimised on a fine
        # grid about the coarse scan's best level there (parabola through the best three), the
        # corner then placed by the parabola through the profile's best three.
        near = (_FC_FINE >= _FC[max(a - 2, 0)] * (1 - 1e-9)) & (_FC_FINE <= _FC[min(a + 2, _FC.size - 1)] * (1 + 1e-9))
        fc_f = _FC_FINE[near]
        centre = np.interp(np.log(fc_f), np.log(_FC), lv[np.argmin(chi, axis=1)])
        fl = centre[:, None] + _LEVEL_OFFSETS[None, :]
        prof = _profile(_chi_grid(ctx, i, M[i], fc_f, np.exp(fl)), fl)[0]
        x, best = _parabola_min(np.log(fc_f), prof)
        fx = np.interp(x, np.log(fc_f), centre) + _LEVEL_OFFSETS
        pf, lf = _profile(_chi_grid(ctx, i, M[i], [np.exp(x)], np.exp(fx)[None]), fx[None])
        y, best = float(lf[0]), min(best, float(pf[0]))
        n_c = float(np.sum(w)) / BIN_CORRELATION
        disp = quasi_dispersion(best, n_c, 2)
        outside = (_FC < fc_f[0]) | (_FC > fc_f[-1])
        interval = _corner_interval(np.r_[_FC[outside], fc_f], np.r_[chi.min(axis=1)[outside], prof], disp)
        out[c] = {"P": float(np.exp(y)), "fc": float(np.exp(x)), "lr": float((chi0 - best) / disp),
                  "threshold": thr, "at_upper_edge": a == _FC.size - 1 or b in (0, _LEVELS.size - 1)
                  or x >= np.log(CUTOFF_RANGE[1]) - 1e-9,
                  "fc_interval_95": interval}
    return out


def rider_force_rms(ctx: Context, state: ModelState, channel: str, fit: dict, f_top: float) -> tuple:
    """``(F [N], interface)``: the smallest rms force at one rider interface
    (:data:`RIDER_INTERFACES`) that makes the fitted low-band term on ``channel``.

    Through the model at ``state.config`` (:func:`freqscoot.model.response.point_force_response`,
    the rider's passive impedance included), the force PSD the term needs at frequency f is
    ``L(f)/|H(f)|²``; its integral over the band's bins up to ``f_top`` [Hz] is F². Below the
    bounce mode the scooter follows the road on its tires, so ``|H|`` falls as f² and a flat
    excess needs a force growing toward low frequencies.
    """
    from ...model.response import point_force_response

    sel = ctx.f <= f_top
    f = ctx.f[sel]
    if f.size == 0:
        return 0.0, RIDER_INTERFACES[0]
    term = fit["P"] * low_shape(f, fit["fc"])
    model = assemble(state.config.flat())
    need = {p: float(np.sum(term / np.maximum(np.abs(point_force_response(model, f, p, (channel,))[:, 0]) ** 2,
                                              1e-300)) * ctx.df) for p in RIDER_INTERFACES}
    at = min(need, key=need.get)
    return float(np.sqrt(need[at])), at


def _significant(fits: dict) -> list:
    return [c for c, v in fits.items() if v["lr"] > v["threshold"] and not v["at_upper_edge"]]


def _candidate(ctx, state, cause, extension, chans, fits, evidence, refit=None):
    low = {**state.low, **{c: (fits[c]["P"], fits[c]["fc"]) for c in chans}}
    new = ctx.fit_level(state.with_(low=low))
    f_pitch = _pitch_hz(state.config)
    return Candidate(cause, extension, new,
                     {"level_m2_s4_per_hz": {c: fits[c]["P"] for c in chans},
                      "corner_hz": {c: fits[c]["fc"] for c in chans}},
                     tuple(chans), float(np.median([fits[c]["fc"] for c in chans])), 2 * len(chans),
                     {"likelihood_ratio": {c: fits[c]["lr"] for c in chans},
                      "corner_interval_95_hz": {c: fits[c]["fc_interval_95"] for c in chans},
                      "likelihood_ratio_threshold": fits[chans[0]]["threshold"], "model_pitch_hz": f_pitch, **evidence},
                     refit)


def fit_rider_input(ctx: Context, state: ModelState) -> Candidate | None:
    """Low-frequency excess on the deck (and another channel): the rider's own motion."""
    fits = low_band_fit(ctx, state, "rider_input")
    sig = _significant(fits)
    # A term larger than a rider can push is not the rider's (RIDER_FORCE_RMS_FRACTION; the
    # power margin of the gyro bound, LEAK_MARGIN, covers the term's estimation scatter).
    f_top = LOW_BAND_TOP * _pitch_hz(state.config)
    bound = RIDER_FORCE_RMS_FRACTION * float(state.config["rider_mass_kg"]) * _G
    force = {c: rider_force_rms(ctx, state, c, fits[c], f_top) for c in sig}
    sig = [c for c in sig if force[c][0] ** 2 <= LEAK_MARGIN * bound ** 2]
    evidence = {"rider_force": {c: {"rms_N": force[c][0], "at": force[c][1]} for c in sig},
                "rider_force_bound_N": bound}
    if "deck" in ctx.channels:
        ok = "deck" in sig and len(sig) >= 2
    elif len(ctx.channels) == 1 and sig:
        ratio = _leak_ratio(ctx, sig[0], fits[sig[0]], f_top)
        ok = ratio is not None and ratio > LEAK_MARGIN
        evidence["gyro_leak_bound"] = {sig[0]: {"term_over_gyro_bound": ratio, "margin": LEAK_MARGIN}}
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


#: Locations whose vertical the rigid-frame kinematics predicts from the two hubs, and the
#: model position [config path] of each along the wheelbase.
_FRAME_POINTS = {"deck": "frame.deck_x_m", "handlebar": "frame.handlebar_x_m"}
#: Lowest Welch bin [in Δf] of the kinematic test (each window's mean is removed, so bin 1 holds
#: the record's content at 0.5-1.5·Δf, not the mean).
LOW_BIN = 1.0


def rigid_residual(ctx: Context, state: ModelState, channel: str) -> dict | None:
    """Share of ``channel``'s low-band power that the frame's rigid motion on its wheels does not explain.

    The axles sit on the frame (no suspension), so below the frame's first bending the true
    vertical at a frame point x along the wheelbase p is the kinematic interpolation of the
    hubs, ``z(x) = (1 − x/p)·z_rear + (x/p)·z_front``, whatever the tires do and whatever
    moves the frame (road, rider's force, a calibration difference: all through its heave
    and pitch). What the channel holds beyond it, ``e = a_c − (1 − x/p)·a_rear − (x/p)·a_front``,
    is what a sensor of that point adds that is not the vertical motion: gravity and
    horizontal accelerations leaking into a tilted or turning single axis (and the hubs'
    own), flex of the stem or deck, a wrong x/p. The statistic uses the band where the
    rider's steering, lean and speed corrections live (below 2-3 Hz, Winter 1995;
    :data:`CUTOFF_RANGE`) and the road's content is lowest: ``R = Σ S_e / Σ S_c`` over the
    Welch bins from ``LOW_BIN``·Δf to half the model's pitch mode. The trusted band of the
    model fits starts higher (1 Hz); this test compares data with data and needs no model there.

    Null and threshold: the gain criterion's 3 dB (issue #8 item 5) — a part of the
    channel worth naming is at least as large as the rest (``R ≥ 1/2``: removing it changes
    the channel by ≥ 3 dB). At ``S_e = S_c/2``, with the rigid part r and the rest e independent
    complex Gaussian Fourier coefficients of equal variance S, ``R̂ − 1/2 ≈ mean(u)/(2S)`` with
    ``u = (|e|² − |r|²)/2 − Re(r·e*)`` of variance S² per periodogram (χ²₂): ``var R̂ = 1/(2ν_b)``
    for the ``ν_b = ν·n_bins/BIN_CORRELATION`` degrees of freedom pooled over the band (delta
    method; twice the Beta(ν_b/2, ν_b/2) variance of two *separately* estimated parts, since the
    channel's estimate contains the residual's). The threshold is the normal upper point at the
    cause's share of the family-wise rate over the channels tested (ν_b > 100);
    tests/test_rigid_frame_residual.py checks the scatter by simulation.

    Returns ``{"ratio", "threshold", "band_hz", "position_fraction", "term"}`` or None when the
    run lacks either hub or the channel is not a frame point (x/p from the model's configuration);
    ``term`` is ``{"P" [(m/s²)²/Hz], "fc" [Hz]}`` of ``P/(1 + (f/f_c)⁴)`` fitted (least squares in
    log) to S_e over 2·Δf to the pitch mode: the extension's term, f_c on a 49-point log grid
    from ``CUTOFF_RANGE``'s bottom to ``LOW_BAND_TOP`` × the pitch mode. (With the rider band's
    4 Hz top, five of the ten orientation-leak bench seeds put the corner on it.)
    """
    from scipy.signal import resample_poly

    from ...spectra.welch import pooled_welch_psd

    rec = ctx.record
    chans = getattr(rec, "channels", None) or {}
    if channel not in _FRAME_POINTS or not all(k in chans for k in ("front_hub", "rear_hub", channel)):
        return None
    flat = state.config.flat()
    k = float(flat[_FRAME_POINTS[channel]]) / float(flat["wheelbase_m"])
    f_hi = 0.5 * _pitch_hz(state.config)
    key = ("rigid_residual", channel, k)
    if key not in ctx.memo:                   # the data's spectra: the same for every state of the run
        x = np.asarray(chans[channel], dtype=float)
        both = np.stack([x, x - (1.0 - k) * np.asarray(chans["rear_hub"], dtype=float)
                         - k * np.asarray(chans["front_hub"], dtype=float)])
        # Only the bins below the pitch mode are used: decimate by the largest power of two q that
        # keeps ≥ 8 × the pitch mode (polyphase FIR, flat far above it), so the Welch windows have
        # the same length in time and the bins fall on the same Δf grid, at 1/q of the cost.
        fs = float(rec.sample_rate_hz)
        q = int(2 ** max(0, np.floor(np.log2(fs / (8.0 * _pitch_hz(state.config))))))
        if q > 1:
            both = resample_poly(both, 1, q, axis=1)
        ranges = tuple((a // q, b // q) for a, b in (tuple(getattr(rec, "segment_ranges", ())) or ((0, x.size),)))
        w = pooled_welch_psd([both[:, a:b] for a, b in ranges], fs / q, resolution_hz=ctx.df)
        ctx.memo[key] = (np.asarray(w.frequency_hz), np.asarray(w.psd).reshape(2, -1), float(w.dof))
    fw, S_all, dof = ctx.memo[key]
    sel = (fw >= LOW_BIN * (fw[1] - fw[0])) & (fw <= f_hi)
    if not sel.any():
        return None
    S = S_all[:, sel]
    ratio = float(np.sum(S[1]) / max(float(np.sum(S[0])), 1e-300))
    nu_b = dof * int(sel.sum()) / BIN_CORRELATION
    n_tests = sum(c in _FRAME_POINTS for c in ctx.channels)
    z = normal_threshold(per_test_alpha("orientation_leak", n_tests))
    # The non-rigid part's own low-pass fit (P, f_c) over the bins up to the pitch mode: the
    # term the extension adds, shaped by the measured leak, not by the model's broad misfit.
    # Least squares per corner in closed form, so the corner grid can be as fine as the profile's.
    up = (fw >= 2.0 * (fw[1] - fw[0])) & (fw <= 2.0 * f_hi)
    # Corners from the rider band's bottom to the low band's top: the leak's rotation follows the
    # frame's pitch too (LOW_BAND_TOP), not only the rider's steering (CUTOFF_RANGE's top).
    fcs = np.geomspace(CUTOFF_RANGE[0], LOW_BAND_TOP * 2.0 * f_hi, _FC_FINE.size)
    L = low_shape(fw[up][None, :], fcs[:, None])                          # (nfc, nb)
    lnE = np.log(np.maximum(S_all[1, up], 1e-300))
    lnP = np.mean(lnE[None, :] - np.log(L), axis=1)                       # least squares level per corner
    sse = np.sum((lnE[None, :] - lnP[:, None] - np.log(L)) ** 2, axis=1)
    j = int(np.argmin(sse))
    return {"ratio": ratio, "threshold": float(0.5 + z / np.sqrt(2.0 * nu_b)),
            "band_hz": [float(fw[sel][0]), float(fw[sel][-1])], "position_fraction": k,
            "term": {"P": float(np.exp(lnP[j])), "fc": float(fcs[j])}}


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


def _term_lr(ctx: Context, state: ModelState, channel: str, term: dict) -> float:
    """Likelihood ratio [-] of adding ``term`` (P, f_c) to ``channel``'s model, over the dispersion (as
    :func:`low_band_fit`), for the evidence."""
    i = ctx.channels.index(channel)
    M = ctx.evaluate(state)[i]
    w = ctx.weight[i]
    chis = []
    for Mt in (M, M + term["P"] * low_shape(ctx.f, term["fc"])):
        r = np.clip(ctx.lnS[i] - np.log(np.maximum(Mt, 1e-300)), -_CLIP, _CLIP)
        chis.append(float(np.sum(w * r * r)) / ctx.var / BIN_CORRELATION)
    n_c = float(np.sum(w)) / BIN_CORRELATION
    return float((chis[0] - chis[1]) / quasi_dispersion(chis[1], n_c, 2))


def fit_orientation_leak(ctx: Context, state: ModelState) -> Candidate | None:
    """Low-frequency excess on a rotating sensor: not the frame's rigid motion (single-axis channels
    with both hubs measured), coherent with its other axes, or absent on the deck."""
    fits = low_band_fit(ctx, state, "orientation_leak")
    sig = _significant(fits)
    f_top = LOW_BAND_TOP * _pitch_hz(state.config)
    axes = getattr(ctx.record, "axes", None) or {}
    chans, ev, bounds, rigid = [], {}, {}, {}
    for c in fits:
        own_axes = any(k.startswith(c + "_") for k in axes)
        rr = None if own_axes else rigid_residual(ctx, state, c)
        if rr is None:
            continue
        rigid[c] = rr
        # A single axis whose low band is mostly not the frame's motion: the kinematic test is the
        # detector, and the term is the non-rigid part's own fit (its level and corner from the
        # data, not from the model's misfit); acceptance then weighs what it buys against the model.
        if rr["ratio"] > rr["threshold"]:
            fits[c] = {**fits[c], **rr["term"], "lr": _term_lr(ctx, state, c, rr["term"])}
            chans.append(c)
    for c in sig:
        if c in rigid:
            continue                          # decided by the kinematic test above
        ratio = _leak_ratio(ctx, c, fits[c], f_top)
        if ratio is not None:
            bounds[c] = {"term_over_gyro_bound": ratio, "margin": LEAK_MARGIN}
            if ratio > LEAK_MARGIN:
                continue                      # more than gravity can leak at the measured rotation
            if f"{c}_x" in axes:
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
    detector = ("not the frame's rigid motion" if all(c in rigid for c in chans) else
                "axis coherence" if ev else "excess absent on the deck")
    rigid_chans = tuple(c for c in chans if c in rigid)

    def refit(other: Context, st: ModelState) -> Candidate | None:
        # The same channels' terms on another record (a half), each from the estimate its
        # detector used (the non-rigid part's fit, or the channel's low-band fit), ungated.
        fits_o = low_band_fit(other, st, "orientation_leak")
        for c in rigid_chans:
            rr_o = rigid_residual(other, st, c)
            if rr_o is None:
                return None
            fits_o[c] = {**fits_o[c], **rr_o["term"]}
        return _candidate(other, st, "orientation_leak", "gravity_leak", chans, fits_o, {})

    return _candidate(ctx, state, "orientation_leak", "gravity_leak", chans, fits,
                      {"axis_coherence": ev, "detector": detector,
                       "rigid_frame_residual": {c: rigid[c] for c in chans if c in rigid},
                       "gyro_leak_bound": {c: bounds[c] for c in chans if c in bounds}}, refit)
