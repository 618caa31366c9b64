"""Accelerometer model: orientation and gravity, mount resonance, cross-axis, noise, anti-alias, ADC.

A sensor sits on a point of the structure, rotated by the body's roll φ, pitch θ and (on
the handlebar and the fork) the steer angle ψ about the raked steering axis, and by its
own mount tilt. It measures the specific force ``f = a − g_vec`` (so a sensor at rest
reads +g up) in its own axes::

    f_s(t) = R(t)ᵀ (a_x, a_y, a_z + g)ᵀ,     R(t) = R_x(φ) R_y(−θ) R_steer(ψ) R_mount

then (all per axis, in this order, at the simulation rate ``fs_sim``):

1. mount resonance ``H_m = 1 / (1 − (f/f_m)² + 2jζ f/f_m)`` (the sensor case on its
   adhesive or screw mount; unit gain at DC, so gravity passes unchanged);
2. cross-axis sensitivity ``(I + X)`` with off-diagonals drawn in ±c;
3. white noise of density ``n_d`` [m/s²/√Hz] (one-sided: ``σ = n_d·√(fs_sim/2)``);
4. anti-alias filter, Butterworth of order 4 at ``f_aa``, applied by its frequency response;
5. decimation to the output rate, then quantisation to the ADC step ``2·range/2^bits`` with
   clipping at ± range.

Triaxial output is projected on the record's mean specific-force direction (what an
analyst does to get "vertical"); a single-axis sensor reports its own z axis.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, freqs

from .structure import G


def rot_x(a):
    """Rotation matrices about x by angles ``a`` [rad], shape (..., 3, 3)."""
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(a):
    """Rotation matrices about y by angles ``a`` [rad], shape (..., 3, 3)."""
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_axis(axis, a):
    """Rodrigues rotation about the unit vector ``axis`` by angles ``a`` [rad], (..., 3, 3)."""
    k = np.asarray(axis, dtype=float)
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = np.asarray(a, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(a) * Kx + (1 - np.cos(a)) * (Kx @ Kx)


def mount_tilt(tilt_rad: float, azimuth_rad: float) -> np.ndarray:
    """Mount rotation: the sensor z axis tilted by ``tilt_rad`` towards the horizontal azimuth [rad]."""
    axis = np.array([-np.sin(azimuth_rad), np.cos(azimuth_rad), 0.0])
    return rot_axis(axis, tilt_rad)


def specific_force(acc_world: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Specific force in sensor axes ``Rᵀ(a + g e_z)`` [m/s²]: acc_world (N, 3), R (N, 3, 3) → (N, 3)."""
    f = np.array(acc_world, dtype=float, copy=True)
    f[:, 2] += G
    return np.einsum("nji,nj->ni", R, f)


def mount_response(f_hz, f_mount: float, zeta: float):
    """Mount resonance ``1/(1 − r² + 2jζr)``, r = f/f_m [-] (complex, per frequency)."""
    r = np.asarray(f_hz, dtype=float) / f_mount
    return 1.0 / (1.0 - r ** 2 + 2j * zeta * r)


def antialias_response(f_hz, f_corner: float, order: int = 4):
    """Analog Butterworth low-pass ``H(j2πf)`` of ``order`` at ``f_corner`` [Hz] (complex)."""
    b, a = butter(order, 2 * np.pi * f_corner, analog=True)
    return freqs(b, a, 2 * np.pi * np.asarray(f_hz, dtype=float))[1]


def acquire(f_s: np.ndarray, fs_sim: float, decimate: int, *, noise_density: float, f_mount: float,
            mount_zeta: float, cross_axis: np.ndarray, f_aa: float, adc_bits: int, range_m_s2: float,
            rng: np.random.Generator) -> np.ndarray:
    """Sensor chain from specific force (N, n_axes) at ``fs_sim`` to ADC output at ``fs_sim/decimate``.

    Parameters
    ----------
    f_s : ndarray (N, n_axes)
        Specific force on the sensor axes [m/s²].
    noise_density : float
        White noise density, one-sided [m/s²/√Hz].
    cross_axis : ndarray (n_axes, n_axes)
        Cross-axis matrix X (zero diagonal) [-].
    f_aa : float
        Anti-alias corner [Hz].
    adc_bits, range_m_s2
        ADC resolution [bit] and full scale ± [m/s²].

    Returns
    -------
    ndarray (N // decimate, n_axes) [m/s²]
    """
    N = f_s.shape[0]
    f = np.fft.rfftfreq(N, 1.0 / fs_sim)
    X = np.fft.rfft(f_s, axis=0) * mount_response(f, f_mount, mount_zeta)[:, None]
    X = X @ (np.eye(X.shape[1]) + cross_axis).T
    noise = rng.normal(0.0, noise_density * np.sqrt(fs_sim / 2.0), f_s.shape)
    X = (X + np.fft.rfft(noise, axis=0)) * antialias_response(f, f_aa)[:, None]
    y = np.fft.irfft(X, n=N, axis=0)[::decimate]
    lsb = 2.0 * range_m_s2 / 2.0 ** adc_bits
    return np.clip(np.round(y / lsb) * lsb, -range_m_s2, range_m_s2)


def project_vertical(f_axes: np.ndarray) -> np.ndarray:
    """Projection of triaxial output (N, 3) on its mean direction [m/s²] (the analyst's "vertical")."""
    m = f_axes.mean(axis=0)
    return f_axes @ (m / np.linalg.norm(m))
