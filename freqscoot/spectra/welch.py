"""Welch estimates of power and cross spectra of sampled signals, with confidence intervals.

Used twice in freqscoot: by the time-domain reference solver, to compare a simulated
record with the model's direct PSD, and by the measured-data diagnosis, to turn an
accelerometer run into a spectrum that can be set beside the model.

Conventions
-----------
* One-sided spectral densities in ``(unit)**2 / Hz`` for real signals; the integral of
  the PSD over ``[0, fs/2]`` is the variance of the (detrended) signal.
* *Resolution* means the bin spacing ``fs / nperseg`` [Hz]. The window's own -3 dB
  bandwidth is wider (1.44 bins for Hann); that is the price of low leakage.
* Signals are 1-D (samples) or 2-D (channels x samples); every estimate works along the
  last axis and all channels are processed in one vectorised call.

References
----------
.. [W67] Welch, P. D. (1967). The use of fast Fourier transform for the estimation of
   power spectra: a method based on time averaging over short, modified periodograms.
   *IEEE Trans. Audio Electroacoust.* 15(2), 70-73.
.. [PW93] Percival, D. B., Walden, A. T. (1993). *Spectral Analysis for Physical
   Applications*, Cambridge University Press, sec. 6.17, eq. (292b).
.. [BP10] Bendat, J. S., Piersol, A. G. (2010). *Random Data: Analysis and Measurement
   Procedures*, 4th ed., Wiley, sec. 8.5.4 (chi-square confidence interval of a PSD
   estimate) and sec. 9.2.3 (bias of the coherence estimate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from scipy import signal, stats

from freqscoot.errors import FreqscootError, check_positive

__all__ = [
    "WelchPSD",
    "segment_length",
    "check_record_length",
    "welch_dof",
    "welch_psd",
    "pooled_welch_psd",
    "cross_spectrum",
    "coherence",
]

# Below about 8 segments (the MATLAB ``pwelch`` default) the chi-square interval spans a
# factor > 2.4 at 95 %: the default segment length keeps at least this many segments.
DEFAULT_MIN_SEGMENTS = 8


@dataclass(frozen=True, eq=False)
class WelchPSD:
    """A Welch PSD estimate with its pointwise chi-square confidence interval.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Bin frequencies ``k * fs / nperseg`` [Hz], from 0 to ``fs/2``.
    psd : ndarray, shape (n_freq,) or (n_channels, n_freq)
        One-sided power spectral density [(unit)**2/Hz]. As in scipy, the bins at 0 Hz
        and ``fs/2`` are not doubled (they have no mirror image), so ``sum(psd) * df``
        is the variance but those two bins read half the one-sided level of a smooth
        spectrum; drop or double them before comparing with a model PSD there.
    lower, upper : ndarray, same shape as ``psd``
        Bounds of the two-sided ``confidence`` interval of the true PSD at each bin
        [(unit)**2/Hz]; see :func:`welch_psd`.
    dof : float
        Equivalent degrees of freedom ``nu`` of the interior bins (:func:`welch_dof`).
        The bins at 0 Hz and, for even ``nperseg``, at ``fs/2`` carry real-valued DFT
        coefficients and use ``nu / 2``.
    nperseg : int
        Segment length [samples].
    n_segments : int
        Number of averaged segments ``K``.
    confidence : float
        Confidence level of ``lower``/``upper`` (e.g. 0.95).
    """

    frequency_hz: np.ndarray
    psd: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    dof: float
    nperseg: int
    n_segments: int
    confidence: float = 0.95

    @property
    def resolution_hz(self) -> float:
        """Bin spacing ``fs / nperseg`` [Hz]."""
        return float(self.frequency_hz[1] - self.frequency_hz[0])


@dataclass(frozen=True)
class _Plan:
    """How a record of ``n_samples`` is cut into windowed segments."""

    nperseg: int
    noverlap: int
    window: np.ndarray
    n_segments: int

    @property
    def step(self) -> int:
        return self.nperseg - self.noverlap


def segment_length(fs: float, resolution_hz: float) -> int:
    """Segment length giving a bin spacing no coarser than ``resolution_hz``.

    Parameters
    ----------
    fs : float
        Sample rate [Hz].
    resolution_hz : float
        Largest acceptable bin spacing ``fs / nperseg`` [Hz]; at most ``fs / 2``.

    Returns
    -------
    int
        ``nperseg`` [samples]: the smallest power of two ``>= fs / resolution_hz``.
        A power of two keeps the FFTs fast and makes the bins of records taken at the
        same rate line up; rounding *up* means the resolution asked is always met (the
        actual spacing is between ``resolution_hz / 2`` and ``resolution_hz``).

    Raises
    ------
    FreqscootError
        If ``fs`` or ``resolution_hz`` is not a positive number, or
        ``resolution_hz > fs / 2`` (a segment needs at least two samples).
    """
    fs = check_positive("fs", fs)
    res = check_positive("resolution_hz", resolution_hz)
    if res > fs / 2:
        raise FreqscootError("resolution_hz", resolution_hz, f"must be <= fs/2 = {fs / 2:g} Hz")
    # The small slack absorbs round-off, so that e.g. fs = 1000, res = 1000/1024 gives
    # 1024 and not 2048 when fs/res evaluates to 1024.0000000000002.
    return 2 ** max(1, math.ceil(math.log2(fs / res) - 1e-9))


def _default_nperseg(n_samples: int) -> int:
    # Largest power of two that still leaves >= DEFAULT_MIN_SEGMENTS half-overlapped
    # segments (n >= (K + 1) * nperseg / 2), floored at 2 so a too-short record reaches
    # the length check below and gets the usual message.
    limit = 2 * n_samples / (DEFAULT_MIN_SEGMENTS + 1)
    return 2 ** max(1, math.floor(math.log2(limit))) if limit >= 2 else 2


def _too_short(n_samples: int, fs: float, nperseg: int, field: str, value: Any) -> FreqscootError:
    finest = fs / 2 ** math.floor(math.log2(n_samples)) if n_samples >= 2 else None
    hint = f"; this record allows resolution_hz >= {finest:.4g} Hz" if finest else ""
    return FreqscootError(
        field,
        value,
        f"record too short for the resolution asked: {n_samples} samples = "
        f"{n_samples / fs:.4g} s at {fs:g} Hz, needs at least {nperseg / fs:.4g} s "
        f"({nperseg} samples){hint}",
    )


def check_record_length(
    n_samples: int,
    fs: float,
    *,
    resolution_hz: float | None = None,
    nperseg: int | None = None,
) -> int:
    """Segment length for a record, or a one-line error if the record is too short.

    Parameters
    ----------
    n_samples : int
        Record length [samples].
    fs : float
        Sample rate [Hz].
    resolution_hz : float, optional
        Requested bin spacing [Hz] (see :func:`segment_length`).
    nperseg : int, optional
        Explicit segment length [samples], instead of ``resolution_hz``. With neither,
        the largest power of two leaving at least 8 half-overlapped segments is used.

    Returns
    -------
    int
        ``nperseg`` [samples], guaranteed ``<= n_samples``.

    Raises
    ------
    FreqscootError
        Naming ``resolution_hz`` (or ``nperseg``), its value and the minimum duration
        needed, if one segment does not fit in the record; or for invalid arguments.
    """
    fs = check_positive("fs", fs)
    if resolution_hz is not None and nperseg is not None:
        raise FreqscootError("nperseg", nperseg, "give either resolution_hz or nperseg, not both")
    if resolution_hz is not None:
        field, value, length = "resolution_hz", resolution_hz, segment_length(fs, resolution_hz)
    elif nperseg is not None:
        if isinstance(nperseg, bool) or not isinstance(nperseg, (int, np.integer)) or nperseg < 2:
            raise FreqscootError("nperseg", nperseg, "must be an integer >= 2 [samples]")
        field, value, length = "nperseg", nperseg, int(nperseg)
    else:
        field, value, length = "x", f"{n_samples} samples", _default_nperseg(n_samples)
    if n_samples < length:
        raise _too_short(n_samples, fs, length, field, value)
    return length


def _plan(
    n_samples: int,
    fs: float,
    resolution_hz: float | None,
    nperseg: int | None,
    window: Any,
    overlap: float,
) -> _Plan:
    length = check_record_length(n_samples, fs, resolution_hz=resolution_hz, nperseg=nperseg)
    ov = float(overlap) if isinstance(overlap, (int, float, np.floating)) else math.nan
    if isinstance(overlap, bool) or not 0 <= ov < 1:
        raise FreqscootError("overlap", overlap, "must be a fraction in [0, 1)")
    noverlap = min(int(round(ov * length)), length - 1)
    if isinstance(window, (str, tuple)):
        try:
            # Periodic (DFT-even) window, as scipy.signal.welch builds it from a name.
            win = signal.get_window(window, length, fftbins=True)
        except (ValueError, TypeError) as exc:
            raise FreqscootError(
                "window", window, f"must be a scipy.signal.get_window name such as 'hann' or an array ({exc})"
            ) from None
    else:
        win = np.asarray(window, dtype=float)
        if win.shape != (length,):
            raise FreqscootError("window", f"array of shape {win.shape}", f"must have shape ({length},) = (nperseg,)")
    if not np.all(np.isfinite(win)) or not np.any(win):
        raise FreqscootError("window", window, "must be finite and not all zero")
    n_segments = (n_samples - noverlap) // (length - noverlap)
    return _Plan(length, noverlap, win, n_segments)


def _overlap_correlation(window: np.ndarray, step: int, n_segments: int) -> np.ndarray:
    """``rho(m) = sum_t w_t w_{t+m*step} / sum_t w_t**2`` for ``m = 1 .. K-1``."""
    n = window.size
    # Autocorrelation via a zero-padded FFT: O(n log n) where direct lag sums would be
    # O(n**2) for long segments.
    spectrum = np.fft.rfft(window, 2 * n)
    acf = np.fft.irfft(np.abs(spectrum) ** 2, 2 * n)[:n] / np.sum(window**2)
    lags = step * np.arange(1, n_segments)
    return np.where(lags < n, acf[np.minimum(lags, n - 1)], 0.0)


def welch_dof(n_segments: int, nperseg: int, *, window: Any = "hann", overlap: float = 0.5) -> float:
    """Equivalent degrees of freedom of a Welch PSD estimate at an interior bin.

    Percival & Walden (1993, eq. 292b), after Welch (1967)::

        nu = 2 K / (1 + 2 * sum_{m=1}^{K-1} (1 - m/K) * rho(m)**2)

    with ``rho(m) = sum_t w_t w_{t+m*S} / sum_t w_t**2`` the correlation of the data
    window with itself shifted by ``m`` segment steps ``S = nperseg - noverlap``. It
    follows from matching the variance of the average of ``K`` correlated periodograms
    of white Gaussian noise to a scaled chi-square; for overlap 0 it is ``2 K``, for a
    periodic Hann window at 50 % overlap ``rho(1) = 1/6`` and ``nu = 36 K**2 /
    (19 K - 1)`` (about ``1.89 K``).

    Parameters
    ----------
    n_segments : int
        Number of averaged segments ``K`` (>= 1).
    nperseg : int
        Segment length [samples].
    window : str, tuple or array_like, optional
        Data window, as for :func:`welch_psd`.
    overlap : float, optional
        Overlap fraction of consecutive segments, in ``[0, 1)``.

    Returns
    -------
    float
        ``nu`` (dimensionless).
    """
    if isinstance(n_segments, bool) or not isinstance(n_segments, (int, np.integer)) or n_segments < 1:
        raise FreqscootError("n_segments", n_segments, "must be an integer >= 1")
    # Plan a record that holds exactly n_segments, so the window/overlap rules are shared.
    probe = _plan(int(nperseg), 1.0, None, nperseg, window, overlap)
    k = int(n_segments)
    rho = _overlap_correlation(probe.window, probe.step, k)
    m = np.arange(1, k)
    return float(2 * k / (1 + 2 * np.sum((1 - m / k) * rho**2)))


def _as_signal(field: str, x: Any) -> np.ndarray:
    arr = np.asarray(x)
    if arr.dtype.kind not in "biuf":
        raise FreqscootError(field, f"array of dtype {arr.dtype}", "must be real numbers")
    arr = arr.astype(float, copy=False)
    if arr.ndim not in (1, 2):
        raise FreqscootError(field, f"array of shape {arr.shape}", "must be 1-D (samples) or 2-D (channels x samples)")
    bad = ~np.isfinite(arr)
    if bad.any():
        where = np.unravel_index(np.argmax(bad), arr.shape)
        label = f"{field}[{where[0]}]" if arr.ndim == 2 else field
        raise FreqscootError(
            label, float(arr[where]), f"all samples must be finite; first NaN/Inf at sample {where[-1]} ({int(bad.sum())} in total)"
        )
    return arr


def _check_detrend(detrend: Any) -> Any:
    if detrend is False or detrend in ("constant", "linear") or callable(detrend):
        return detrend
    raise FreqscootError("detrend", detrend, "must be 'constant', 'linear', False or a callable")


def _pair(x: Any, y: Any, fs: Any) -> tuple[np.ndarray, np.ndarray, float]:
    fs = check_positive("fs", fs)
    xa, ya = _as_signal("x", x), _as_signal("y", y)
    if xa.shape != ya.shape:
        raise FreqscootError("y", f"array of shape {ya.shape}", f"must have the shape of x, {xa.shape}")
    return xa, ya, fs


def welch_psd(
    x: Any,
    fs: float,
    *,
    resolution_hz: float | None = None,
    nperseg: int | None = None,
    window: Any = "hann",
    overlap: float = 0.5,
    confidence: float = 0.95,
    detrend: str | bool | Callable = "constant",
) -> WelchPSD:
    """One-sided Welch PSD with a chi-square confidence interval.

    The record is cut into ``K`` windowed segments of ``nperseg`` samples overlapping by
    ``overlap``; their modified periodograms are averaged (Welch 1967) by
    :func:`scipy.signal.welch`. Trailing samples that do not fill a segment are unused.

    Parameters
    ----------
    x : array_like, shape (n,) or (n_channels, n)
        Samples [unit]; each row of a 2-D array is one channel.
    fs : float
        Sample rate [Hz].
    resolution_hz : float, optional
        Largest acceptable bin spacing [Hz]; ``nperseg = segment_length(fs,
        resolution_hz)``.
    nperseg : int, optional
        Explicit segment length [samples] (instead of ``resolution_hz``). With neither,
        the largest power of two that leaves at least 8 half-overlapped segments.
    window : str, tuple or array_like, optional
        Data window (:func:`scipy.signal.get_window` spec, or ``nperseg`` values).
    overlap : float, optional
        Overlap fraction of consecutive segments, in ``[0, 1)``.
    confidence : float, optional
        Level of the two-sided interval, in ``(0, 1)``.
    detrend : {'constant', 'linear', False} or callable, optional
        Per-segment detrending, as in :func:`scipy.signal.welch`.

    Returns
    -------
    WelchPSD
        ``psd`` [(unit)**2/Hz] and, with ``alpha = 1 - confidence`` and ``nu`` from
        :func:`welch_dof`, the interval of Bendat & Piersol (2010, eq. 8.159)::

            lower = nu * psd / chi2.ppf(1 - alpha/2, nu)
            upper = nu * psd / chi2.ppf(alpha/2, nu)

        It treats ``nu * psd / S_true`` as chi-square with ``nu`` degrees of freedom,
        which is exact in mean and variance for Gaussian data whose spectrum is smooth
        over a window bandwidth, and ignores bias (leakage) -- hence "pointwise".

    Raises
    ------
    FreqscootError
        If ``fs <= 0``, ``x`` holds NaN/Inf or is not 1-D/2-D, the record is shorter
        than one segment ("record too short for the resolution asked", with the minimum
        duration), or an option is out of range.
    """
    # One record is one segment of the pooled estimate: one piece of code for both.
    return pooled_welch_psd([x], fs, resolution_hz=resolution_hz, nperseg=nperseg, window=window, overlap=overlap,
                            confidence=confidence, detrend=detrend)


def _with_interval(freq, psd, nu: float, nperseg: int, n_segments: int, confidence: float) -> WelchPSD:
    """The WelchPSD with its chi-square interval (Bendat & Piersol 2010, eq. 8.159)."""
    nu_f = np.full(freq.shape, nu)
    # DC and Nyquist coefficients are real, so each periodogram there is chi-square with
    # one degree of freedom instead of two.
    nu_f[0] /= 2
    if nperseg % 2 == 0:
        nu_f[-1] /= 2
    alpha = 1.0 - confidence
    lower = nu_f * psd / stats.chi2.ppf(1 - alpha / 2, nu_f)
    upper = nu_f * psd / stats.chi2.ppf(alpha / 2, nu_f)
    return WelchPSD(freq, psd, lower, upper, float(nu), nperseg, n_segments, float(confidence))


def pooled_welch_psd(
    segments,
    fs: float,
    *,
    resolution_hz: float | None = None,
    nperseg: int | None = None,
    window: Any = "hann",
    overlap: float = 0.5,
    confidence: float = 0.95,
    detrend: str | bool | Callable = "constant",
) -> WelchPSD:
    """Welch PSD pooled over gap-free segments of one record.

    Each segment is cut into windows as in :func:`welch_psd`; the modified periodograms
    of all windows of all segments are averaged with equal weight (so segment ``i``
    weighs ``K_i / Σ K``), and no window straddles a gap. Segments of different lengths
    are independent, so the degrees of freedom add: ``ν = Σ_i ν(K_i)`` with ``ν(K)`` of
    :func:`welch_dof` (Percival & Walden 1993, eq. 292b, per segment). Segments shorter
    than one window hold none and are left out (``n_segments`` counts the windows used).

    Parameters
    ----------
    segments : sequence of array_like, each shape (n_i,) or (n_channels, n_i)
        The gap-free pieces [unit], same channels in each.
    fs : float
        Sample rate [Hz].
    resolution_hz, nperseg, window, overlap, confidence, detrend
        As for :func:`welch_psd`; with neither ``resolution_hz`` nor ``nperseg``, the
        default segment length of the longest piece.

    Returns
    -------
    WelchPSD
        As :func:`welch_psd`, ``dof`` the pooled ν, ``n_segments`` the windows averaged.

    Raises
    ------
    FreqscootError
        If no piece holds one window ("record too short", for the longest piece).
    """
    fs = check_positive("fs", fs)
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) or not 0 < confidence < 1:
        raise FreqscootError("confidence", confidence, "must be in (0, 1), e.g. 0.95")
    pieces = [_as_signal("x", x) for x in segments]
    if not pieces:
        raise FreqscootError("segments", 0, "need at least one segment")
    longest = max(p.shape[-1] for p in pieces)
    length = check_record_length(longest, fs, resolution_hz=resolution_hz, nperseg=nperseg)
    total, k_total, nu = None, 0, 0.0
    plan = None
    for p in pieces:
        if p.shape[-1] < length:
            continue
        plan = _plan(p.shape[-1], fs, None, length, window, overlap)
        freq, psd = signal.welch(p, fs, window=plan.window, nperseg=plan.nperseg, noverlap=plan.noverlap,
                                 detrend=_check_detrend(detrend), return_onesided=True, scaling="density", axis=-1)
        total = psd * plan.n_segments if total is None else total + psd * plan.n_segments
        k_total += plan.n_segments
        nu += welch_dof(plan.n_segments, plan.nperseg, window=plan.window, overlap=plan.noverlap / plan.nperseg)
    return _with_interval(freq, total / k_total, nu, plan.nperseg, k_total, confidence)


def _spectral_options(n_samples, fs, resolution_hz, nperseg, window, overlap, detrend) -> dict:
    plan = _plan(n_samples, fs, resolution_hz, nperseg, window, overlap)
    return {
        "fs": fs,
        "window": plan.window,
        "nperseg": plan.nperseg,
        "noverlap": plan.noverlap,
        "detrend": _check_detrend(detrend),
        "axis": -1,
    }


def cross_spectrum(
    x: Any,
    y: Any,
    fs: float,
    *,
    resolution_hz: float | None = None,
    nperseg: int | None = None,
    window: Any = "hann",
    overlap: float = 0.5,
    detrend: str | bool | Callable = "constant",
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch cross-spectral density of ``x`` and ``y``.

    Parameters
    ----------
    x, y : array_like, same shape (n,) or (n_channels, n)
        Samples [unit_x], [unit_y].
    fs : float
        Sample rate [Hz].
    resolution_hz, nperseg, window, overlap, detrend
        As for :func:`welch_psd`.

    Returns
    -------
    frequency_hz : ndarray
        Bin frequencies [Hz].
    csd : ndarray, complex
        ``S_xy`` [unit_x * unit_y / Hz] with scipy's convention ``conj(X) * Y``: for
        ``y`` lagging ``x`` by ``tau`` seconds the phase is ``-2 pi f tau``.
    """
    xa, ya, fs = _pair(x, y, fs)
    opts = _spectral_options(xa.shape[-1], fs, resolution_hz, nperseg, window, overlap, detrend)
    return signal.csd(xa, ya, scaling="density", return_onesided=True, **opts)


