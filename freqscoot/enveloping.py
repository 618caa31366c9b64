"""Tire enveloping: the road a tire feels is the profile averaged over its contact patch.

A single-contact-point tire (paper Section 3.1) follows the road at one point, which the
paper calls a good approximation "for wavelengths greater than the contact patch length"
(Section 2). Shorter wavelengths are *enveloped*: the tire bridges them. The paper's
simulation cut the road at λ_min = 0.1 m instead, a numerical limit it names as the cause
of its deviation above 60 Hz (Section 4). This module gives the physical filter.

Model: the effective road under a wheel is the profile averaged over the contact length L
with the contact pressure as weight p(s) (∫p ds = 1),

    u_eff(x) = ∫_{−L/2}^{L/2} p(s)·y(x + s) ds,

a linear, zero-phase filter whose real amplitude gain on a harmonic of spatial frequency
n [cycles/m] is the Fourier transform of p; the displacement PSD under the wheel is
``|A(n)|²·G_d(n)``. Tire enveloping as such a low-pass filter in spatial frequency is
Beres (1987), *Linear models of tyre enveloping properties*, Int. J. Vehicle Design 8(4-6),
485-503; a moving average of the profile stands for the tire footprint in the International
Roughness Index too (Sayers, Gillespie & Queiroz 1986, World Bank Technical Paper 45: 250 mm
for a car tire). Two pressure distributions (``enveloping_pressure``):

* ``"parabolic"`` (default): ``p ∝ 1 − (2s/L)²``, the vertical pressure distribution of
  Pacejka's brush model (Pacejka 2012, *Tire and Vehicle Dynamics*, 3rd ed., ch. 3), zero at
  the leading and trailing edges as a pneumatic tire's is;
  ``A(n) = 3·(sin z − z·cos z)/z³``, z = π n L; first zero at n·L = 1.43, |A|² falls as
  n⁻⁴ with side lobes below −21 dB.
* ``"uniform"``: the rectangular patch, ``A(n) = sinc(n L) = sin(πnL)/(πnL)``; first zero at
  n·L = 1, |A|² falls only as n⁻² with side lobes of −13 dB, which the 50 Hz rear-wheel
  resonance amplifies. Its main lobe is narrower than the parabolic one (it passes less
  for n·L < 1.4, more beyond); it is the closed form the tests check the time-domain patch
  average against.

Contact length from the static deflection δ and the unloaded radius R: the chord the road
plane cuts from the undeformed circle, ``L = 2·sqrt(2·R·δ − δ²)`` (≈ 2·sqrt(2Rδ) for δ ≪ R).
For the paper's 8.5-inch tire (R = 0.108 m) at 2.5 bar: L ≈ 66 mm front, 79 mm rear.

ISO 8608 puts no short-wavelength limit on the model spectrum of paper Eq. 2 (its classes are
G_d(n0) and w): under ``short_wavelength = "enveloping"`` ``lambda_min_m`` is only the
numerical limit of the synthesis (keep it well below L; the shipped design case uses 0.02 m), and the answer does
not depend on it (``tests/test_enveloping.py``). Under ``"cutoff"`` (the paper cases) the
road is the unfiltered spectrum cut at λ_min, as in the paper's simulation environment.
"""

from __future__ import annotations

import numpy as np

from .errors import FreqscootError

#: Short-wavelength models of a configuration's ``short_wavelength`` key.
MODELS = ("enveloping", "cutoff")
#: Model of a configuration that does not name one (new design cases).
DEFAULT_MODEL = "enveloping"
#: Contact pressure distributions (``enveloping_pressure``); the first is the default.
PRESSURES = ("parabolic", "uniform")


def model_of(par) -> str:
    """The short-wavelength model of a configuration or flat parameter mapping."""
    m = par.get("short_wavelength", DEFAULT_MODEL) if hasattr(par, "get") else DEFAULT_MODEL
    if m not in MODELS:
        raise FreqscootError("short_wavelength", m, "must be 'enveloping' or 'cutoff'")
    return m


def contact_length(radius_m, deflection_m):
    """Contact length of a tire at radial deflection δ, ``L = 2·sqrt(2Rδ − δ²)`` [m].

    Parameters
    ----------
    radius_m : float or array_like
        Unloaded tire radius R [m].
    deflection_m : float or array_like
        Static radial deflection δ [m], 0 <= δ <= R.
    """
    R = np.asarray(radius_m, dtype=float)
    d = np.clip(np.asarray(deflection_m, dtype=float), 0.0, R)
    return 2.0 * np.sqrt(2.0 * R * d - d * d)


