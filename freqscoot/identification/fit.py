"""Maximum-likelihood fit of free model parameters: start scan, then Fisher scoring.

The free parameters are mapped to the unit box ``u = (θ − lo)/(hi − lo) ∈ [0, 1]^p`` so
that one step size and one finite-difference step suit all of them. The road level is
profiled out in closed form at every evaluation (:func:`~.likelihood.profile_loglik`).

1. Starts: the model's own values and a scrambled Sobol sample of the box (seeded,
   :data:`START_POINTS` points) in one batched evaluation; Gauss-Newton fits from the
   model's values and the :data:`LOCAL_STARTS` − 1 best points, all rows at once
   (:func:`maximise_held`); the best end is polished by step 2. Several starts because the
   likelihood is multimodal: the wheelbase-filter notches at k·v/p move with v, and rider
   mass trades against tire damping in the wheel-hop peaks, so a local fit from one start
   can end on a wrong ridge.
2. Fisher scoring with Levenberg-Marquardt damping (Osborne 1992 for scoring; Moré 1978 for
   the damping): with ``J = ∂ln S/∂(u, ln g)`` the information is
   ``I = (ν/2c) Σ w JᵀJ`` and the score ``s = (ν/2c) Σ w (Ŝ/S − 1) J``; the step
   ``(I + λ·diag I)⁻¹ s`` is tried at several lengths, projected into the box. Each
   iteration is two batched model evaluations: the central-difference Jacobian (2p
   configurations) and the step candidates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from .likelihood import SpectralModel, bin_correlation, profile_loglik

#: Sobol points of the start scan (a power of two).
START_POINTS = 32
#: Local fits run from the first start (the model's values) and the best scan points.
LOCAL_STARTS = 4
#: Central-difference step in the unit box [-] (0.1 % of the bounds' width).
FD_STEP = 1e-3
#: Step lengths tried along each scoring direction, in one batch.
STEP_LENGTHS = (1.0, 0.5, 0.25, 0.1)
#: Stop when an iteration raises the log-likelihood by less than this [nepers]
#: (the 95 % interval edge is 1.92 below the maximum: 1e-4 of it is far below any
#: interval's resolution).
TOL_LOGLIK = 1e-4
MAX_ITER = 40


@dataclass(frozen=True)
class FitResult:
    """A maximum of the profile likelihood.

    ``u`` (p,) the estimate in the unit box; ``theta`` (p,) in the parameters' units;
    ``loglik`` the profile log-likelihood [nepers]; ``gd_n0`` the road level [m³];
    ``B`` (nc, nb) the expected Welch estimate at unit level; ``S`` the model spectra
    ``g·B + A`` [(m/s²)²/Hz]; ``jacobian`` (nc, nb, p + 1)
    ``∂ln S/∂(u, ln g)`` at the estimate; ``iterations``.
    """

    u: np.ndarray
    theta: np.ndarray
    loglik: float
    gd_n0: float
    B: np.ndarray
    S: np.ndarray
    jacobian: np.ndarray
    iterations: int


class Problem:
    """The profile likelihood of some free parameters of a :class:`SpectralModel`.

    ``lo``, ``hi`` (p,) bounds; ``fixed`` a boolean mask (p,) of parameters held at
    ``theta_fixed`` (e.g. those found unidentifiable).
    """

    def __init__(self, model: SpectralModel, lo, hi, fixed=None, theta_fixed=None):
        self.model = model
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        p = self.lo.size
        self.fixed = np.zeros(p, bool) if fixed is None else np.asarray(fixed, bool)
        self.u_fixed = np.zeros(p) if theta_fixed is None else self.to_u(theta_fixed)

    def to_u(self, theta):
        return (np.asarray(theta, float) - self.lo) / (self.hi - self.lo)

    def to_theta(self, u):
        return self.lo + np.asarray(u, float) * (self.hi - self.lo)

    def evaluate(self, U):
        """(loglik (n,), ĝ (n,), B (n, nc, nb)) for unit-box points U (n, p), fixed columns imposed."""
        U = np.where(self.fixed, self.u_fixed, np.atleast_2d(U))
        B, valid = self.model.unit_psd(self.to_theta(U))
        ll, g = profile_loglik(self.model.data, B, self.model.additive)
        return np.where(valid, ll, -np.inf), g, B

    def jacobian(self, u, g, B):
        """``∂ln S/∂(u_free, ln g)`` (nc, nb, p_free + 1) by central differences in one batch.

        With ``S = g·B + A``: ``∂ln S/∂u = g·∂B/∂u / S`` and ``∂ln S/∂ln g = g·B/S``.
        """
        free = np.flatnonzero(~self.fixed)
        up = np.repeat(u[None, :], 2 * free.size, axis=0)
        for i, j in enumerate(free):
            up[2 * i, j] = min(u[j] + FD_STEP, 1.0)
            up[2 * i + 1, j] = max(u[j] - FD_STEP, 0.0)
        S = self.model.spectra(g, B)
        cols = []
        if free.size:
            _, _, Bp = self.evaluate(up)
            for i, j in enumerate(free):
                cols.append(g * (Bp[2 * i] - Bp[2 * i + 1]) / (up[2 * i, j] - up[2 * i + 1, j]) / S)
        cols.append(g * B / S)
        J = np.stack(cols, axis=-1)
        return np.where(np.isfinite(J), J, 0.0)


def information(data, J) -> np.ndarray:
    """Fisher information ``(ν/2c) Σ w JᵀJ`` of the parameters of ``J`` (…, nc, nb, q) [per unit²]."""
    return 0.5 * data.dof / bin_correlation() * np.einsum("cb,cbi,cbj->ij", data.weight, J, J)


def score(data, S, J) -> np.ndarray:
    """Score ``(ν/2c) Σ w (Ŝ/S − 1) J`` (q,)."""
    return 0.5 * data.dof / bin_correlation() * np.einsum("cb,cb,cbi->i", data.weight, data.psd / S - 1.0, J)


def maximise(problem: Problem, starts=None, *, seed: int = 0) -> FitResult:
    """Maximise the profile likelihood of ``problem`` (module docstring).

    ``starts`` (n, p) unit-box start candidates; default the model's values plus a Sobol
    sample. ``seed`` seeds the Sobol scrambling.
    """
    data = problem.model.data
    p = problem.lo.size
    if starts is None:
        u0 = np.clip(problem.to_u([problem.model.base[k] for k in problem.model.paths]), 0.0, 1.0)
        sob = qmc.Sobol(max(p, 1), scramble=True, seed=np.random.default_rng(seed)).random(START_POINTS)
        starts = np.vstack([u0, sob[:, :p]])
    starts = np.where(problem.fixed, problem.u_fixed, np.atleast_2d(starts))
    ll, g, B = problem.evaluate(starts)
    if not np.any(np.isfinite(ll)):
        from ..errors import FreqscootError
        raise FreqscootError("free", "bounds", "no physically valid configuration among the start points; narrow the bounds")
    # Local fits from the first start and the best others, all at once; the best is polished.
    order = [0] + [int(i) for i in np.argsort(-ll) if i != 0 and np.isfinite(ll[i])][:LOCAL_STARTS - 1]
    lls, us = maximise_held(problem, starts[order], np.full(len(order), -1), iterations=MAX_ITER)
    u = us[int(np.argmax(lls))].copy()
    ll, g, B = problem.evaluate(u[None, :])
    cur_ll, cur_g, cur_B = float(ll[0]), float(g[0]), B[0]
    free = np.flatnonzero(~problem.fixed)
    lam = 1e-3
    it = 0
    for it in range(1, MAX_ITER + 1):
        J = problem.jacobian(u, cur_g, cur_B)
        if not free.size:
            break
        I = information(data, J)
        s = score(data, problem.model.spectra(cur_g, cur_B), J)
        improved = False
        for _ in range(6):
            A = I + lam * np.diag(np.diag(I) + 1e-12)
            try:
                step = np.linalg.solve(A, s)[:-1]
            except np.linalg.LinAlgError:
                step = np.linalg.lstsq(A, s, rcond=None)[0][:-1]
            cand = np.repeat(u[None, :], len(STEP_LENGTHS), axis=0)
            cand[:, free] = np.clip(u[free] + np.outer(STEP_LENGTHS, step), 0.0, 1.0)
            cll, cg, cB = problem.evaluate(cand)
            j = int(np.argmax(cll))
            if cll[j] > cur_ll:
                gain = cll[j] - cur_ll
                u, cur_ll, cur_g, cur_B = cand[j], float(cll[j]), float(cg[j]), cB[j]
                lam = max(lam / 10.0, 1e-9) if j == 0 else lam
                improved = True
                break
            lam *= 10.0
        if not improved or gain < TOL_LOGLIK:
            break
    J = problem.jacobian(u, cur_g, cur_B)
    return FitResult(u, problem.to_theta(u), cur_ll, cur_g, cur_B, problem.model.spectra(cur_g, cur_B), J, it)


def maximise_held(problem: Problem, U, hold, iterations: int = 4):
    """Maximise the profile likelihood over the free parameters with one held per row, all rows at once.

    Row r of ``U`` (n, p) starts the fit; its column ``hold[r]`` stays at its value (the
    profile of that parameter at that value; −1: none held). Gauss-Newton (Fisher
    scoring) steps on all rows together: one batched evaluation of the central-difference
    Jacobians of the rows still improving (2(p − 1) or 2p configurations each) and one of
    the step candidates per iteration; a row stops when its step gains < TOL_LOGLIK.

    Returns
    -------
    loglik : (n,) profile log-likelihood at the rows' optima [nepers]
    U : (n, p) the optima
    """
    data = problem.model.data
    U = np.array(np.atleast_2d(U), dtype=float)
    n, p = U.shape
    hold = np.asarray(hold, int)
    free = ~problem.fixed
    ll, g, B = problem.evaluate(U)
    move = free[None, :] & (np.arange(p)[None, :] != hold[:, None])      # (n, p) columns each row fits
    if not move.any():
        return ll, U
    a = 0.5 * data.dof / bin_correlation()
    # Every row moves the same number m of columns (the free ones less the held one).
    cols = np.array([np.flatnonzero(r) for r in move])                     # (n, m)
    m = cols.shape[1]
    rr = np.arange(n)[:, None]
    active = np.ones(n, bool)          # rows still improving; converged rows cost nothing
    for _ in range(iterations):
        A = np.flatnonzero(active)
        na, ra, ca = A.size, np.arange(A.size)[:, None], cols[A]
        # Jacobians of the active rows in one batch: rows × (+h, −h) × m columns.
        up = np.repeat(U[A][:, None, None, :], 2, axis=1).repeat(m, axis=2)    # (na, 2, m, p)
        mi = np.arange(m)[None, :]
        up[ra, 0, mi, ca] = np.minimum(U[A][ra, ca] + FD_STEP, 1.0)
        up[ra, 1, mi, ca] = np.maximum(U[A][ra, ca] - FD_STEP, 0.0)
        _, _, Bp = problem.evaluate(up.reshape(-1, p))
        Bp = Bp.reshape((na, 2, m) + Bp.shape[1:])
        du = up[ra, 0, mi, ca] - up[ra, 1, mi, ca]                          # (na, m)
        S = problem.model.spectra(g[A], B[A])                                # (na, nc, nb)
        gS = (g[A, None, None] / S)[:, None]
        J = gS * (Bp[:, 0] - Bp[:, 1]) / du[:, :, None, None]               # (na, m, nc, nb): g ∂B/∂u / S
        J = np.concatenate([J, gS * B[A][:, None]], axis=1)                  # + ln g column: gB/S
        J = np.where(np.isfinite(J), J, 0.0)
        I = a * np.einsum("cb,nicb,njcb->nij", data.weight, J, J)
        s = a * np.einsum("cb,ncb,nicb->ni", data.weight, data.psd / S - 1.0, J)
        I = I + (1e-9 * np.einsum("nii->ni", I) + 1e-300)[:, :, None] * np.eye(m + 1)
        step = np.zeros((na, p))
        step[ra, ca] = np.linalg.solve(I, s[..., None])[..., 0][:, :m]
        lengths = np.array([1.0, 0.5, 0.25])
        cand = np.clip(U[A][:, None, :] + lengths[None, :, None] * step[:, None, :], 0.0, 1.0)   # (na, 3, p)
        cll, cg, cB = problem.evaluate(cand.reshape(-1, p))
        cll = cll.reshape(na, lengths.size)
        j = np.argmax(cll, axis=1)
        best = cll[np.arange(na), j]
        gain = np.where(best > ll[A], best - ll[A], 0.0)
        up_rows = np.flatnonzero(gain > 0)
        k = up_rows * lengths.size + j[up_rows]
        rows = A[up_rows]
        U[rows], ll[rows], g[rows], B[rows] = cand.reshape(-1, p)[k], best[up_rows], cg[k], cB[k]
        active[A[gain < TOL_LOGLIK]] = False
        if not active.any():
            break
    return ll, U
