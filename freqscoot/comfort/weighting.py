"""Frequency weightings for human exposure to vibration (ISO 2631-1, ISO 5349-1, ISO 8041).

Every weighting is the product of up to four analog stages in the Laplace variable
s [rad/s] (ISO 2631-1:1997 Annex A, ISO 5349-1:2001 Annex A, ISO 8041:2005),
with ω_i = 2π f_i:

* band-limiting high-pass (2 poles, Butterworth) ``H_h = s² / (s² + s ω1/Q1 + ω1²)``
* band-limiting low-pass (2 poles, Butterworth) ``H_l = ω2² / (s² + s ω2/Q2 + ω2²)``
* acceleration-velocity transition
  ``H_t = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²)``
* upward step ``H_s = (s² + s ω5/Q5 + ω5²) / (s² + s ω6/Q6 + ω6²)``
  (unity at high frequency, (f5/f6)² at DC: the normalisation of the ISO 8041 example
  implementation, reproduced e.g. in GOST R 59701.1-2022 Fig. C.1, and the one the
  tabulated Wk factors follow: 0.482 at 1 Hz, 1.054 at 6.3 Hz)

``W(s) = K · H_h · H_l · H_t · H_s``. A stage whose frequencies are infinite is omitted
(Wd and Wh have no upward step).

Parameters
----------
=========  ======  =======  ======  ======  =====  =====  =====  =====  =====  ====
Weighting  f1 Hz   f2 Hz    f3 Hz   f4 Hz   Q4     f5 Hz  Q5     f6 Hz  Q6     K
=========  ======  =======  ======  ======  =====  =====  =====  =====  =====  ====
Wk         0.4     100      12.5    12.5    0.63   2.37   0.91   3.35   0.91   1
Wd         0.4     100      2.0     2.0     0.63   ∞      –      ∞      –      1
Wh         10^0.8  10^3.1   100/2π  100/2π  0.64   ∞      –      ∞      –      1
=========  ======  =======  ======  ======  =====  =====  =====  =====  =====  ====

Q1 = Q2 = 1/√2 for all three. Sources: Wk, Wd from ISO 2631-1:1997 Table A.1; Wh from
ISO 5349-1:2001 Table A.1, which prints f1..f4 rounded to 5 significant figures
(6.310, 1258.9, 15.915, 15.915 Hz) and Q1 = 0.71; the exact values used here are the
ones ISO 8041:2005 gives in its parameter table (whose Note 2 says the ISO 5349-1
values are roundings).
Rounding f1..f4 changes |Wh| by < 0.005 % in 8–1000 Hz; Q1 = 0.71 instead of 1/√2 by
up to 0.36 % (near 8 Hz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy import signal

from ..errors import FreqscootError, check_positive

__all__ = [
    "WeightingParameters",
    "WEIGHTING_PARAMETERS",
    "weighting",
    "weighting_tf",
    "weighting_filter",
    "min_filter_rate_hz",
    "settling_time_constant_s",
]


@dataclass(frozen=True)
class WeightingParameters:
    """Parameter set of one frequency weighting, in the layout of ISO 8041:2005.

    Frequencies in [Hz], quality factors and gain dimensionless. ``math.inf`` for
    ``f3`` removes the a-v transition zero; ``math.inf`` for ``f4`` together with
    ``f3`` removes the whole a-v stage; ``math.inf`` for ``f5`` and ``f6`` removes
    the upward step.
    """

    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float = math.inf
    q5: float = 1.0
    f6: float = math.inf
    q6: float = 1.0
    q1: float = 1.0 / math.sqrt(2.0)
    q2: float = 1.0 / math.sqrt(2.0)
    k: float = 1.0


_NAMES_ALLOWED = "must be one of 'Wk', 'Wd', 'Wh'"

#: Parameter sets by name (read-only). Sources in the module docstring.
WEIGHTING_PARAMETERS = MappingProxyType({
    "Wk": WeightingParameters(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63,
                              f5=2.37, q5=0.91, f6=3.35, q6=0.91),
    "Wd": WeightingParameters(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63),
    "Wh": WeightingParameters(f1=10.0 ** 0.8, f2=10.0 ** 3.1, f3=100.0 / (2.0 * math.pi),
                              f4=100.0 / (2.0 * math.pi), q4=0.64),
})


def _brief(value):
    """``value`` itself if its repr is one short line, else a short description, so
    every FreqscootError message stays a single line."""
    text = repr(value)
    if "\n" not in text and len(text) <= 60:
        return value
    kind = type(value).__name__
    if getattr(value, "shape", None) is not None:
        return f"{kind} of shape {value.shape}"
    if hasattr(value, "__len__"):
        return f"{kind} of length {len(value)}"
    return kind


def _parameters(name) -> WeightingParameters:
    if not isinstance(name, str) or name not in WEIGHTING_PARAMETERS:
        raise FreqscootError("name", _brief(name), _NAMES_ALLOWED)
    return WEIGHTING_PARAMETERS[name]


def _stages(p: WeightingParameters) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Analog stages as ``(num, den, w0)``: polynomial coefficients in s, highest power
    first, and the stage's characteristic angular frequency [rad/s] (used to prewarp
    the bilinear transform). The gain K is folded into the first stage."""
    w1, w2 = 2 * np.pi * p.f1, 2 * np.pi * p.f2
    stages = [
        (np.array([p.k, 0.0, 0.0]), np.array([1.0, w1 / p.q1, w1 ** 2]), w1),
        (np.array([w2 ** 2]), np.array([1.0, w2 / p.q2, w2 ** 2]), w2),
    ]
    if math.isfinite(p.f4):
        w3, w4 = 2 * np.pi * p.f3, 2 * np.pi * p.f4
        # Written in monic-denominator form so that w3 = inf (no zero) drops out cleanly.
        num = np.array([w4 ** 2 / w3, w4 ** 2]) if math.isfinite(p.f3) else np.array([w4 ** 2])
        stages.append((num, np.array([1.0, w4 / p.q4, w4 ** 2]), w4))
    if math.isfinite(p.f5) and math.isfinite(p.f6):
        w5, w6 = 2 * np.pi * p.f5, 2 * np.pi * p.f6
        stages.append((np.array([1.0, w5 / p.q5, w5 ** 2]), np.array([1.0, w6 / p.q6, w6 ** 2]),
                       math.sqrt(w5 * w6)))
    return stages