def patch_gain(n, length_m, pressure: str = "parabolic", dtype=np.float64):
    """Amplitude gain of the pressure-weighted contact-patch average on a harmonic [-].

    ``"uniform"``: ``sinc(n·L)``; ``"parabolic"``: ``3·(sin z − z·cos z)/z³`` with z = π·n·L
    (its Taylor series ``1 − z²/10 + z⁴/280 − …`` for z < 0.5). Real and signed (the average over a window
    centred on x has zero phase; side lobes invert). ``|gain|²`` filters a PSD.

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m].
    length_m : float or array_like
        Contact length L [m]; broadcasts against ``n``. L = 0 is the point contact (gain 1).
    pressure : {"parabolic", "uniform"}
        Contact pressure distribution along the patch.
    dtype : numpy dtype
        Arithmetic precision (``np.float32`` for batched sweeps: gains to ~1e-7).
    """
    x = np.abs(np.asarray(n, dtype=dtype) * np.asarray(length_m, dtype=dtype))   # the gain is even in n·L
    if pressure == "uniform":
        return np.sinc(x)
    if pressure != "parabolic":
        raise FreqscootError("enveloping_pressure", pressure, f"must be one of {', '.join(PRESSURES)}")
    z = np.atleast_1d(np.asarray(np.pi * x, dtype=x.dtype))
    small = z < 0.5               # below, the series: no cancellation in sin z − z·cos z
    z2 = z * z
    big = np.cos(z)
    big *= z
    np.subtract(np.sin(z), big, out=big)
    big *= 3.0
    np.divide(big, z2 * z, out=big, where=~small)
    # 3·Σ (−1)^k (2k+2)/(2k+3)! z^{2k}, truncated after z⁸ (next term < 1e-11 at z = 0.5).
    series = 1.0 - z2 * (1 / 10 - z2 * (1 / 280 - z2 * (1 / 15120 - z2 / 1330560)))
    return np.where(small, series, big).astype(x.dtype, copy=False).reshape(x.shape)


def first_zero_n(length_m, pressure: str = "parabolic"):
    """Spatial frequency [cycles/m] of the first zero of :func:`patch_gain`: ``1/L`` for a
    uniform patch, ``4.4934/(π·L)`` for a parabolic one (the first root of tan z = z)."""
    L = np.asarray(length_m, dtype=float)
    if pressure == "uniform":
        return 1.0 / L
    if pressure != "parabolic":
        raise FreqscootError("enveloping_pressure", pressure, f"must be one of {', '.join(PRESSURES)}")
    return 4.493409457909064 / (np.pi * L)


def pressure_weights(s, pressure: str = "parabolic"):
    """Contact pressure at positions ``s`` across the patch, in units of L (|s| <= ½), relative [-]."""
    s = np.asarray(s, dtype=float)
    if pressure == "uniform":
        return np.ones_like(s)
    if pressure != "parabolic":
        raise FreqscootError("enveloping_pressure", pressure, f"must be one of {', '.join(PRESSURES)}")
    return np.clip(1.0 - (2.0 * s) ** 2, 0.0, None)


def pressure_of(par) -> str:
    """The contact pressure distribution of a configuration (default ``"parabolic"``)."""
    p = par.get("enveloping_pressure", PRESSURES[0]) if hasattr(par, "get") else PRESSURES[0]
    if p not in PRESSURES:
        raise FreqscootError("enveloping_pressure", p, f"must be one of {', '.join(PRESSURES)}")
    return p


def wheel_lengths(par, static) -> tuple[np.ndarray, np.ndarray]:
    """Front and rear contact lengths [m] of a (batch of) configuration(s).

    From the static deflections of ``static`` (:class:`freqscoot.model.assembly.StaticState`)
    and ``wheel_diameter_m``, unless ``enveloping_length_m`` gives one length for both;
    ``enveloping_scale`` [-] (default 1) multiplies either (the sensitivity to the length).
    """
    scale = np.asarray(par.get("enveloping_scale", 1.0), dtype=float)
    if "enveloping_length_m" in par:
        L = np.asarray(par["enveloping_length_m"], dtype=float)
        return L * scale, L * scale
    R = 0.5 * np.asarray(par["wheel_diameter_m"], dtype=float)
    return (contact_length(R, static.deflection_front_m) * scale,
            contact_length(R, static.deflection_rear_m) * scale)


def wheel_gains(par, static, f, speed_m_s, dtype=np.float64):
    """Per-wheel amplitude gains on a temporal grid, or None under ``"cutoff"``.

    Returns ``(A_front, A_rear)``, each (…, nf) [-], with n = f/v, in ``dtype``.
    """
    if model_of(par) != "enveloping":
        return None
    n = np.asarray(f, dtype=float) / np.asarray(speed_m_s, dtype=float)[..., None]
    Lf, Lr = wheel_lengths(par, static)
    pr = pressure_of(par)
    return (patch_gain(n, np.asarray(Lf)[..., None], pr, dtype),
            patch_gain(n, np.asarray(Lr)[..., None], pr, dtype))
