"""Time-domain reference solver: road synthesis → exact delay → exact discretisation.

This is the check on the direct PSDs, so it shares nothing with them but the model
matrices: the road is synthesised as a random-phase harmonic sum (paper Eqs. 3-4),
the rear contact point gets the same profile shifted by the wheelbase (an exact phase
shift of each harmonic, no Padé), and the state equation is stepped with the exact
first-order-hold discretisation of ``ẋ = A0 x + B0 [u; u̇]``.

The nonlinear variant replaces the linearised tire force ``k·δ + c·δ̇`` by the
paper's law ``F = a1·δ + a2·δ²`` about the static deflection, and by zero when the
tire unloads (loss of contact). The difference is applied as a force held over each
step (explicit), which is accurate at the default 2 kHz where ω·h ≤ 0.16 for the
fastest mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

from .analysis import road_parameters
from .config import load_config
from .enveloping import model_of, pressure_of, pressure_weights, wheel_lengths
from .errors import FreqscootError, check_positive
from .model import tire
from .model.assembly import ACCELERATIONS, LinearModel, assemble
from .road import harmonic_amplitudes, random_phases, spatial_grid

#: Warm-up before t = 0 [s]: the slowest mode (ζω ≈ 2 1/s) decays below 1e-4.
WARMUP_S = 5.0
#: Points across a contact patch in the time-domain patch average [-]: the midpoint rule's
#: relative error on a harmonic is of order (π n L / K)²/6, below 1e-3 up to n·L = 4 (λ = L/4).
PATCH_POINTS = 64


@dataclass(frozen=True)
class RoadInputs:
    """Road elevation and vertical velocity under the contact points, sampled at fs."""

    time_s: np.ndarray
    u: np.ndarray      #: (2, N) elevation front, rear [m]
    du: np.ndarray     #: (2, N) vertical velocity front, rear [m/s]


@dataclass(frozen=True)
class SimulationResult:
    time_s: np.ndarray
    outputs: dict                 #: name -> (N,) signal in OUTPUT_UNITS
    sample_rate_hz: float
    road: RoadInputs = field(repr=False)
    contact_loss_fraction: dict = field(default_factory=dict)  #: front/rear: fraction of samples [-]
    nonlinear: bool = False
    meta: dict = field(default_factory=dict)


def road_inputs(speed_m_s: float, wheelbase_m: float, duration_s: float, fs: float, gd_n0: float,
                waviness: float, lambda_min_m: float, lambda_max_m: float,
                rng: np.random.Generator, warmup_s: float = WARMUP_S, road_filter=None,
                patch_lengths_m=None, patch_pressure: str = "parabolic") -> RoadInputs:
    """Front and rear road elevation and velocity over ``[-warmup_s, duration_s)`` [s].

    The profile is periodic over ``L = v·(duration + warmup)``; its harmonics ``k/L``
    in the band ``[1/λ_max, 1/λ_min]`` get random phases from ``rng``. Elevation,
    slope and the rear's shift by ``p`` are evaluated exactly per harmonic by inverse
    FFT on the grid ``dx = v/fs``.

    ``road_filter(n)``, if given, is a real amplitude gain [-] applied to each harmonic of
    spatial frequency n [cycles/m] (e.g. a tire's contact-patch enveloping filter).

    ``patch_lengths_m = (L_front, L_rear)`` [m], if given: each tire feels the profile
    averaged over its contact patch with the pressure ``patch_pressure`` as weight,
    ``Σ_k w_k·y(x + s_k) / Σ_k w_k`` at K = :data:`PATCH_POINTS` midpoints ``s_k`` across
    ``[−L/2, L/2]`` — the patch average done on the profile itself (each shifted profile
    exact per harmonic), not through the closed-form filter the direct PSDs use
    (:func:`freqscoot.enveloping.patch_gain`), so the two check each other.
    """
    n_samp = int(round((duration_s + warmup_s) * fs))
    dx = speed_m_s / fs
    length = n_samp * dx
    n, dn = spatial_grid(lambda_min_m, lambda_max_m, length)
    if 1.0 / lambda_min_m > 0.5 / dx:
        raise FreqscootError("fs", fs, f"must be >= 2·v/λ_min = {2 * speed_m_s / lambda_min_m:g} Hz to carry the road band")
    amps = harmonic_amplitudes(n, dn, gd_n0, waviness)
    phi = random_phases(n.size, rng)
    if road_filter is not None:
        amps = amps * np.asarray(road_filter(n), dtype=float)
    idx = np.rint(n / dn).astype(int)
    spec = np.zeros(n_samp // 2 + 1, dtype=complex)
    spec[idx] = amps * np.exp(1j * phi) * (n_samp / 2.0)
    nk = np.arange(spec.size) * dn
    shift = np.exp(-2j * np.pi * nk * wheelbase_m)  # rear sees y(x − p)
    slope = 2j * np.pi * nk
    wheels = np.stack([spec, spec * shift])
    if patch_lengths_m is not None:
        s = (np.arange(PATCH_POINTS) + 0.5) / PATCH_POINTS - 0.5               # midpoints across [−½, ½]
        wk = pressure_weights(s, patch_pressure)
        wk = wk / wk.sum()
        for i, L in enumerate(patch_lengths_m):
            wheels[i] *= np.exp(2j * np.pi * nk[:, None] * (float(L) * s)[None, :]) @ wk
    u = np.fft.irfft(wheels, n=n_samp)
    du = speed_m_s * np.fft.irfft(wheels * slope, n=n_samp)
    t = np.arange(n_samp) / fs - warmup_s
    return RoadInputs(t, u, du)


def foh_discretise(A: np.ndarray, B: np.ndarray, h: float):
    """Exact discretisation for inputs linear between samples (first-order hold).

    ``x[k+1] = Φ x[k] + Γ1 w[k] + Γ2 (w[k+1] − w[k])`` with ``Φ = e^{Ah}``,
    ``Γ1 = ∫₀ʰ e^{Aσ}dσ B`` and ``Γ2 = ∫₀ʰ e^{A(h−s)} B s/h ds``, from one block
    matrix exponential (Franklin, Powell & Workman, *Digital Control*, §6.3).
    """
    n, m = B.shape
    blk = np.zeros((n + 2 * m, n + 2 * m))
    blk[:n, :n] = A * h
    blk[:n, n:n + m] = B * h
    blk[n:n + m, n + m:] = np.eye(m)
    E = expm(blk)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def _simulate_linear(Phi, G1, G2, C, D, w):
    """Step the discretised system in modal coordinates (one C-level recursion per mode)."""
    lam, V = np.linalg.eig(Phi)
    W = np.linalg.inv(V)
    drive = G1 @ w[:, :-1] + G2 @ np.diff(w, axis=1)          # (2n, N-1)
    g = W @ drive
    z = np.zeros((lam.size, w.shape[1]), dtype=complex)
    for i, li in enumerate(lam):
        z[i, 1:] = lfilter([1.0], [1.0, -li], g[i])
    x = (V @ z).real
    return C @ x + D @ w, x


def simulate(config, duration_s: float, fs: float, seed: int, *, road_class: str | None = None,
             lambda_min_m: float | None = None, nonlinear: bool = False,
             warmup_s: float = WARMUP_S, road_filter=None) -> SimulationResult:
    """Simulate a ride on a random ISO 8608 road in the time domain.

    Parameters
    ----------
    config : str, Path or Config
    duration_s : float
        Record length after the warm-up [s].
    fs : float
        Sample rate [Hz]; must exceed 2·v/λ_min.
    seed : int
        Seed of the ``numpy.random.Generator`` for the road phases.
    road_class, lambda_min_m : optional
        Overrides of the configuration.
    nonlinear : bool
        Nonlinear tire law with loss of contact instead of the linearised tire.
    road_filter : callable, optional
        Amplitude gain per spatial frequency [cycles/m] applied to the road harmonics.

    Returns
    -------
    SimulationResult
        All model outputs (four points in m/s², tire forces in N, deflections in m),
        sampled at ``fs`` from t = 0.
    """
    cfg = load_config(config)
    duration_s = check_positive("duration_s", duration_s)
    fs = check_positive("fs", fs)
    if not (duration_s + warmup_s) * fs < 2.0 ** 62:
        # --duration 1e308 overflowed int() (OverflowError, a traceback); fewer samples end in MemoryError.
        raise FreqscootError("duration_s", duration_s, f"gives {(duration_s + warmup_s) * fs:.3g} samples at fs = "
                             f"{fs:g} Hz, more than an array can index; ask for less")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise FreqscootError("seed", seed, "must be a non-negative integer")
    model = assemble(cfg.flat())
    gd, w_exp, lmin, lmax = road_parameters(cfg, road_class, lambda_min_m)
    v = float(model.speed_m_s)
    patch = None
    if model_of(cfg) == "enveloping":
        patch = tuple(float(x) for x in wheel_lengths(cfg, model.static))
    road = road_inputs(v, float(model.wheelbase_m), duration_s, fs, gd, w_exp, lmin, lmax,
                       np.random.default_rng(seed), warmup_s, road_filter, patch, pressure_of(cfg))
    w = np.vstack([road.u, road.du])
    Phi, G1, G2 = foh_discretise(model.A0, model.B0, 1.0 / fs)
    if nonlinear:
        y, loss = _simulate_nonlinear(model, Phi, G1, G2, w, fs)
    else:
        y, _ = _simulate_linear(Phi, G1, G2, model.C0, model.D0, w)
        loss = None
    keep = road.time_s >= -1e-12
    if keep.sum() < 2:
        # --duration 0.001 at 400 Hz wrote a header-only run, exit 0, that every reader then refuses.
        raise FreqscootError("duration_s", duration_s, f"gives {int(keep.sum())} sample(s) at fs = {fs:g} Hz; a run "
                             f"needs at least 2: duration_s >= {2 / fs:.4g} s")
    out = {name: y[i, keep] for i, name in enumerate(model.outputs)}
    # Kept samples start at t = 0; k/fs, not the warm-up-shifted axis, so times print exactly.
    road_kept = RoadInputs(np.arange(int(keep.sum())) / fs, road.u[:, keep], road.du[:, keep])
    if loss is None:
        # Linear model: the tire would unload where the dynamic load exceeds the static one.
        st = model.static
        loss = np.stack([out["tire_force_front"] < -st.load_front_n, out["tire_force_rear"] < -st.load_rear_n])
    else:
        loss = loss[:, keep]
    meta = {"case": cfg.get("case", cfg.source), "speed_kmh": cfg["speed_kmh"],
            "tire_pressure_bar": cfg["tire_pressure_bar"], "rider_mass_kg": cfg["rider_mass_kg"],
            "sample_rate_hz": fs, "road_class": (road_class or cfg["road_class"]).upper(),
            "lambda_min_m": lmin, "short_wavelength": model_of(cfg), "seed": int(seed), "duration_s": duration_s, "nonlinear": bool(nonlinear)}
    return SimulationResult(road_kept.time_s, out, fs, road_kept,
                            {"front": float(loss[0].mean()), "rear": float(loss[1].mean())}, nonlinear, meta)


def _simulate_nonlinear(model: LinearModel, Phi, G1, G2, w, fs):
    """Stepping with the Table 1 tire law and loss of contact (see module docstring)."""
    st = model.static
    n = model.M.shape[0]
    b = model.element_b[:2]                                   # (2, n) hub rows
    k, c = model.element_k[:2], model.element_c[:2]
    minv_bT = (b / np.diag(model.M)).T                        # (n, 2): q̈ per unit tire force
    # ΔF is held over a step: Γ_F = ∫₀ʰ e^{Aσ}dσ B_F (the Γ1 integral of foh_discretise).
    _, GF, _ = foh_discretise(model.A0, np.vstack([np.zeros((n, 2)), minv_bT]), 1.0 / fs)
    a1 = np.array([st.a1_front, st.a1_rear], dtype=float)
    a2 = np.array([st.a2_front, st.a2_rear], dtype=float)
    d0 = np.array([st.deflection_front_m, st.deflection_rear_m], dtype=float)
    F0 = np.array([st.load_front_n, st.load_rear_n], dtype=float)
    N = w.shape[1]
    drive = G1 @ w[:, :-1] + G2 @ np.diff(w, axis=1)
    x = np.zeros(2 * n)
    X = np.empty((2 * n, N))
    dF = np.zeros((2, N))
    contact = np.ones((2, N), dtype=bool)
    u, du = w[:2], w[2:]
    for i in range(N):
        X[:, i] = x
        delta = u[:, i] - b @ x[:n]
        ddelta = du[:, i] - b @ x[n:]
        on = d0 + delta > 0
        # A tire presses but never pulls: neither the spring nor the damper can hold the
        # wheel down, so the total force is clipped at zero.
        f_total = np.where(on, np.maximum(tire.radial_force(d0 + delta, a1, a2) + c * ddelta, 0.0), 0.0)
        dF[:, i] = (f_total - F0) - (k * delta + c * ddelta)
        contact[:, i] = on
        if i + 1 < N:
            x = Phi @ x + drive[:, i] + GF @ dF[:, i]
    y = model.C0 @ X + model.D0 @ w
    y[:len(ACCELERATIONS)] += model.acc_rows @ minv_bT @ dF
    y[[model.outputs.index("tire_force_front"), model.outputs.index("tire_force_rear")]] += dF
    return y, ~contact
