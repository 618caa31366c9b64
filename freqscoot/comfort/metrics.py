"""Frequency-weighted vibration metrics from PSDs and from sampled signals.

Units: frequency f [Hz], one-sided acceleration PSD S [(m/s²)²/Hz], acceleration
[m/s²], sampling rate fs [Hz], vibration dose value [m/s^1.75].

====================  ==============================  ============================
Quantity              Definition                      Source (ISO 2631-1:1997)
====================  ==============================  ============================
weighted r.m.s. a_w   ``sqrt(∫ |W(f)|² S(f) df)``     6.1 Eq. (1), Parseval form
vibration dose value  ``(∫ a_w(t)⁴ dt)^(1/4)``        6.3.2
crest factor          ``max |a_w(t)| / a_w,rms``      6.2.1
====================  ==============================  ============================
"""

from __future__ import annotations

import math

import numpy as np
from scipy import fft as sp_fft
from scipy import integrate

from ..errors import FreqscootError, check_positive
from .weighting import _brief, settling_time_constant_s, weighting

__all__ = ["weighted_rms", "weight_signal", "vdv", "crest_factor"]


def _frequency_grid(f) -> np.ndarray:
    try:
        f = np.asarray(f, dtype=float)
    except (TypeError, ValueError):
        raise FreqscootError("f", _brief(f), "must be a 1-D array of frequencies [Hz]") from None
    if f.ndim != 1:
        raise FreqscootError("f", f"array of shape {f.shape}", "must be one-dimensional")
    # A single point integrates to zero by the trapezoid rule, which would silently
    # report "no vibration"; demand a real grid instead.
    if f.size < 2:
        raise FreqscootError("f", f"{f.size} point(s)", "must have at least 2 frequencies")
    bad = ~np.isfinite(f) | (f < 0)
    if bad.any():
        raise FreqscootError("f", float(f[bad][0]), "must be finite and >= 0 [Hz]")
    step = np.diff(f)
    if (step <= 0).any():
        i = int(np.argmax(step <= 0))
        raise FreqscootError("f", float(f[i + 1]),
                             f"must be strictly increasing (follows f[{i}] = {f[i]:g} Hz)")
    return f


def _psd(S, nf: int) -> np.ndarray:
    try:
        S = np.asarray(S, dtype=float)
    except (TypeError, ValueError):
        raise FreqscootError("S", _brief(S),
                             "must be an array of PSD values [(m/s²)²/Hz]") from None
    if S.ndim == 0 or S.shape[-1] != nf:
        raise FreqscootError("S", f"array of shape {S.shape}",
                             f"must have shape (..., {nf}) to match f")
    bad = ~np.isfinite(S) | (S < 0)
    if bad.any():
        raise FreqscootError("S", float(S[bad][0]), "must be finite and >= 0 [(m/s²)²/Hz]")
    return S


def _samples(field: str, x) -> np.ndarray:
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise FreqscootError(field, _brief(x),
                             "must be an array of accelerations [m/s²]") from None
    if x.ndim == 0 or x.shape[-1] == 0:
        raise FreqscootError(field, f"array of shape {x.shape}",
                             "must have at least one sample along the last axis")
    bad = ~np.isfinite(x)
    if bad.any():
        raise FreqscootError(field, float(x[bad][0]), "must be finite [m/s²]")
    return x


def _scalar_if_0d(a):
    return float(a) if np.ndim(a) == 0 else a


def weighted_rms(f, S, name: str):
    """Frequency-weighted r.m.s. acceleration a_w [m/s²] from an acceleration PSD.

    ``a_w = sqrt( ∫ |W(f)|² S(f) df )``

    the frequency-domain (Parseval) form of ISO 2631-1:1997 clause 6.1 Eq. (1),
    evaluated with the trapezoid rule on the given grid. The integral covers exactly
    the grid ``[f[0], f[-1]]``: the band-limiting of ``W`` does the rest, so a grid
    spanning the weighting's band (0.5–80 Hz for Wk/Wd, 8–1000 Hz for Wh, ideally a
    little wider) captures the metric.

    Parameters
    ----------
    f : array_like, shape (nf,)
        Frequencies [Hz], finite, >= 0, strictly increasing, at least 2 points.
    S : array_like, shape (..., nf)
        One-sided acceleration PSD [(m/s²)²/Hz], finite and >= 0. Leading axes are
        a batch (e.g. a parameter sweep) and are kept in the result.
    name : {'Wk', 'Wd', 'Wh'}
        Frequency weighting, see :func:`freqscoot.comfort.weighting`.

    Returns
    -------
    float or numpy.ndarray
        a_w [m/s²]; a float for 1-D ``S``, else an array of shape ``S.shape[:-1]``.

    Raises
    ------
    FreqscootError
        Invalid grid, PSD or weighting name (the message names the field).
    """
    f = _frequency_grid(f)
    S = _psd(S, f.size)
    w2 = np.abs(weighting(name, f)) ** 2
    return _scalar_if_0d(np.sqrt(integrate.trapezoid(w2 * S, f, axis=-1)))


