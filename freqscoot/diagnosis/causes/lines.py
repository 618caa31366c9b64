"""Narrow lines at the wheel rotation frequency and its harmonics (``periodic_excitation``).

Detector: Thomson's harmonic F-test (:mod:`freqscoot.diagnosis.linetest`) on the time
record, in a window ``k·f_w0·(1 ± WHEEL_UNCERTAINTY)`` around every harmonic of the
logged wheel frequency ``f_w0 = v/(πD)``. A line is *detected* where the combined
statistic exceeds the χ²_{2M} point of its Bonferroni share of the cause's false-alarm
rate (:mod:`freqscoot.diagnosis.significance`), the tests being channels × harmonics ×
independent frequency cells (width ``1/T_s``) in the windows. A broad excess near a
harmonic is continuum to the F-test and is never a line.

The fundamental is then estimated from the detected line frequencies (least squares
``f_k = k·f_w``), not taken from v/(πD); the extension puts a line of fitted variance at
each detected (channel, order) on the Welch spectrum.
"""

from __future__ import annotations

import numpy as np

from ..expected import Lines, ModelState
from ..linetest import fisher_statistic
from ..road_level import Context
from ..significance import chi2_threshold, per_test_alpha
from ..spectra import _CLIP
from .base import _DB, Candidate

#: Relative uncertainty of the true wheel rotation frequency about v/(πD) [-]: logged speed
#: ±3 % (GNSS or a calibrated speedometer), the rolling radius under load up to 3 % below
#: the nominal radius (R − δ₀/3 with δ₀ ≈ 5-10 mm static deflection on R ≈ 0.11 m,
#: Pacejka 2012, *Tire and Vehicle Dynamics*, sec. 7.2). A larger speed error is
#: ``speed_mismatch``'s, and lines that far off are missed rather than guessed.
WHEEL_UNCERTAINTY = 0.06


def line_search(ctx: Context, state: ModelState, run) -> dict | None:
    """Harmonic F-test in the windows around k·v/(πD): detected lines and the test's numbers.

    Returns None if no harmonic window lies in the band; else a dict with ``detected``
    [(channel index, order, frequency [Hz], statistic)], ``threshold``, ``alpha``,
    ``n_tests``, the per-window maxima ``window_max`` {order: [stat per channel]} and the
    logged ``f_w0`` [Hz].
    """
    f_w0 = state.speed_m_s / (np.pi * float(state.config["wheel_diameter_m"]))
    lo_b, hi_b = ctx.spectra.band
    x = np.stack([np.asarray(run.channels[c], dtype=float) for c in ctx.channels])
    fgrid, stat, dof, res, amp = fisher_statistic(x, run.sample_rate_hz, hi_b * (1 + WHEEL_UNCERTAINTY),
                                                  getattr(run, "segment_ranges", None))
    orders = [k for k in range(1, int(hi_b / (f_w0 * (1 - WHEEL_UNCERTAINTY))) + 1)
              if k * f_w0 * (1 + WHEEL_UNCERTAINTY) >= lo_b and k * f_w0 * (1 - WHEEL_UNCERTAINTY) <= hi_b]
    if not orders:
        return None
    cells = sum(max(1.0, 2 * WHEEL_UNCERTAINTY * k * f_w0 / res) for k in orders)
    n_tests = cells * len(ctx.channels)
    alpha = per_test_alpha("periodic_excitation", n_tests)
    thr = chi2_threshold(dof, alpha)
    detected, window_max = [], {}
    for k in orders:
        sel = np.nonzero((fgrid >= k * f_w0 * (1 - WHEEL_UNCERTAINTY)) & (fgrid <= k * f_w0 * (1 + WHEEL_UNCERTAINTY))
                         & (fgrid >= lo_b) & (fgrid <= hi_b))[0]
        if sel.size == 0:
            continue
        j = sel[np.argmax(stat[:, sel], axis=1)]                    # best cell per channel
        window_max[k] = [float(stat[i, jj]) for i, jj in enumerate(j)]
        for i, jj in enumerate(j):
            if stat[i, jj] > thr:
                detected.append((i, k, float(fgrid[jj]), float(stat[i, jj]), float(amp[i, jj])))
    return {"detected": detected, "threshold": thr, "alpha": alpha, "n_tests": n_tests, "dof": dof,
            "window_max": window_max, "f_w0": f_w0, "resolution_hz": res}


def fit_periodic_excitation(ctx: Context, state: ModelState) -> Candidate | None:
    """Lines at k·f_w, f_w from the data: out-of-round or non-uniform wheel, hub-motor cogging."""
    if ctx.record is None:
        return None
    key = ("line_search", state.speed_m_s, float(state.config["wheel_diameter_m"]))
    s = ctx.memo.get(key)
    if s is None:
        s = ctx.memo[key] = line_search(ctx, state, ctx.record)
    if s is None or not s["detected"]:
        return None
    det = s["detected"]
    ks = np.array([d[1] for d in det], dtype=float)
    fs_ = np.array([d[2] for d in det])
    fw = float(np.sum(ks * fs_) / np.sum(ks * ks))                  # least squares f_k = k·f_w
    ords = tuple(sorted({d[1] for d in det}))
    # Line variance per detected (channel, order): A²/2 from the F-test amplitude as the
    # start, refined on the Welch spectrum over a ±1 decade log grid (the tapers' amplitude
    # is biased low when the line falls between grid cells).
    base = ctx.evaluate(state)
    K = ctx.line_shapes(fw, ords)                                   # (n_orders, nb)
    power = {c: np.zeros(len(ords)) for c in ctx.channels}
    levels = np.linspace(-2.3, 2.3, 47)
    for i, k, f, st, a in det:
        c = ctx.channels[i]
        o = ords.index(k)
        band = K[o] > 1e-3 * K[o].max()
        P = 0.5 * a * a * np.exp(levels)[:, None]
        M = base[i][None, band] + P * K[o][None, band]
        r = np.clip(ctx.lnS[i][None, band] - np.log(M), -_CLIP, _CLIP)
        power[c][o] = float(P[int(np.argmin(np.sum(ctx.weight[i][None, band] * r * r, axis=1))), 0])
    chans = tuple(c for c in ctx.channels if power[c].any())
    power = {c: power[c] for c in chans}
    new = ctx.fit_level(state.with_(lines=Lines(fw, ords, power)))
    return Candidate("periodic_excitation", "wheel_lines", new,
                     {"fundamental_hz": fw, "orders": list(ords),
                      "line_variance_m2_s4": {c: [float(x) for x in power[c]] for c in chans}},
                     chans, fw, len(det) + 1,
                     {"wheel_frequency_logged_hz": float(s["f_w0"]), "lines_kept": len(det),
                      "total_line_power_db_re_1_m2_s4": {c: float(_DB * np.log(np.sum(power[c]))) for c in chans},
                      "line_test": "Thomson harmonic F-test, Fisher-combined over segments",
                      "line_statistic": [{"channel": ctx.channels[i], "order": k, "frequency_hz": f, "statistic": st}
                                         for i, k, f, st, a in det],
                      "line_threshold": s["threshold"], "line_test_alpha": s["alpha"], "line_tests": s["n_tests"],
                      "line_test_dof": s["dof"], "window_max_statistic": {str(k): v for k, v in s["window_max"].items()}})