def coherence(
    x: Any,
    y: Any,
    fs: float,
    *,
    resolution_hz: float | None = None,
    nperseg: int | None = None,
    window: Any = "hann",
    overlap: float = 0.5,
    detrend: str | bool | Callable = "constant",
) -> tuple[np.ndarray, np.ndarray]:
    """Welch estimate of the magnitude-squared coherence of ``x`` and ``y``.

    Parameters
    ----------
    x, y : array_like, same shape (n,) or (n_channels, n)
        Samples (any units).
    fs : float
        Sample rate [Hz].
    resolution_hz, nperseg, window, overlap, detrend
        As for :func:`welch_psd`.

    Returns
    -------
    frequency_hz : ndarray
        Bin frequencies [Hz].
    msc : ndarray
        ``|S_xy|**2 / (S_xx S_yy)`` in ``[0, 1]`` (dimensionless). The estimate is
        biased upward: for independent signals its mean is about ``2 / nu``, with
        ``nu`` from :func:`welch_dof` (Bendat & Piersol 2010, sec. 9.2.3).
    """
    xa, ya, fs = _pair(x, y, fs)
    opts = _spectral_options(xa.shape[-1], fs, resolution_hz, nperseg, window, overlap, detrend)
    return signal.coherence(xa, ya, **opts)
