"""Road irregularity after ISO 8608:2016 (paper Section 2, Eqs. 1-4).

Units: distance [m], spatial frequency n [cycles/m], displacement PSD G_d [m³]
(i.e. m²/(cycles/m)), temporal frequency f [Hz], temporal PSD [m²/Hz].

Assumptions
-----------
============================  =====================================================
Quantity                      Value and source
============================  =====================================================
reference frequency n0        0.1 cycles/m, ISO 8608:2016 clause 5.3
class A geometric mean        16e-6 m³ at n0, ISO 8608:2016 Table C.1
class step                    x4 in G_d(n0) per class (A ... H), ISO 8608 Table C.1
waviness w                    2 (ISO 8608 simplified profile); configurable
============================  =====================================================
"""

from __future__ import annotations

import numpy as np

from .errors import FreqscootError, check_positive

#: Reference spatial frequency n0 [cycles/m], ISO 8608:2016.
N0 = 0.1
#: Road classes, A (best) ... H (worst).
ROAD_CLASSES = "ABCDEFGH"
#: Geometric-mean G_d(n0) of class A [m³], ISO 8608:2016 Table C.1.
GD_N0_CLASS_A = 16e-6


def class_gd_n0(road_class: str) -> float:
    """Geometric-mean displacement PSD ``G_d(n0)`` of an ISO 8608 class [m³].

    ``G_d(n0) = 16e-6 · 4**k`` for class index k = 0 (A) ... 7 (H), ISO 8608 Table C.1.
    """
    if not isinstance(road_class, str) or road_class.upper() not in ROAD_CLASSES or len(road_class) != 1:
        raise FreqscootError("road_class", road_class, "must be one of A, B, C, D, E, F, G, H")
    return GD_N0_CLASS_A * 4.0 ** ROAD_CLASSES.index(road_class.upper())


def classify(gd_n0: float) -> str:
    """ISO 8608 class whose band contains ``gd_n0`` [m³].

    Class boundaries are the geometric means between neighbouring classes (factor 2
    either side of each class's geometric mean, ISO 8608 Table C.1). Values below A's
    lower limit classify as A, above H's upper limit as H.
    """
    gd = check_positive("gd_n0", gd_n0)
    k = int(np.clip(np.round(np.log(gd / GD_N0_CLASS_A) / np.log(4.0)), 0, 7))
    return ROAD_CLASSES[k]


#: Class steps (factors of 4 in G_d(n0)) below class A's geometric mean beyond which a level is
#: "smoother than roads are classified" (:func:`below_classes_note`): two, i.e. below 1e-6 m³, a
#: class step under the lower edge that class A would have if it were bounded like the others
#: (ISO 8608 Table C.1 gives A no lower limit). Convention, not a standard's figure; no one of the
#: 565 diagnosed public phone rides (docs/real-rides.md) lies below it (lowest 2.2e-6 m³), every
#: parked session of the second scooter does (4.5e-9 to 4.1e-7 m³, docs/second-scooter.md).
BELOW_CLASSES_STEPS = 2.0


def below_classes_note(gd_n0: float) -> str | None:
    """A sentence when ``gd_n0`` [m³] lies more than :data:`BELOW_CLASSES_STEPS` class steps below
    class A's geometric mean, else None: the road is class A by ISO 8608 (which gives A no lower
    limit), but a level that low says the record holds little road input."""
    steps = float(np.log(GD_N0_CLASS_A / check_positive("gd_n0", gd_n0)) / np.log(4.0))
    if steps <= BELOW_CLASSES_STEPS:
        return None
    return (f"the road level {gd_n0:.2g} m³ lies {steps:.1f} class steps (factors of 4) below class A's "
            f"geometric mean of {GD_N0_CLASS_A:.2g} m³: class A by ISO 8608, which gives A no lower limit, but "
            f"smoother than roads are classified; the record holds little road input (a parked or carried "
            f"scooter, a floor, a test rig), or the speed in the sidecar is far from the ride's")


def class_level(gd_n0: float, waviness: float, n_band) -> float:
    """The ``G_d(n0)`` [m³] an ISO 8608 class is read from: the w = 2 line through the fitted road.

    ISO 8608:2016 Annex C defines the classes on the simplified spectrum with w = 2. A fitted
    road with another waviness ``w`` is brought to w = 2 at the geometric centre ``n_c`` of the
    spatial band [cycles/m] the data cover, ``n_c = sqrt(n_lo·n_hi)``:
    ``G_2(n0) = G_d(n0)·(n_c/n0)**(2 − w)``. Extrapolating a ``w ≠ 2`` fit from the band to
    ``n0`` = 0.1 cycles/m instead moves the class by the fit's slope error over a decade or
    more (a bench run with w = 3 fitted over 1.5-9 cycles/m read class D for a class-B road).

    Parameters
    ----------
    gd_n0 : float
        Fitted ``G_d(n0)`` [m³] with waviness ``waviness``.
    waviness : float
        Fitted exponent w [-] (paper Eq. 2).
    n_band : (float, float)
        Spatial band of the data [cycles/m]: the frequency band over the speed, ``f/v``.
    """
    n_lo, n_hi = (check_positive("n_band", float(n)) for n in n_band)
    n_c = float(np.sqrt(n_lo * n_hi))
    return float(gd_n0) * (n_c / N0) ** (2.0 - float(waviness))


