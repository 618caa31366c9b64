"""The extended model the diagnosis fits: base model × road × added modes + lines + noise.

At channel c and frequency f [Hz] the model acceleration PSD [(m/s²)²/Hz] is

    S_c(f) = |h_c(f; θ)|² · G(f) · Π_m |F_m,c(f)|²  +  Σ_k P_c,k · κ(f − k·f_w)  +  N_c

* ``|h_c|²`` — the vehicle–rider model's response to the road under the front wheel
  (front + delayed rear, :func:`freqscoot.psd` with a unit road), at the configuration θ
  (speed, tire stiffness and damping; calibrated by ``speed_mismatch``,
  ``stiffness_mismatch``, ``damping_mismatch``).
* ``G(f) = G_d(n0)·(n/n0)^(−w)/v · E(n)`` with ``n = f/v`` [cycles/m] inside
  ``[1/λ_max, 1/λ_min]`` and zero outside (paper Eq. 2; ISO 8608). ``G_d(n0)`` [m³] is
  always fitted; ``w`` (``road_waviness``) and ``λ_min`` (``road_cutoff``) on evidence.
  ``road_cutoff`` may also give the road a finite roll-off about ``1/λ_min`` instead of the
  paper's hard cut: a smoothly broken power law, ``G_d(n) · (1 + (n λ_min)²)^(−Δw/2)``
  (:func:`rolloff_factor`; ``Δw = ∞`` is the hard cut).
  ``road_waviness`` may also break the exponent at long wavelengths: the road steeper by
  ``Δw_L`` below a break ``n_b`` [cycles/m], ``G_d(n) · (1 + (n_b/n)²)^(Δw_L/2)``
  (:func:`longwave_factor`; ``n_b = 0`` is no break, the default).
  ``E(n) = exp(−(2π n a)²)`` is the contact-patch (``tire_enveloping``) filter on the
  road PSD: a Gaussian contact pressure distribution of standard deviation ``a`` [m]
  averages the profile as a Gaussian kernel, whose power transfer is this. A smooth
  (Gaussian) kernel is used rather than a rectangular patch, ``sinc²(π n L)``, because a
  real contact pressure falls to zero at the patch edges, so real tires show no spectral
  zeros at n = k/L.
* ``F_m,c = 1 + p_c·r²/(1 − r² + 2jζr)``, ``r = f/f_n`` — an added modal DOF
  (``unmodelled_mode``): the sensor at channel c rides, with participation ``p_c`` [-],
  on a base-excited single-DOF oscillator of natural frequency ``f_n`` [Hz] and damping
  ratio ``ζ`` [-] (``p = 1``: the sensor is on the modal mass; ``p = 0``: unaffected).
  ``1 + p(T − 1)`` with T the base-excitation transmissibility.
* ``κ`` — a deterministic line of variance ``P_c,k`` [(m/s²)²] at ``k·f_w``, with
  ``f_w = v/(π D)`` the wheel rotation frequency [Hz] (``periodic_excitation``), as the
  Welch estimator sees it: the Hann window's spectral kernel (:func:`line_kernel`).
* ``N_c`` — a white sensor-noise floor [(m/s²)²/Hz] (``sensor_noise``).
* ``L_c = P_c / (1 + (f/f_c)⁴)`` [(m/s²)²/Hz] — band-limited low-frequency content with a
  fourth-order roll-off above ``f_c`` [Hz]: the rider's own motion (``rider_input``) or
  gravity leaking into a rotating sensor's projected vertical (``orientation_leak``).

The broadband part is evaluated on a fine grid (quarter-bin cells from 0 Hz to 32 bins
above the band) and convolved with the Welch estimator's full Hann kernel, main lobe and
side lobes (:func:`welch_kernel_matrix`), before it is compared with a Welch spectrum: a
sharp resonance or the road cut-off is seen through the window, like the data, and above
a hard cut-off the model predicts the estimator's own side-lobe leakage instead of zero.
The road's band edges are placed exactly, not at the nearest grid point: the cell holding
an edge gets the fraction of its width that lies inside the band.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class AddedMode:
    """An added modal DOF: ``frequency_hz`` [Hz], ``damping_ratio`` [-], participation per channel [-]."""

    frequency_hz: float
    damping_ratio: float
    participation: dict  #: channel -> p [-]


@dataclass(frozen=True)
class Lines:
    """Deterministic lines at ``orders · fundamental_hz`` with variance ``power[channel][k]`` [(m/s²)²]."""

    fundamental_hz: float
    orders: tuple
    power: dict  #: channel -> ndarray (len(orders),), 0 where a line is not included


@dataclass(frozen=True)
class ModelState:
    """Everything the extended model depends on (see the module docstring).

    ``config`` carries the mechanical parameters and the speed; ``log_gd`` is
    ``ln(G_d(n0) / m³)``; ``envelope_m`` the Gaussian contact-patch length scale a [m]
    (0 = no filter); ``noise`` maps channel -> floor [(m/s²)²/Hz].
    """

    config: object
    log_gd: float
    waviness: float
    lambda_min_m: float
    envelope_m: float = 0.0
    modes: tuple = ()
    lines: Lines | None = None
    noise: dict = field(default_factory=dict)
    #: channel -> (P [(m/s²)²/Hz], f_c [Hz]): low-frequency content the road does not make
    #: (``rider_input``, ``orientation_leak``), ``P / (1 + (f/f_c)⁴)``.
    low: dict = field(default_factory=dict)
    #: Δw [-], the road's extra exponent well beyond ``1/λ_min`` (:func:`rolloff_factor`);
    #: ``inf`` is the paper's hard cut at λ_min (Section 4).
    cutoff_slope: float = float("inf")
    #: n_b [cycles/m], the road's long-wavelength break (:func:`longwave_factor`); 0: no break
    #: (the paper's single exponent, Eq. 2).
    longwave_break_n: float = 0.0
    #: Δw_L [-], the road's extra exponent well below ``longwave_break_n``.
    longwave_slope: float = 0.0
    #: ρ [-], the coherence of the front and rear wheels' inputs as the model sees them
    #: (:func:`wheelbase_mixture`): 1 is the exact wheelbase delay of paper Eq. 3.
    wheelbase_coherence: float = 1.0

    def with_(self, **kw) -> "ModelState":
        return replace(self, **kw)

    @property
    def speed_m_s(self) -> float:
        return float(self.config["speed_kmh"]) / 3.6

    @property
    def gd_n0(self) -> float:
        return float(np.exp(self.log_gd))

    @property
    def has_longwave_break(self) -> bool:
        """Whether the road has a long-wavelength break (:func:`longwave_factor` is not 1)."""
        return self.longwave_break_n > 0 and self.longwave_slope != 0

    @property
    def hard_cutoff_hz(self) -> float | None:
        """``v/λ_min`` [Hz] where the road ends in the paper's hard cut (Section 4), else None
        (a roll-off of finite Δw continues beyond it)."""
        return self.speed_m_s / self.lambda_min_m if np.isinf(self.cutoff_slope) else None


def wheelbase_mixture(coherent, anticoherent, rho: float):
    """``|H_f + H_r·e^{−jωτ}|²`` averaged over a front-rear phase uncertainty [same unit as the inputs].

    ``coherent`` is ``|H_f + H_r·e^{−jωτ}|²`` (paper Eq. 3's delayed sum), ``anticoherent``
    ``|H_f − H_r·e^{−jωτ}|²``. With the rear input's phase off by a Gaussian φ of standard
    deviation σ_φ [rad], ``E|H_f + H_r·e^{−j(ωτ+φ)}|² = |H_f|² + |H_r|² + 2·Re(H_f·conj(H_r·e^{−jωτ}))·ρ``,
    ``ρ = E[cos φ] = e^{−σ_φ²/2}``: ``(1+ρ)/2·coherent + (1−ρ)/2·anticoherent``. ρ = 1 is the
    exact delay; ρ < 1 keeps the incoherent sum and shrinks the interference term, so a zero of the
    wheelbase filter (front and rear cancelling) is filled to at least ``1 − ρ`` of the
    incoherent sum ``|H_f|² + |H_r|²``.
    """
    if rho == 1.0:
        return coherent
    return 0.5 * (1.0 + rho) * coherent + 0.5 * (1.0 - rho) * anticoherent


def low_shape(f, fc_hz: float):
    """``1 / (1 + (f/f_c)⁴)`` [-], the low-frequency term's spectral shape."""
    return 1.0 / (1.0 + (np.asarray(f) / fc_hz) ** 4)


def rolloff_factor(n, lambda_min_m: float, slope: float):
    """Road PSD factor [-] of a finite cut-off at spatial frequency n [cycles/m]:
    ``(1 + (n λ_min)²)^(−Δw/2)``, ``slope`` Δw [-]; ``inf``: 1 up to ``1/λ_min`` and 0 above
    (the paper's hard cut at λ_min, Section 4).

    A smoothly broken power law: the road follows ISO 8608 (paper Eq. 2) well below
    ``1/λ_min`` and falls faster by ``n^(−Δw)`` well above it, the two-slope form of measured
    road spectra (Dodds & Robson 1973, J. Sound Vib. 31:175-183; Andrén 2006, Int. J.
    Vehicle Design 40:2-14) with the break rounded over about an octave. Physically it is the
    profile smoothed by Δw/2 first-order (exponential-kernel) averages of length
    ``λ_min/(2π)`` along the road, each of power transfer ``1/(1 + (2π n ℓ)²)``. The break
    ``1/λ_min`` is the corner where the asymptotes below and above meet.
    """
    x = np.asarray(n, dtype=float) * lambda_min_m
    if not np.isfinite(slope):
        return np.where(x <= 1.0, 1.0, 0.0)
    return (1.0 + x * x) ** (-0.5 * float(slope))


def longwave_factor(n, break_n: float, slope: float):
    """Road PSD factor [-] of a long-wavelength break at spatial frequency n [cycles/m] (> 0):
    ``(1 + (n_b/n)²)^(Δw_L/2)``, ``break_n`` n_b [cycles/m], ``slope`` Δw_L [-]; 1 for n_b = 0.

    The low-frequency end of a smoothly broken power law, the mirror of :func:`rolloff_factor`:
    the road follows ISO 8608 (paper Eq. 2, exponent w) well above ``n_b`` (factor → 1) and is
    steeper by ``n^(−Δw_L)`` well below it (factor → ``(n_b/n)^Δw_L``, exponent ``w + Δw_L``),
    with the corner rounded over about an octave (factor ``2^(Δw_L/2)`` at ``n = n_b``). It is
    the two-slope form of measured road spectra, whose long waves are steeper than the short
    ones (Dodds & Robson 1973, J. Sound Vib. 31:175-183: a break at 1/(2π) cycles/m with
    exponents ≈ 2 below and ≈ 1.4 above; Andrén 2006, Int. J. Vehicle Design 40:2-14: measured
    roads span w = 1.5-3.5). ``break_n``, ``slope`` may be arrays broadcasting against ``n``.
    """
    x = np.asarray(break_n, dtype=float) / np.asarray(n, dtype=float)
    return (1.0 + x * x) ** (0.5 * np.asarray(slope, dtype=float))


def envelope_factor(n, a_m: float):
    """Gaussian contact-patch power transfer ``exp(−(2π n a)²)`` [-] at spatial frequency n [cycles/m]."""
    return np.exp(-(2.0 * np.pi * np.asarray(n) * a_m) ** 2)


def mode_factor(f, frequency_hz: float, damping_ratio: float, participation: float):
    """``|1 + p·r²/(1 − r² + 2jζr)|²`` [-], the added modal DOF's power factor."""
    r = np.asarray(f) / frequency_hz
    return np.abs(1.0 + participation * r ** 2 / (1.0 - r ** 2 + 2j * damping_ratio * r)) ** 2


def hann_amplitude(delta_bins):
    """|W(δ)|/N of the periodic Hann window at an offset of δ bins (large-N form).

    ``W(δ)/N = ½ sinc δ + ¼ sinc(δ−1) + ¼ sinc(δ+1)`` (the Dirichlet kernels of the three
    cosine terms, whose relative phase is −1 for N ≫ 1).
    """
    d = np.asarray(delta_bins, dtype=float)
    return 0.5 * np.sinc(d) + 0.25 * np.sinc(d - 1.0) + 0.25 * np.sinc(d + 1.0)


def line_kernel(delta_bins, df_hz: float):
    """Welch PSD [1/Hz] of a unit-variance sinusoid at δ bins from the bin centre.

    ``κ = |W(δ)|² / (N Σw² Δf) = (8/3)·(|W(δ)|/N)² / Δf`` for Hann (Σw² = 3N/8), so that
    the sum over all bins times Δf is 1 (Parseval).
    """
    return (8.0 / 3.0) * hann_amplitude(delta_bins) ** 2 / df_hz


#: Sub-bins per Welch bin of the fine grid the broadband model is evaluated on (cells of Δf/4).
FINE_SUBDIVISION = 4
#: Bins beyond the band's top edge that the fine grid extends: content up there leaks into
#: the band through the side lobes (at 32 bins their envelope is below −100 dB re the
#: main lobe: the leakage of a flat spectrum from beyond 32 bins is ~1e-9 of it).
KERNEL_MARGIN_BINS = 32


def welch_kernel_matrix(f_bins, df_hz: float, grid_hz, cell_hz: float) -> np.ndarray:
    """Weights mapping a one-sided PSD on a cell-centred grid to its expected Welch estimate.

    The expected value of a Welch estimate is the true PSD convolved with the window's
    spectral kernel (Bendat & Piersol 2010, sec. 8.5; Percival & Walden 1993, sec. 6.17)::

        E[Ŝ(f_k)] = ∫ S₂(ν) |W(f_k − ν)|² / (fs Σw²) dν,   S₂ two-sided,

    with ``|W(δ)|²/(fs Σw²) = (8/3)(|W(δ)|/N)²/Δf`` for Hann (:func:`line_kernel`). The
    whole kernel is used, main lobe *and* side lobes (Hann's fall as δ⁻⁶): above a hard
    spectral edge, such as the road cut-off v/λ_min, the estimate is the side-lobe
    leakage of the content below the edge, and a model that is zero there would be
    compared with a number it cannot produce. The one-sided PSD is mirrored about 0 Hz
    (``S₂(−ν) = S₂(ν)``), hence the ``f_k + ν`` term.

    Parameters
    ----------
    f_bins : (nb,) Welch bin frequencies [Hz]
    df_hz : bin spacing [Hz]
    grid_hz : (ng,) cell centres [Hz] of a grid tiling [0, f_max]
    cell_hz : cell width [Hz]

    Returns
    -------
    (nb, ng) ndarray W with ``E[Ŝ] = W @ S_grid``, read-only: memoised on its inputs (a
    diagnosis builds it for the record, both halves and each calibration interval, all on
    the same bins).
    """
    f = np.asarray(f_bins, dtype=float)
    g = np.asarray(grid_hz, dtype=float)
    key = (f.tobytes(), float(df_hz), g.tobytes(), float(cell_hz))
    W = _KERNELS.get(key)
    if W is None:
        f, g = f[:, None], g[None, :]
        W = (line_kernel((f - g) / df_hz, df_hz) + line_kernel((f + g) / df_hz, df_hz)) * cell_hz
        W.setflags(write=False)
        if len(_KERNELS) >= 8:
            _KERNELS.clear()
        _KERNELS[key] = W
    return W


_KERNELS: dict = {}


def _cell_kernel(max_bins: int = 512) -> np.ndarray:
    """Hann kernel integrated over unit-bin cells at offsets −max_bins..max_bins [-] (sums to 1)."""
    d = np.linspace(-0.5, 0.5, 65)
    m = np.arange(-max_bins, max_bins + 1)[:, None]
    return np.trapezoid(line_kernel(m + d[None, :], 1.0), d, axis=1)


_SIDE_LOBES = _cell_kernel()
_SIDE_LOBES[np.abs(np.arange(-512, 513)) <= 2] = 0.0     # main lobe (±2 bins) excluded


def sidelobe_leakage(psd_full: np.ndarray) -> np.ndarray:
    """Side-lobe leakage into every bin of a Welch spectrum, estimated from the spectrum itself.

    ``Λ_k = Σ_{|m|≥3} K̄(m) Ŝ_{k−m}``, ``K̄(m)`` the Hann kernel integrated over the unit cell
    at m bins (content more than 2 bins away, i.e. outside the main lobe; the spectrum is
    taken as flat within a bin). ``psd_full`` (n_channels, n_freq) is the whole estimate
    0..fs/2 [(unit)²/Hz]; returns the same shape.
    """
    x = np.atleast_2d(psd_full)
    h = _SIDE_LOBES.size // 2
    return np.stack([np.convolve(row, _SIDE_LOBES)[h:h + row.size] for row in x])