#: Zero-padding of the frequency-domain weighting (:func:`weight_signal`), in
#: time constants of the weighting's slowest pole (:func:`~freqscoot.comfort.weighting.settling_time_constant_s`):
#: the impulse response is down to ``exp(-30) ≈ 1e-13`` of its start there, so the end of the
#: record does not wrap round onto its start (the circular convolution acts as a linear one).
FFT_PAD_TIME_CONSTANTS = 30.0


def _weight_in_frequency_domain(x: np.ndarray, fs: float, name: str) -> np.ndarray:
    """``x`` weighted by the analog weighting's exact complex response at the DFT frequencies
    of the zero-padded record (see :func:`weight_signal`)."""
    n = x.shape[-1]
    pad = math.ceil(FFT_PAD_TIME_CONSTANTS * settling_time_constant_s(name) * fs)
    nfft = sp_fft.next_fast_len(n + pad, real=True)
    spectrum = sp_fft.rfft(x, n=nfft, axis=-1)
    spectrum *= weighting(name, sp_fft.rfftfreq(nfft, 1.0 / fs))
    return sp_fft.irfft(spectrum, n=nfft, axis=-1)[..., :n]


def weight_signal(x, fs: float, name: str) -> np.ndarray:
    """Frequency-weighted acceleration a_w(t) [m/s²] of a sampled signal.

    The analog ISO 2631-1 / ISO 5349-1 weighting applied in the frequency domain: the
    record is zero-padded by ``FFT_PAD_TIME_CONSTANTS`` = 30 time constants of the
    weighting's slowest pole (:func:`~freqscoot.comfort.weighting.settling_time_constant_s`),
    transformed, multiplied by the analog ``W(j2πf)`` (:func:`~freqscoot.comfort.weighting`,
    magnitude *and* phase) at every DFT frequency up to Nyquist, and transformed back. Like a
    causal filter it starts from rest (the padding precedes the record's start in the
    circular transform). Cost: one real FFT pair of ``n + pad`` points per signal (``pad`` =
    3.4 k samples for Wk/Wd at 200 Hz, 2.1 k for Wh at 2 kHz).

    Why not the digital filter :func:`freqscoot.comfort.weighting_filter` (bilinear,
    prewarped; until 2026-12-24 used above ``2 f2``): its magnitude error grows as about
    2.2 (f/fs)² toward the top of the band, 1.4 % at 1 kHz and 26 % at 250 Hz (Wk), 9 % at
    5 kHz and 46 % at 2.6 kHz (Wh), and below ``2 f2`` (:func:`~freqscoot.comfort.weighting.min_filter_rate_hz`:
    200 Hz for Wk/Wd, 2517.85 Hz for Wh) it cannot put the band-limiting low-pass at all,
    although that stage still shapes the response below Nyquist (Wh's, 2nd-order Butterworth
    at 1258.9 Hz, is −1.46 dB at 1 kHz). It stays available for causal, streaming use.

    At the DFT frequencies the response is the analog one to rounding; for a sine between
    them, fitted over the record away from its ends (60 s records; sines 0.5/8 Hz to
    0.999·fs/2; ``benchmarks/bench_weighting_low_rate.py``), the largest magnitude error
    ``abs(|H|/|W| - 1)``:

    =========  =======  ============================  ==========================
    Weighting  fs [Hz]  in band ``|H|/|W| - 1``       up to 0.999·fs/2
    =========  =======  ============================  ==========================
    Wk         100      8.0e-07                       6.1e-03
    Wk         197.8    1.2e-09                       1.6e-04
    Wk         200      9.0e-10                       3.0e-05
    Wd         197.8    3.0e-10                       4.3e-05
    Wh         197.8    5.2e-07                       3.7e-03
    Wh         1000     1.1e-08                       4.8e-05
    Wh         2000     5.8e-10                       2.2e-06
    Wh         2517     8.6e-13                       5.6e-08
    =========  =======  ============================  ==========================

    (phase errors of the same order in rad; the benchmark prints higher rates too). "In
    band": 0.5-80 Hz (Wk/Wd), 8-1000 Hz (Wh), cut at 0.95·fs/2. The error near Nyquist comes
    from the analog phase, which does not return to 0 or π at ±fs/2: the response jumps
    there, and the jump rings through the finite record.

    A band-limited record holds nothing above its Nyquist frequency fs/2, so its
    weighted a_w(t), and the r.m.s., VDV and crest factor made from it, cover the
    weighting's band only up to fs/2: content the sensor could not record
    (Wk/Wd: fs/2 to ~100 Hz and beyond; Wh: fs/2 to ~1.26 kHz and beyond) is omitted,
    so these figures are the standard's metrics of the band below fs/2, not of the
    whole weighted band. How much that leaves out depends on the vibration there,
    which the record cannot tell.

    The first few seconds carry the start-up transient of the 0.4 Hz (Wk/Wd) or 6.3 Hz
    (Wh) high-pass; discard them before computing statistics.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Unweighted acceleration [m/s²], finite; time along the last axis. Not modified.
    fs : float
        Sampling rate [Hz], finite and > 0.
    name : {'Wk', 'Wd', 'Wh'}

    Returns
    -------
    numpy.ndarray
        Weighted acceleration [m/s²], same shape as ``x``.

    Raises
    ------
    FreqscootError
        Unknown ``name``; ``fs`` not finite or not > 0; ``x`` empty or not finite.
    """
    fs = check_positive("fs", fs)
    return _weight_in_frequency_domain(_samples("x", x), fs, name)