def displacement_psd(n, gd_n0: float, waviness: float = 2.0):
    """One-sided spatial displacement PSD ``G_d(n)`` [m³], paper Eq. 2.

    ``G_d(n) = G_d(n0) · (n / n0)**(-w)``

    Parameters
    ----------
    n : array_like
        Spatial frequency [cycles/m], > 0.
    gd_n0 : float
        ``G_d(n0)`` [m³].
    waviness : float
        Exponent w [-].
    """
    n = np.asarray(n, dtype=float)
    return gd_n0 * (n / N0) ** (-waviness)


def temporal_psd(f, speed_m_s, gd_n0: float, waviness: float = 2.0,
                 lambda_min_m: float | None = None, lambda_max_m: float | None = None):
    """One-sided displacement PSD seen by a wheel at speed v, ``G(f) = G_d(f/v)/v`` [m²/Hz].

    Outside the synthesised wavelength band ``[lambda_min_m, lambda_max_m]`` the road has
    no content, so the PSD is zero there: this is the road-input cut-off at ``v/λ_min``
    that the paper uses to explain its deviation above 60 Hz (Section 4).

    Parameters
    ----------
    f : array_like
        Temporal frequency [Hz], > 0.
    speed_m_s : float or array_like
        Forward speed v [m/s]; broadcasts against ``f``.
    gd_n0, waviness
        See :func:`displacement_psd`.
    lambda_min_m, lambda_max_m : float, optional
        Shortest / longest wavelength in the road [m]; ``None`` = no limit.
    """
    f = np.asarray(f, dtype=float)
    v = np.asarray(speed_m_s, dtype=float)
    n = f / v
    g = displacement_psd(n, gd_n0, waviness) / v
    if lambda_min_m is not None:
        g = np.where(n <= 1.0 / lambda_min_m, g, 0.0)
    if lambda_max_m is not None:
        g = np.where(n >= 1.0 / lambda_max_m, g, 0.0)
    return g


def validate_band(lambda_min_m: float, lambda_max_m: float) -> None:
    """Raise unless ``0 < lambda_min_m < lambda_max_m`` [m]."""
    lo = check_positive("lambda_min_m", lambda_min_m)
    hi = check_positive("lambda_max_m", lambda_max_m)
    if lo >= hi:
        raise FreqscootError("lambda_min_m", lambda_min_m, f"must be < lambda_max_m = {hi:g} m")


def spatial_grid(lambda_min_m: float, lambda_max_m: float, length_m: float):
    """Spatial frequencies of the harmonic superposition [cycles/m].

    Uses ``Δn = 1/L`` (the profile of length L is then exactly periodic, which is what
    makes the FFT form identical to the direct sum), keeping the harmonics whose
    wavelength lies inside ``[lambda_min_m, lambda_max_m]``.

    Returns
    -------
    n : ndarray
        Spatial frequencies k/L [cycles/m].
    dn : float
        Spacing 1/L [cycles/m].
    """
    validate_band(lambda_min_m, lambda_max_m)
    length_m = check_positive("length_m", length_m)
    dn = 1.0 / length_m
    k_lo = int(np.ceil(1.0 / (lambda_max_m * dn) - 1e-9))
    k_hi = int(np.floor(1.0 / (lambda_min_m * dn) + 1e-9))
    k = np.arange(max(k_lo, 1), k_hi + 1)
    if k.size == 0:
        raise FreqscootError("length_m", length_m,
                             f"must be >= lambda_max_m = {lambda_max_m:g} m so the band holds a harmonic")
    return k * dn, dn


def harmonic_amplitudes(n, dn: float, gd_n0: float, waviness: float = 2.0):
    """Harmonic amplitudes ``S_d(n) = sqrt(2·Δn·G_d(n))`` [m], paper Eq. 3."""
    return np.sqrt(2.0 * dn * displacement_psd(n, gd_n0, waviness))


def random_phases(n_harmonics: int, rng: np.random.Generator):
    """Uniform random phases on [0, 2π) [rad] for the harmonics (paper Eq. 4)."""
    return rng.uniform(0.0, 2.0 * np.pi, size=n_harmonics)