def _frequencies(f) -> np.ndarray:
    try:
        f = np.asarray(f, dtype=float)
    except (TypeError, ValueError):
        raise FreqscootError("f", _brief(f), "must be real frequencies >= 0 [Hz]") from None
    bad = ~np.isfinite(f) | (f < 0)
    if bad.any():
        raise FreqscootError("f", float(f[bad].flat[0]), "must be finite and >= 0 [Hz]")
    return f


def weighting(name: str, f) -> np.ndarray:
    """Complex frequency weighting ``W(j2πf)`` of ISO 2631-1 / ISO 5349-1 [-].

    ``W(s) = K · H_h(s) · H_l(s) · H_t(s) · H_s(s)`` evaluated at ``s = j2πf``
    (ISO 2631-1:1997 Annex A; ISO 5349-1:2001 Annex A; stages and parameters in the
    module docstring). The weighting multiplies an acceleration spectrum [m/s²] and is
    dimensionless.

    Parameters
    ----------
    name : {'Wk', 'Wd', 'Wh'}
        ``'Wk'`` vertical (z) whole-body, ``'Wd'`` horizontal (x, y) whole-body
        (ISO 2631-1); ``'Wh'`` hand-arm, all axes (ISO 5349-1).
    f : array_like
        Frequencies [Hz], any shape, finite and >= 0.

    Returns
    -------
    numpy.ndarray
        Complex weighting, same shape as ``f``.

    Raises
    ------
    FreqscootError
        Unknown ``name``; negative or non-finite ``f``.
    """
    p = _parameters(name)
    f = _frequencies(f)
    s = 2j * np.pi * f
    w = np.ones_like(s)
    for num, den, _ in _stages(p):
        w *= np.polyval(num, s) / np.polyval(den, s)
    return w


def weighting_tf(name: str):
    """Weighting ``W(s)`` as a :class:`control.TransferFunction` in s [rad/s].

    The product of the band-limiting, a-v transition and upward-step stages
    (ISO 2631-1:1997 Annex A / ISO 5349-1:2001 Annex A), so that
    ``weighting_tf(name)(2j*pi*f) == weighting(name, f)``.

    Parameters
    ----------
    name : {'Wk', 'Wd', 'Wh'}

    Returns
    -------
    control.TransferFunction
    """
    import control  # noqa: PLC0415  (python-control is heavy; only this function needs it)

    num, den = np.array([1.0]), np.array([1.0])
    for n, d, _ in _stages(_parameters(name)):
        num, den = np.polymul(num, n), np.polymul(den, d)
    return control.tf(num, den, name=name)