def vdv(x_weighted, fs: float):
    """Vibration dose value [m/s^1.75] of a frequency-weighted acceleration.

    ``VDV = ( ∫_0^T a_w(t)⁴ dt )^(1/4) ≈ ( Σ a_w[i]⁴ / fs )^(1/4)``

    ISO 2631-1:1997 clause 6.3.2 (fourth-power vibration dose method). The sum is the
    rectangle rule on the sample grid, consistent with the sample-mean r.m.s.

    Parameters
    ----------
    x_weighted : array_like, shape (..., n)
        Frequency-weighted acceleration a_w(t) [m/s²] (see :func:`weight_signal`),
        time along the last axis.
    fs : float
        Sampling rate [Hz], > 0.

    Returns
    -------
    float or numpy.ndarray
        VDV [m/s^1.75]; a float for 1-D input, else shape ``x_weighted.shape[:-1]``.
    """
    fs = check_positive("fs", fs)
    x = _samples("x_weighted", x_weighted)
    # Normalising by the peak keeps a⁴ clear of under/overflow for any finite input.
    peak = np.max(np.abs(x), axis=-1, keepdims=True)
    unit = np.divide(x, peak, out=np.zeros_like(x), where=peak > 0)
    return _scalar_if_0d(peak[..., 0] * (np.sum(unit ** 4, axis=-1) / fs) ** 0.25)


def crest_factor(x_weighted):
    """Crest factor [-] of a frequency-weighted acceleration.

    ``CF = max |a_w(t)| / sqrt(mean a_w(t)²)``

    ISO 2631-1:1997 clause 6.2.1; the basic (r.m.s.) evaluation method is considered
    sufficient for CF <= 9, above that VDV or MTVV should be reported (clause 6.3).

    Parameters
    ----------
    x_weighted : array_like, shape (..., n)
        Frequency-weighted acceleration [m/s²], time along the last axis.

    Returns
    -------
    float or numpy.ndarray
        Crest factor; a float for 1-D input, else shape ``x_weighted.shape[:-1]``.

    Raises
    ------
    FreqscootError
        If a signal is identically zero (the ratio is undefined).
    """
    x = _samples("x_weighted", x_weighted)
    peak = np.max(np.abs(x), axis=-1, keepdims=True)
    if (peak == 0).any():
        raise FreqscootError("x_weighted", "all-zero signal",
                             "must not be identically zero (crest factor undefined)")
    # The ratio is scale-free; computing it on x/peak keeps x² clear of underflow.
    return _scalar_if_0d(1.0 / np.sqrt(np.mean((x / peak) ** 2, axis=-1)))
