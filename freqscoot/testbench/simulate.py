"""Time histories of the bench: periodic steady state in the frequency domain + nonlinear tires.

Method (structurally unlike :mod:`freqscoot.simulation`, which steps a state equation):

1. The road is a random-phase harmonic sum on the bins ``f_k = k/T`` of the record
   (ISO 8608 level, paper Eqs. 2-4, :mod:`freqscoot.road`), so it is exactly periodic over T
   and the linear structure's response is its *periodic steady state*, bin by bin:
   ``Q(f_k) = H(f_k) F(f_k)`` (no warm-up, no time stepping, no discretisation error).
2. Each tire sees the road averaged over its contact patch, half-length
   ``a = √(2Rδ₀ − δ₀²)`` (the chord of the undeformed circle pressed by δ₀), weighted by a
   parabolic pressure ``p(s) ∝ 1 − (s/a)²``, whose transfer function on the wavenumber
   ``κ = 2πn`` is ``W(κa) = 3(sin x − x cos x)/x³``, x = κa (a rectangular patch would give
   ``sin x / x``; :func:`patch_filter`).
3. Nonlinear tires: the force is ``max(K δ^n + c δ̇, 0)`` in contact and 0 out of contact;
   its difference from the linearised force acts on the wheels as a residual force R, and
   ``δ = δ_lin − H_ww R(δ)`` is solved by fixed-point iteration, each step two FFTs per
   tire (a harmonic-balance scheme on the full record).
4. Lines (wheel run-out) are not on the bin grid; their linear response is evaluated
   exactly at each order's frequency and added in the time domain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import FreqscootError
from ..road import displacement_psd
from .structure import FORCES, Structure


def patch_filter(n, half_length_m, shape: str = "parabolic"):
    """Amplitude transfer of a contact patch averaging the road over ±a [-], n [cycles/m].

    ``shape="parabolic"``: pressure ∝ 1 − (s/a)², ``W = 3(sin x − x cos x)/x³``;
    ``shape="rectangular"``: uniform pressure, ``W = sin x / x``; x = 2π·n·a.
    """
    x = 2 * np.pi * np.asarray(n, dtype=float) * half_length_m
    xs = np.where(np.abs(x) < 1e-4, 1.0, x)
    if shape == "rectangular":
        return np.where(np.abs(x) < 1e-4, 1.0 - x ** 2 / 6, np.sin(xs) / xs)
    if shape == "parabolic":
        return np.where(np.abs(x) < 1e-3, 1.0 - x ** 2 / 10, 3 * (np.sin(xs) - xs * np.cos(xs)) / xs ** 3)
    raise FreqscootError("shape", shape, "must be 'parabolic' or 'rectangular'")


def patch_half_length(radius_m: float, deflection_m: float) -> float:
    """Contact half-length ``a = √(2Rδ − δ²)`` [m] of a circle of radius R pressed by δ on a plane."""
    return float(np.sqrt(2 * radius_m * deflection_m - deflection_m ** 2))


def road_spectrum(f, speed_m_s: float, duration_s: float, gd_n0: float, rng: np.random.Generator, *,
                  waviness_change: float = 0.0, break_n: float = 1.0, cutoff_hz: float | None = None,
                  lambda_max_m: float = 100.0):
    """One-sided half-spectrum ``Y_k`` of the road under the front contact point (irfft scaling) [m].

    ``y(t) = irfft(Y)`` is ``Σ_k S_d(n_k) cos(2π f_k t + φ_k)`` with ``S_d = √(2Δn G_d(n))``
    (paper Eqs. 3-4), ``n_k = f_k/v``, ``Δn = 1/(vT)``. Road effects shape ``G_d``:
    two-slope waviness (``w = 2`` below ``break_n``, ``2 + waviness_change`` above) and a smooth
    fourth-order roll-off ``1/(1 + (f/f_c)⁴)`` at the knee ``f_c = cutoff_hz`` (i.e. λ_c = v/f_c).
    """
    f = np.asarray(f, dtype=float)
    n = f / speed_m_s
    G = np.zeros_like(n)
    ok = n >= 1.0 / lambda_max_m
    G[ok] = displacement_psd(n[ok], gd_n0, 2.0)
    if waviness_change:
        hi = n > break_n
        G[hi] *= (n[hi] / break_n) ** (-waviness_change)
    if cutoff_hz is not None:
        G /= 1.0 + (f / cutoff_hz) ** 4
    amp = np.sqrt(2.0 * G / (speed_m_s * duration_s))
    phases = rng.uniform(0.0, 2 * np.pi, f.size)
    N = 2 * (f.size - 1)
    return amp * np.exp(1j * phases) * (N / 2.0)


def band_noise(f, rms: float, f_lo: float, f_hi: float, rng: np.random.Generator):
    """Half-spectrum (irfft scaling) of a Gaussian process of rms ``rms``, band-passed ``f_lo``-``f_hi`` [Hz].

    PSD shape ``(f/f_lo)²/(1 + (f/f_lo)²) / (1 + (f/f_hi)⁸)``: the steep upper roll-off keeps
    the process's second derivative (an acceleration) band-limited too.
    """
    f = np.asarray(f, dtype=float)
    shape = (f / f_lo) ** 2 / (1 + (f / f_lo) ** 2) / (1 + (f / f_hi) ** 8)
    X = (rng.normal(size=f.size) + 1j * rng.normal(size=f.size)) * np.sqrt(shape)
    X[0] = 0.0
    x = np.fft.irfft(X)
    s = np.std(x)
    return X * (rms / s) if s > 0 else X


@dataclass(frozen=True)
class Response:
    """Time histories at the simulation rate."""

    time_s: np.ndarray
    accel: dict                   #: point -> vertical acceleration [m/s²]
    pitch: np.ndarray             #: frame pitch θ [rad]
    pitch_acc: np.ndarray         #: θ̈ [rad/s²]
    deflection: dict              #: front/rear -> total tire deflection δ [m]
    contact_loss_fraction: dict   #: front/rear -> fraction of samples out of contact [-]
    iterations: int               #: fixed-point iterations of the nonlinear tire


def respond(st: Structure, fs_sim: float, N: int, U: dict, forces_extra, lines=None, *, nonlinear: bool = True,
            tol_n: float = 1e-4, max_iter: int = 60) -> Response:
    """Response of the structure to road spectra, extra force spectra and wheel run-out lines.

    Parameters
    ----------
    st : Structure
    fs_sim : float
        Simulation rate [Hz]; ``N`` samples (even).
    U : dict
        ``front``/``rear`` road half-spectra under the contact points (after the patch) [m].
    forces_extra : ndarray (2, nf)
        Half-spectra of ``rider_push`` [N] and ``ankle_torque`` [N·m].
    lines : dict, optional
        ``{"wheel": "front"|"rear", "freqs": (M,), "amps": (M,) [m], "phases": (M,) [rad]}``.
    nonlinear : bool
        Solve the nonlinear tire (else linearised tires).
    tol_n : float
        Fixed-point tolerance on the residual force [N].
    """
    f = np.fft.rfftfreq(N, 1.0 / fs_sim)
    w = 2 * np.pi * f
    s = 1j * w
    t = np.arange(N) / fs_sim
    wheels = ("front", "rear")
    iw = [st.dofs.index("wheel_front"), st.dofs.index("wheel_rear")]
    kc = {x: (st.tires[x].stiffness, st.tires[x].damping) for x in wheels}
    # Only the rows the sensors and the tires need: 4 points, frame pitch, 2 wheels.
    points = ("front_hub", "rear_hub", "deck", "handlebar")
    Rm = np.array([st.rows[p] for p in points] + [st.rows["frame_pitch"]] + [np.eye(st.n)[i] for i in iw])
    lam, Vt, WB = st.modal()
    VR = Rm @ Vt                                                                 # (7, 2n)
    Gm = 1.0 / (s[None, :] - lam[:, None])                                       # (2n, nf) modal factors
    F = np.zeros((len(FORCES), f.size), dtype=complex)
    for j, x in enumerate(wheels):
        F[j] = (kc[x][0] + s * kc[x][1]) * U[x]
    F[2:] = forces_extra
    Q = VR @ (Gm * (WB @ F))                                                     # (7, nf)

    # Lines: exact linear response at each order, summed in the time domain.
    acc_line = np.zeros((4, N))
    pitch_line = np.zeros(N)
    pitch_acc_line = np.zeros(N)
    d_line = np.zeros((2, N))
    dd_line = np.zeros((2, N))
    if lines is not None and len(lines["freqs"]):
        fl = np.asarray(lines["freqs"], dtype=float)
        wl = 2 * np.pi * fl
        cl = np.asarray(lines["amps"]) * np.exp(1j * np.asarray(lines["phases"]))   # run-out phasors [m]
        j = wheels.index(lines["wheel"])
        Fl = np.zeros((len(FORCES), fl.size), dtype=complex)
        Fl[j] = (kc[lines["wheel"]][0] + 1j * wl * kc[lines["wheel"]][1]) * cl
        C = VR @ ((WB @ Fl) / (1j * wl[None, :] - lam[:, None]))                  # (7, M) displacement phasors
        disp = np.zeros((7, N))
        acc = np.zeros((7, N))
        runout = np.zeros(N)
        runout_rate = np.zeros(N)
        rate_w = np.zeros((2, N))
        for m in range(fl.size):        # one order at a time: an (M, N) phasor table would not fit
            e = np.exp(1j * wl[m] * t)
            ce = C[:, m:m + 1] * e
            disp += ce.real
            acc -= wl[m] ** 2 * ce.real
            runout += (cl[m] * e).real
            runout_rate += (1j * wl[m] * cl[m] * e).real
            rate_w += (1j * wl[m] * ce[5:7]).real
        acc_line = acc[:4]
        pitch_line, pitch_acc_line = disp[4], acc[4]
        d_line = -disp[5:7]
        dd_line = -rate_w
        d_line[j] += runout
        dd_line[j] += runout_rate

    # Nonlinear tires by fixed-point iteration on the residual force.
    D_lin = np.stack([U[x] for x in wheels]) - Q[5:7]                            # deflection spectra (2, nf)
    Rt = np.zeros((2, N))
    iters = 0
    if nonlinear:
        Hww = np.einsum("ik,kf,kj->ijf", VR[5:7], Gm, WB[:, :2])                  # wheel receptance (2, 2, nf)
        for iters in range(1, max_iter + 1):
            Rs = np.fft.rfft(Rt, axis=1)
            D = D_lin - np.einsum("ijf,jf->if", Hww, Rs)
            both = np.fft.irfft(np.concatenate([D, s * D]), n=N, axis=1)
            dyn, rate = both[:2] + d_line, both[2:] + dd_line
            Rn = np.empty_like(Rt)
            for k, x in enumerate(wheels):
                tl = st.tires[x]
                d = tl.static_deflection + dyn[k]
                lin = tl.static_load + tl.stiffness * dyn[k] + tl.damping * rate[k]
                Rn[k] = np.where(d > 0, np.maximum(tl.force(d) + tl.damping * rate[k], 0.0), 0.0) - lin
            change = np.max(np.abs(Rn - Rt))
            Rt = Rn
            if change < tol_n:
                break
        else:
            raise FreqscootError("road", "too rough", f"nonlinear tire did not converge in {max_iter} iterations "
                                 f"(residual change {change:.3g} N); use a smoother road class or a lower speed")
        Fr = np.zeros((len(FORCES), f.size), dtype=complex)
        Fr[:2] = np.fft.rfft(Rt, axis=1)
        Q = Q + VR @ (Gm * (WB @ Fr))
        dyn = np.fft.irfft(np.stack([U[x] for x in wheels]) - Q[5:7], n=N, axis=1) + d_line
    else:
        dyn = np.fft.irfft(D_lin, n=N, axis=1) + d_line
    deflection = {x: st.tires[x].static_deflection + dyn[k] for k, x in enumerate(wheels)}
    A = np.fft.irfft(-(w ** 2) * Q[:5], n=N, axis=1)
    accel = {p: A[k] + acc_line[k] for k, p in enumerate(points)}
    pitch = np.fft.irfft(Q[4], n=N) + pitch_line
    pitch_acc = A[4] + pitch_acc_line
    loss = {x: float(np.mean(deflection[x] <= 0)) for x in wheels}
    return Response(t, accel, pitch, pitch_acc, deflection, loss, iters)