def min_filter_rate_hz(name: str) -> float:
    """Lowest sampling rate [Hz] (exclusive) of :func:`weighting_filter`: ``2 f2``, twice the
    band-limiting low-pass corner (module docstring: 200 Hz for Wk/Wd, 2517.85 Hz for Wh)."""
    return 2.0 * _parameters(name).f2


def settling_time_constant_s(name: str) -> float:
    """Time constant [s] of the weighting's slowest analog pole, ``1 / min |Re p|``: its
    impulse response decays as ``exp(-t / τ)`` or faster. 0.563 s for Wk/Wd (the 0.4 Hz
    Butterworth high-pass, ``τ = √2 / ω1``), 0.0357 s for Wh (the 6.31 Hz one)."""
    rates = [-np.roots(den).real for _, den, _ in _stages(_parameters(name))]
    return float(1.0 / np.min(np.concatenate(rates)))


def weighting_filter(name: str, fs: float) -> np.ndarray:
    """Digital weighting filter at sampling rate ``fs``, as second-order sections.

    Each analog stage (module docstring) is mapped by the bilinear transform
    ``s = c (z-1)/(z+1)`` with its own prewarping constant
    ``c = ω0 / tan(ω0 / (2 fs))``, ω0 being the stage's corner (ω1, ω2, ω4, and
    √(ω5 ω6) for the upward step), so every corner frequency is exact in the digital
    filter. (Per-stage prewarping beat a single common prewarp frequency, anywhere in
    the band, in the maximum in-band error.) What remains is the bilinear compression
    of the frequency axis towards Nyquist: the relative magnitude error is about
    ``2.2 (f/fs)²``, largest at the top of the band:

    =========  ========  =================  ===========================
    Weighting  band      fs                 max ||H(e^jωT)|/|W| - 1|
    =========  ========  =================  ===========================
    Wk, Wd     0.5–80    1 / 2 / 5 kHz      1.4 % / 0.35 % / 0.06 %
    Wh         8–1000    10 / 20 / 50 kHz   2.2 % / 0.55 % / 0.09 %
    =========  ========  =================  ===========================

    Just above ``2 f2`` the compression is large: 26 % (Wk) and 27 % (Wd) in band at
    250 Hz, 46 % (Wh) at 2.6 kHz (``benchmarks/bench_weighting_low_rate.py``).

    The band-limiting low-pass must lie below Nyquist, hence ``fs > 2 f2``
    (200 Hz for Wk/Wd, 2518 Hz for Wh; :func:`min_filter_rate_hz`).
    :func:`freqscoot.comfort.weight_signal` does not use this filter (since 2026-12-24): it
    applies the analog weighting in the frequency domain at any rate, to rounding in band;
    the filter is for causal, streaming use.
    The digital filter is causal and starts from rest: discard the first few seconds
    of output (the 0.4 Hz high-pass of Wk/Wd settles within ~5 s) before computing
    statistics.

    Parameters
    ----------
    name : {'Wk', 'Wd', 'Wh'}
    fs : float
        Sampling rate [Hz].

    Returns
    -------
    numpy.ndarray
        SOS array of shape (n_sections, 6) for :func:`scipy.signal.sosfilt`.

    Raises
    ------
    FreqscootError
        Unknown ``name``; ``fs`` not finite, not > 0, or not above ``2 f2``.
    """
    p = _parameters(name)
    fs = check_positive("fs", fs)
    if fs <= min_filter_rate_hz(name):
        raise FreqscootError("fs", fs, f"must be > 2·f2 = {min_filter_rate_hz(name):.6g} Hz for {name!r} "
                             "(its band-limiting low-pass must lie below Nyquist; weight_signal weights "
                             "records of any rate in the frequency domain)")
    zs, ps, gain = [], [], 1.0
    for num, den, w0 in _stages(p):
        z, pl, k = signal.tf2zpk(num, den)
        c = w0 / math.tan(w0 / (2.0 * fs))
        zd, pd, kd = signal.bilinear_zpk(z, pl, k, fs=c / 2.0)
        zs.append(zd)
        ps.append(pd)
        gain *= kd
    return signal.zpk2sos(np.concatenate(zs), np.concatenate(ps), gain)