def profile_direct(x, n, amplitudes, phases):
    """Road profile by direct harmonic superposition, paper Eq. 4 [m].

    ``y(x) = Σ_n S_d(n) · cos(2π n x + φ(n))``

    Cost O(len(x)·len(n)); use :func:`profile_fft` for long profiles. The sum is done
    in blocks of x so memory stays bounded.
    """
    x = np.asarray(x, dtype=float)
    y = np.empty_like(x)
    block = max(1, 2_000_000 // max(len(n), 1))
    flat, out = x.ravel(), y.ravel()
    for i in range(0, flat.size, block):
        xs = flat[i:i + block, None]
        out[i:i + block] = (amplitudes * np.cos(2.0 * np.pi * n * xs + phases)).sum(axis=1)
    return y


def profile_fft(dx: float, n_points: int, n, amplitudes, phases, dn: float):
    """The same profile as :func:`profile_direct` on ``x = k·dx``, by inverse FFT [m].

    Requires the harmonics to lie on the grid ``n = k·dn`` with ``dn = 1/(n_points·dx)``
    (what :func:`spatial_grid` produces for ``length_m = n_points·dx``), so that each
    harmonic falls on an FFT bin: then ``Re(Σ A e^{jφ} e^{j2πnx})`` is exactly the
    inverse real FFT of the half-spectrum ``A·e^{jφ}·N/2``.
    """
    idx = np.rint(np.asarray(n) / dn).astype(int)
    if not np.allclose(idx * dn, n, rtol=0, atol=1e-9 * dn) or abs(dn * n_points * dx - 1) > 1e-9:
        raise FreqscootError("dn", dn, f"must equal 1/(n_points·dx) = {1 / (n_points * dx):g} cycles/m")
    if idx.max() > n_points // 2:
        raise FreqscootError("dx", dx, f"must be <= lambda_min/2 = {0.5 / np.max(n):g} m (Nyquist)")
    spec = np.zeros(n_points // 2 + 1, dtype=complex)
    spec[idx] = amplitudes * np.exp(1j * phases) * (n_points / 2.0)
    if n_points % 2 == 0 and idx.max() == n_points // 2:
        spec[-1] *= 2.0  # the Nyquist bin is real-only in irfft: undo its halving
    return np.fft.irfft(spec, n=n_points)


def synthesize_profile(length_m: float, dx: float, gd_n0: float, *, waviness: float = 2.0,
                       lambda_min_m: float = 0.1, lambda_max_m: float = 100.0,
                       rng: np.random.Generator, method: str = "fft"):
    """Random ISO 8608 road profile of length ``length_m`` sampled every ``dx`` [m].

    Harmonic superposition with random phases, paper Eqs. 3-4, over the wavelength band
    ``[lambda_min_m, lambda_max_m]``. ``method="fft"`` and ``method="direct"`` give the
    same profile for the same ``rng`` state.

    Returns
    -------
    x : ndarray
        Positions [m].
    y : ndarray
        Elevation [m].
    """
    dx = check_positive("dx", dx)
    n_points = int(round(check_positive("length_m", length_m) / dx))
    n, dn = spatial_grid(lambda_min_m, lambda_max_m, n_points * dx)
    amps = harmonic_amplitudes(n, dn, gd_n0, waviness)
    phases = random_phases(n.size, rng)
    x = np.arange(n_points) * dx
    if method == "fft":
        return x, profile_fft(dx, n_points, n, amps, phases, dn)
    if method == "direct":
        return x, profile_direct(x, n, amps, phases)
    raise FreqscootError("method", method, "must be 'fft' or 'direct'")


def estimate_gd_n0(x, y, *, waviness: float = 2.0, band=(0.05, 2.0)):
    """Estimate ``G_d(n0)`` [m³] and the ISO class of a measured profile.

    Welch spatial PSD of the profile, then the least-squares fit in log of
    ``G_d(n) = G_d(n0)(n/n0)^(-w)`` with w fixed, over the spatial band ``band``
    [cycles/m] (ISO 8608 Annex C classifies with the fixed-exponent fit).

    Returns
    -------
    gd_n0 : float
        [m³].
    road_class : str
    """
    from scipy.signal import welch

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    dx = float(np.mean(np.diff(x)))
    nperseg = min(y.size, int(2 ** np.ceil(np.log2(4.0 / (band[0] * dx)))))
    n, g = welch(y, fs=1.0 / dx, nperseg=nperseg)
    sel = (n >= band[0]) & (n <= band[1]) & (g > 0)
    if sel.sum() < 3:
        raise FreqscootError("band", band, "must contain at least 3 Welch bins of the profile")
    log_gd = np.mean(np.log(g[sel]) + waviness * np.log(n[sel] / N0))
    gd = float(np.exp(log_gd))
    return gd, classify(gd)
