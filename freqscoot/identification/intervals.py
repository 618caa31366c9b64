"""95 % intervals from the likelihood's curvature, and which parameters the data identify.

Intervals are Wald intervals ``θ̂ ± z·σ`` (``z = Φ⁻¹(0.975) = 1.96``). The likelihood
(:mod:`.likelihood`) treats the channels as independent; they are not — one road drives
them all, so every channel sees the same realised road spectrum, and in channel ratios
that randomness cancels. The Whittle sum over channels is therefore a composite
(independence) likelihood, and its covariance is the sandwich (Godambe) form
(Varin, Reid & Firth 2011, *Statistica Sinica* 21:5-42)::

    cov(θ̂) = H⁻¹ V H⁻¹,
    H = (ν/2) Σ_b Σ_c w J_cbᵀ J_cb                        (the Fisher information per bin),
    V = (ν/2)² · c_e · Σ_b J_bᵀ Σ_e(b) J_b               (the variance of the score),

with ``J = ∂ln S/∂(θ, ln G_d(n0))`` at the estimate, ``Σ_e(b)`` the (n_channels ×
n_channels) covariance of the normalised residuals ``Ŝ/S − 1`` pooled over a moving
window of bins (:func:`residual_covariance`), and ``c_e`` their correlation length along
frequency in bins, never below the 50 %-overlap Hann estimator's own
``c = 1 + 2(ρ₁² + ρ₂²)`` = 1.94 (:func:`residual_correlation_length`). For independent
channels with χ²_ν scatter and a right model, ``Σ_e = (2/ν)·I``, ``c_e = c`` and the
sandwich reduces to the bin-correlation-corrected inverse information
``(c/(ν/2))·(Σ JᵀJ)⁻¹``; with a common road it is smaller for parameters seen in channel
ratios and the same for the rest; misfit the free parameters cannot absorb inflates
``Σ_e`` and, being smooth over many bins, ``c_e``, and widens every interval. The road level is always a free parameter of
``J``, so the intervals carry its uncertainty. Chosen over profile-likelihood intervals
because one batched Jacobian gives every interval and the correlations that confounding
is judged on; the coverage this gives is measured, not assumed
(``tests/test_identification.py``, docs/identification.md).

A parameter is **unidentifiable** — reported without a number — when

* its information is zero (the outputs in the band do not depend on it);
* its interval covers both bounds: then even moving it across its whole range changes
  the fit by less than the 95 % criterion — the curvature is below what the data resolve;
* it is confounded: its correlation with another free parameter (or the road level)
  is at least :data:`CONFOUNDED` in magnitude, i.e. the information matrix is near-
  singular in their plane (condition number of the pair ≥ (1 + r)/(1 − r) ≈ 200), and the
  data fix only a combination of the two;
* the data place it beyond a bound (:func:`beyond_bounds`): no value within the bounds is
  inside the 95 % confidence set, so a number inside them would be the bound's, not the
  data's.

An interval that crosses one bound is clipped to it.

Two additions for a scooter the model is not: a model-discrepancy term in ``V``
(:mod:`.discrepancy`, optional), and profiles traced across the box for a parameter
confounded with a nuisance parameter (:func:`profile_intervals`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from .discrepancy import Discrepancy, fit_discrepancy, score_variance
from .likelihood import bin_correlation

#: Two-sided 95 % normal quantile.
Z95 = float(norm.ppf(0.975))
#: |correlation| at or above which two parameters are confounded [-].
CONFOUNDED = 0.99
#: Relative information below which a parameter counts as having none: numerical noise
#: of central differences of a float64 model (step 1e-3) is ~1e-10 relative.
ZERO_INFORMATION = 1e-12


@dataclass(frozen=True)
class Uncertainty:
    """Per free parameter (in the order given): σ in unit-box units, identifiable, reason, correlations."""

    sigma_u: np.ndarray          #: (p,) standard error in the unit box [-], inf where none
    identifiable: np.ndarray     #: (p,) bool
    reasons: tuple               #: (p,) str, "" when identifiable
    correlation: np.ndarray      #: (p + 1, p + 1) correlations of (free parameters, ln g); NaN where undefined
    sigma_naive_u: np.ndarray    #: (p,) σ from the likelihood's own curvature, (c·H⁻¹)^½ [-]
    correlation_length: float    #: c_e [bins] (:func:`residual_correlation_length`)
    hessian_inv: np.ndarray      #: H⁻¹ (q, q) of (free parameters, ln g); 0 where a parameter has no information
    discrepancy: Discrepancy | None = None   #: the fitted model-discrepancy GP (None: not used)


#: Half-width [bins] of the moving window the residual covariance is pooled over.
COVARIANCE_HALF_WIDTH = 10


def residual_covariance(data, S, half_width: int = COVARIANCE_HALF_WIDTH, residual=None) -> np.ndarray:
    """``Σ_e(b)`` (nb, nc, nc): covariance of the normalised residuals ``Ŝ/S − 1`` [-].

    Pooled over a moving window of ``2·half_width + 1`` bins (weights √(w_c w_c')), so it
    follows how the channels' correlation changes along the band (it is near 1 where the
    road drives all channels alike, lower where a channel's own misfit or noise dominates).
    ``residual`` (nc, nb) replaces ``Ŝ/S − 1`` (the residual less the discrepancy's posterior mean).
    """
    r = data.psd / S - 1.0 if residual is None else residual
    sw = np.sqrt(data.weight)
    rw = sw * r
    outer = np.einsum("cb,db->bcd", rw, rw)
    norm = np.einsum("cb,db->bcd", sw, sw)
    k = np.ones(2 * half_width + 1)
    smooth = lambda x: np.apply_along_axis(lambda v: np.convolve(v, k, mode="same"), 0, x)  # noqa: E731
    return smooth(outer) / np.maximum(smooth(norm), 1e-300)


#: Largest lag [bins] of the residuals' correlation along frequency (Bartlett-tapered).
MAX_LAG_BINS = 32


def residual_correlation_length(data, S, max_lag: int = MAX_LAG_BINS, residual=None) -> float:
    """``c_e = 1 + 2 Σ_l (1 − l/(L+1))·ρ_e(l)`` [-]: the residuals' correlation length along frequency, in bins.

    ``ρ_e(l)`` is the lag-l autocorrelation of the normalised residuals ``Ŝ/S − 1``,
    pooled over channels (Bartlett's taper keeps the sum positive; Newey & West 1987).
    For a model that is right, ``ρ_e(l)`` is the Hann estimator's own ρ²_l and ``c_e`` ≈
    ``c`` = 1.94. Where the model misses the data smoothly over many bins (a structural
    difference the free parameters cannot absorb), the residuals are correlated over that
    width and ``c_e`` grows with it: fewer independent bins carry the information, and the
    intervals widen. The result is never below ``c``. ``residual`` as in :func:`residual_covariance`.
    """
    r = np.sqrt(data.weight) * (data.psd / S - 1.0 if residual is None else residual)
    r = r - r.mean(axis=1, keepdims=True)
    v = np.sum(r * r)
    L = min(max_lag, r.shape[1] // 4)
    rho = np.array([np.sum(r[:, l:] * r[:, :-l]) / v for l in range(1, L + 1)])
    c_e = 1.0 + 2.0 * np.sum((1.0 - np.arange(1, L + 1) / (L + 1)) * rho)
    return float(max(c_e, bin_correlation()))


def sandwich(data, J, S, disc=None) -> tuple[np.ndarray, np.ndarray]:
    """(H, V) of the module docstring for the Jacobian ``J`` (nc, nb, q) at the model spectra ``S``.

    With a fitted discrepancy ``disc`` (:func:`.discrepancy.fit_discrepancy`) the estimator-
    scatter part is computed from the residual less the discrepancy's posterior mean, and the
    discrepancy's own score variance (:func:`.discrepancy.score_variance`) is added.
    """
    a = 0.5 * data.dof
    w = data.weight
    H = a * np.einsum("cb,cbi,cbj->ij", w, J, J)
    Jw = np.sqrt(w)[..., None] * J
    r = None if disc is None else data.psd / S - 1.0 - disc.mean
    c_e = residual_correlation_length(data, S, residual=r)
    V = a * a * c_e * np.einsum("cbi,bcd,dbj->ij", Jw, residual_covariance(data, S, residual=r), Jw)
    if disc is not None:
        V = V + score_variance(data, J, disc)
    return H, V


def column_errors(I, V, labels, tested, partners=None) -> tuple:
    """Sandwich standard errors of the columns of ``(I, V)`` (q, q) (:func:`sandwich`, or a sum of
    them over independent records) and why a column is unidentifiable.

    ``labels`` (q,) the columns' names (for the reasons); ``tested`` (q,) bool the columns judged
    (not the road levels): one with no information (``I_kk`` at most :data:`ZERO_INFORMATION` of
    the largest) is dropped, and a kept one whose correlation with another column reaches
    :data:`CONFOUNDED` in magnitude is confounded with it (``partners`` (q,) bool, default all: the
    columns it is judged against). Returns ``(sd (q,), corr (q, q),
    Hinv (kept, kept), keep (q,) bool, reasons (q,) str)``: ``sd`` and ``corr`` NaN on dropped
    columns, ``Hinv`` the pseudo-inverse of ``I`` over the kept ones, ``reasons`` "" where the
    column is identified."""
    q = I.shape[0]
    keep = np.ones(q, bool)
    reasons = ["" for _ in range(q)]
    scale = np.max(np.diag(I))
    for k in np.flatnonzero(tested):
        if I[k, k] <= ZERO_INFORMATION * scale:
            keep[k] = False
            reasons[k] = "no information: the outputs in the band do not depend on it"
    cov = np.full((q, q), np.nan)
    sub = np.ix_(keep, keep)
    Hinv = np.linalg.pinv(I[sub], rcond=1e-14, hermitian=True)
    cov[sub] = Hinv @ V[sub] @ Hinv
    sd = np.sqrt(np.abs(np.diag(cov)))
    corr = cov / np.outer(sd, sd)
    judged = np.ones(q, bool) if partners is None else np.asarray(partners, bool)
    for k in np.flatnonzero(np.asarray(tested) & keep):
        r = np.where((np.arange(q) == k) | ~judged, 0.0, np.nan_to_num(corr[k]))
        m = int(np.argmax(np.abs(r)))
        if abs(r[m]) >= CONFOUNDED:
            reasons[k] = f"confounded with {labels[m]} (correlation {r[m]:+.3f})"
    return sd, corr, Hinv, keep, reasons


def uncertainty(data, J, S, u, names, fixed, discrepancy: bool = False) -> Uncertainty:
    """Standard errors and identifiability from the Jacobian ``J`` (nc, nb, p_free + 1).

    ``S`` (nc, nb) the model spectra at the estimate; ``u`` (p,) the estimate in the unit
    box; ``names`` the p parameter names; ``fixed`` (p,) mask of parameters not in ``J``
    (held fixed, already unidentifiable); ``discrepancy``: add the model-discrepancy term
    (:mod:`.discrepancy`).
    """
    p = len(names)
    free = np.flatnonzero(~np.asarray(fixed, bool))
    disc = fit_discrepancy(data, S) if discrepancy else None
    I, V = sandwich(data, J, S, disc)
    q = I.shape[0]
    label = [names[j] for j in free] + ["road level G_d(n0)"]
    sd, corr, Hinv, keep, why = column_errors(I, V, label, np.arange(q) < free.size)
    sigma = np.full(p, np.inf)
    reasons = ["" for _ in range(p)]
    for k, j in enumerate(free):
        reasons[j] = why[k]
        if keep[k]:
            sigma[j] = sd[k]
    for j in np.flatnonzero(np.asarray(fixed, bool)):
        reasons[j] = reasons[j] or "held at the model value (unidentifiable)"
    full = np.full((p + 1, p + 1), np.nan)
    idx = list(free) + [p]
    full[np.ix_(idx, idx)] = corr
    ident = np.array([r == "" for r in reasons])
    naive = np.full(p, np.inf)
    naive[free[keep[:-1]]] = np.sqrt(np.diag(Hinv)[:-1] * bin_correlation())
    hinv = np.zeros((q, q))
    hinv[np.ix_(keep, keep)] = Hinv
    r = None if disc is None else data.psd / S - 1.0 - disc.mean
    return Uncertainty(sigma, ident, tuple(reasons), full, naive, residual_correlation_length(data, S, residual=r),
                       hinv, disc)


def beyond_bounds(data, fit, unc: Uncertainty, fixed) -> np.ndarray:
    """(p,) distance [sandwich σ] by which the 95 % confidence set lies beyond the nearer bound.

    The fit (:mod:`.fit`) is held inside the unit box, so where the likelihood keeps rising
    through a bound the estimate stops on it, and the profile interval about it (the region
    within the criterion of that constrained maximum, :func:`profile_intervals`) is a
    strip along the bound: "rider mass 40 kg [40, 51]" for a rider whom the model's legs
    cannot reproduce. Whether any value within the bounds is consistent with the data is
    asked of the unconstrained estimate instead, by one Newton step from the fit:
    ``ũ = û + I⁻¹ s`` (:func:`~.fit.score` and the information ``I = H/c`` of
    :func:`~.fit.information`, over the free parameters and ln G_d(n0): the fit's own Fisher
    scoring step, unprojected), with its sandwich σ. The value returned is
    ``max(−ũ, ũ − 1)/σ``: above :data:`Z95` the bound lies outside the Wald 95 % interval
    of the unconstrained estimate and the confidence set within the bounds is empty. For an
    interior maximum ``s ≈ 0`` and the value is the estimate's own distance to the bounds,
    negative. Parameters held fixed, or with no information, get −inf.

    Parameters
    ----------
    data : WelchData
    fit : FitResult
        The constrained maximum (``u``, ``S``, ``jacobian`` of (free parameters, ln g)).
    unc : Uncertainty
        Its :func:`uncertainty` (σ, H⁻¹).
    fixed : (p,) bool
        Parameters held, not in ``fit.jacobian``.
    """
    from .fit import score

    free = np.flatnonzero(~np.asarray(fixed, bool))
    # The fit's scoring step I⁻¹·s, with its information I = H/c (fit.information): H⁻¹·(c·s).
    step = unc.hessian_inv @ (bin_correlation() * score(data, fit.S, fit.jacobian))
    out = np.full(fit.u.size, -np.inf)
    for k, j in enumerate(free):
        sig = unc.sigma_u[j]
        if np.isfinite(sig) and sig > 0 and unc.hessian_inv[k, k] > 0:
            u1 = fit.u[j] + step[k]
            out[j] = max(-u1, u1 - 1.0) / sig
    return out


#: Profile grid: offsets from the estimate in units of the sandwich σ, each side.
PROFILE_OFFSETS = (1.0, 2.0, 3.0, 5.0, 8.0)
#: χ²₁ 95 % quantile.
CHI2_95 = Z95 ** 2


@dataclass(frozen=True)
class ProfileInterval:
    """A profile-likelihood interval in the unit box, and whether each end is a bound."""

    lo: float
    hi: float
    at_lower_bound: bool
    at_upper_bound: bool
    scale: float     #: λ = σ²_sandwich/σ²_naive, the composite-likelihood adjustment [-]

    @property
    def covers_box(self) -> bool:
        return self.at_lower_bound and self.at_upper_bound


#: Points of a profile traced across the whole box (a parameter confounded with a nuisance
#: parameter, whose local curvature says nothing about how far the ridge reaches) [-].
TRACE_POINTS = 17
#: Gauss-Newton iterations of a traced profile point (it starts off the ridge).
TRACE_ITERATIONS = 10


def profile_intervals(problem, fit, unc: Uncertainty, trace=()) -> dict:
    """Adjusted profile-likelihood 95 % intervals of the identifiable free parameters.

    For parameter i the profile ``ℓ_p(θ_i) = max over the other free parameters and the
    road level`` is evaluated on a grid of :data:`PROFILE_OFFSETS` sandwich standard errors
    either side of the estimate (clipped to the bounds), all grid points of all
    parameters refitted together in batches (:func:`~.fit.maximise_held`), each started on
    the likelihood's conditional-maximum line. The interval is
    ``{θ_i : 2(ℓ̂ − ℓ_p(θ_i)) ≤ λ_i·χ²₁,₀.₉₅}`` with ``λ_i = σ²_sandwich/σ²_naive``: the
    composite likelihood's deviance is ``λ·χ²₁``, not χ²₁ (Kent 1982, *Biometrika* 69:19-27;
    Varin, Reid & Firth 2011, sec. 2.3), so the interval has the sandwich's width where the
    likelihood is quadratic and follows the likelihood's asymmetry where it is not. Ends
    are found by linear interpolation of ``√(2Δℓ)`` between grid points; an end that is
    not reached before a bound is that bound.

    ``trace``: indices of parameters confounded with a nuisance parameter (a ridge the
    nuisance's bounds end, e.g. the speed against the wheelbase: the data fix v/p). Their
    profile is traced on :data:`TRACE_POINTS` points across the whole box instead, each
    refitted from the estimate, and the interval is the hull of the points inside the
    criterion, its ends interpolated as above.

    Returns
    -------
    dict
        index of the parameter -> :class:`ProfileInterval` (unit box).
    """
    from .fit import maximise_held

    p = fit.u.size
    free = np.flatnonzero(~problem.fixed)
    pos = {j: k for k, j in enumerate(free)}
    trace = [int(j) for j in trace]
    todo = [j for j in range(p) if unc.identifiable[j] and j not in trace]
    rows, meta = [], []
    offs = np.array(PROFILE_OFFSETS)
    for j in todo:
        s = unc.sigma_u[j]
        k = pos[j]
        slope = unc.hessian_inv[:, k] / unc.hessian_inv[k, k]              # conditional-maximum line
        for side in (-1.0, 1.0):
            uj = np.clip(fit.u[j] + side * offs * s, 0.0, 1.0)
            uj = uj[: int(np.searchsorted(np.abs(uj - fit.u[j]), np.abs(uj[-1] - fit.u[j]), "left")) + 1]
            for t, x in enumerate(uj):
                row = fit.u.copy()
                d = x - fit.u[j]
                for kk, jj in enumerate(free):
                    row[jj] = fit.u[jj] + slope[kk] * d
                row[j] = x
                rows.append(np.clip(row, 0.0, 1.0))
                meta.append((j, side, t, x))
    out = {}
    ll_hat = fit.loglik
    if rows:
        ll, _ = maximise_held(problem, np.array(rows), [m[0] for m in meta])
        ll_hat = max(ll_hat, float(np.max(ll)))
    traced = {}
    if trace:
        # Coarse trace across the box, then a fine one between the best coarse point's
        # neighbours (a ridge the other parameters break can have a narrow maximum).
        coarse = np.linspace(0.0, 1.0, TRACE_POINTS)
        h = coarse[1] - coarse[0]
        tll, _ = _trace(problem, fit.u, trace, [coarse] * len(trace))
        fine = [np.clip(coarse[int(np.argmax(tll[t]))] + np.linspace(-h, h, TRACE_POINTS), 0.0, 1.0)
                for t in range(len(trace))]
        fll, _ = _trace(problem, fit.u, trace, fine)
        for t, j in enumerate(trace):
            g = np.concatenate([coarse, fine[t]])
            l_ = np.concatenate([tll[t], fll[t]])
            o = np.argsort(g, kind="stable")
            traced[j] = (g[o], l_[o])
        ll_hat = max(ll_hat, float(np.max(tll)), float(np.max(fll)))
    for j in todo:
        lam = float((unc.sigma_u[j] / unc.sigma_naive_u[j]) ** 2)
        crit = lam * CHI2_95
        ends, at_bound = {}, {}
        for side in (-1.0, 1.0):
            pts = [(abs(m[3] - fit.u[j]), ll[i], m[3]) for i, m in enumerate(meta) if m[0] == j and m[1] == side]
            prev_d, prev_r = 0.0, 0.0
            ends[side], at_bound[side] = None, False
            for d, l_, x in pts:
                r = np.sqrt(max(2.0 * (ll_hat - l_), 0.0)) if np.isfinite(l_) else np.inf
                if r ** 2 >= crit:
                    rc = np.sqrt(crit)
                    frac = 1.0 if not np.isfinite(r) else (rc - prev_r) / max(r - prev_r, 1e-300)
                    ends[side] = fit.u[j] + side * (prev_d + frac * (d - prev_d))
                    break
                prev_d, prev_r = d, r
            if ends[side] is None:
                last = pts[-1][2] if pts else fit.u[j]
                ends[side] = last
                at_bound[side] = last <= 0.0 or last >= 1.0
        out[j] = ProfileInterval(float(ends[-1.0]), float(ends[1.0]), at_bound[-1.0], at_bound[1.0], lam)
    for j in trace:
        lam = float((unc.sigma_u[j] / unc.sigma_naive_u[j]) ** 2) if np.isfinite(unc.sigma_u[j]) else 1.0
        out[j] = profile_hull(*traced[j], ll_hat, lam * CHI2_95)
    return out


def _trace(problem, u_hat, trace, grids):
    """Profile log-likelihood of each parameter ``trace[t]`` held at ``grids[t]`` (unit box), all in one batch."""
    from .fit import maximise_held

    n = len(grids[0])
    rows = np.repeat(u_hat[None, :], len(trace) * n, axis=0)
    hold = np.repeat(trace, n)
    rows[np.arange(rows.shape[0]), hold] = np.concatenate(grids)
    ll, U = maximise_held(problem, rows, hold, iterations=TRACE_ITERATIONS)
    return ll.reshape(len(trace), n), U


def profile_hull(grid, ll, ll_hat, crit) -> ProfileInterval:
    """Hull of the profile points within ``crit``, ends interpolated in √(2Δℓ) toward the next point out.

    ``grid`` (n,) increasing parameter values (any scale; the ends are on it), ``ll`` (n,)
    the profile log-likelihood there [nepers], ``ll_hat`` its maximum, ``crit`` the deviance
    ``2(ℓ̂ − ℓ)`` an interval point may reach. An end at the first or last grid point is
    flagged as at a bound (callers put their bounds there). Used for the traced profiles
    here and for the diagnosis's calibration intervals.
    """
    r = np.where(np.isfinite(ll), np.sqrt(np.maximum(2.0 * (ll_hat - ll), 0.0)), np.inf)
    inside = np.flatnonzero(r ** 2 < crit)
    if not inside.size:                       # (ℓ̂ from elsewhere above every point: the best point alone)
        inside = np.array([int(np.argmin(r))])
    rc = np.sqrt(crit)
    i0, i1 = int(inside[0]), int(inside[-1])

    def end(i, step):
        k = i + step
        if k < 0 or k >= grid.size:
            return float(grid[i]), True
        frac = 1.0 if not np.isfinite(r[k]) else (rc - r[i]) / max(r[k] - r[i], 1e-300)
        return float(grid[i] + np.clip(frac, 0.0, 1.0) * (grid[k] - grid[i])), False

    lo, at_lo = end(i0, -1)
    hi, at_hi = end(i1, +1)
    return ProfileInterval(lo, hi, at_lo, at_hi, float(crit / CHI2_95))
