"""Diagnosis: compare, try every cause, accept extensions on evidence, measure the gain.

Procedure
---------
1. The model at the run's operating point, road level ``G_d(n0)`` fitted
   (:mod:`freqscoot.diagnosis.compare`).
2. Every cause not yet accepted fits its extension to the current model
   (:mod:`freqscoot.diagnosis.causes`).
3. Each candidate is scored by the drop in misfit it buys, in independent-bin chi-square
   units, less the Bayesian information criterion's price ``k·ln(n_eff)`` of its k
   parameters (``n_eff`` = independent bins). The best candidate with a positive score
   is then refitted on the first half of the record and must also lower the misfit on
   the second half (split-half check); else the next best is tried.
4. The accepted extension becomes part of the model; repeat from 2 until nothing passes.

Estimation noise alone lowers the chi-square of a k-parameter fit by about k, far less
than ``k·ln(n_eff)`` (≈ 7k for 4 channels × 200 bins), so runs the model explains get
no finding, and no threshold depends on the run.

Gain figures
------------
The error figure is ``e = mean |10·log10(Ŝ/S_model)|`` [dB], df/f weighted, clipped at
30 dB (:func:`~freqscoot.diagnosis.compare.error_db`).

* ``gain_db`` (JSON top level): overall error before − after, full band, mean over all
  channels. An extension's ``gain_db``: the same on the finding's channels.
* The finding's gain, ``evidence.gain_db_finding_band`` (the issue-#4 figure): error
  before − after on the finding's channels over the *finding band*, the bins where the
  accepted extension itself changes the model by more than the upper half-width of the
  Welch estimate's 95 % chi-square interval, ``10·log10(χ²_{0.975,ν}/ν)`` (1.08 dB for a
  60 s record at 0.5 Hz). "Itself": the change ``10·log10(S_after/S_before)`` less its
  df/f-weighted median over all channels and bins, which is the shift of the shared road
  level (``evidence.road_level_shift_db``) that any extension's re-fit makes. The
  threshold depends on ν only, never on the run or the answer. ``finding_band_fraction``
  is the share of the finding's channel-bins in the band.
* ``evidence.gain_db_affected_band`` (kept for continuity): as above but the road-level
  shift is not removed, so a level shift > 1.08 dB puts the whole band in.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .causes import CAUSES, DESCRIPTIONS
from .compare import (BAND_HZ, CLIP_DB, RESOLUTION_HZ, Context, ModelState, measured_spectra, operating_config,
                      road_summary)
from ..errors import FreqscootError


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Result of :func:`diagnose`; :meth:`to_dict` is the JSON document."""

    context: Context
    state_before: ModelState
    state_after: ModelState
    error_before: dict
    error_after: dict
    findings: list
    extensions: list
    steps: list = field(default_factory=list)   #: [(Candidate, error dict after)] in acceptance order
    data_notes: tuple = ()                        #: what reading and checking the run did (offsets removed, …)

    @property
    def causes(self) -> list:
        return [f["cause"] for f in self.findings]

    def to_dict(self) -> dict:
        before = float(np.mean(list(self.error_before.values())))
        after = float(np.mean(list(self.error_after.values())))
        return _jsonable({
            "road": road_summary(self.state_after),
            "error_db": {"before": before, "after": after,
                         "per_channel": {c: {"before": self.error_before[c], "after": self.error_after[c]}
                                         for c in self.context.channels}},
            "gain_db": before - after,
            "findings": self.findings,
            "extensions": self.extensions,
            "band_hz": list(self.context.spectra.band),
            "config": str(self.state_before.config.source),
            "data_notes": list(self.data_notes),
            "operating_point": {"speed_kmh": float(self.state_before.config["speed_kmh"]),
                                "tire_pressure_bar": float(self.state_before.config["tire_pressure_bar"]),
                                "rider_mass_kg": float(self.state_before.config["rider_mass_kg"])},
        })


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def affected_band_gain_db(ctx: Context, before: ModelState, after: ModelState, channels) -> float:
    """Error gain [dB] over the bins the extension actually changes, on its channels.

    A bin counts as affected where the model moves by more than the half-width of the
    95 % chi-square interval of the Welch estimate; the gain there is the df/f-weighted
    mean of ``|r_before| − |r_after|`` (r the clipped residual in dB). This complements
    the full-band ``gain_db``, which dilutes a narrow effect (a line, a cut-off near the
    band's top) over the whole 1-100 Hz band.
    """
    from scipy.stats import chi2

    nu = ctx.spectra.dof
    half = 10 * np.log10(chi2.ppf(0.975, nu) / nu)
    Mb, Ma = ctx.evaluate(before), ctx.evaluate(after)
    rb, ra = np.abs(ctx.residual(before, Mb)), np.abs(ctx.residual(after, Ma))
    w = np.gradient(ctx.f) / ctx.f
    num = den = 0.0
    for c in channels:
        i = ctx.channels.index(c)
        sel = np.abs(10 * np.log10(np.maximum(Ma[i], 1e-300) / np.maximum(Mb[i], 1e-300))) > half
        num += np.sum(w[sel] * (rb[i, sel] - ra[i, sel]))
        den += np.sum(w[sel])
    return float(10 / np.log(10) * num / den) if den > 0 else 0.0


def finding_band_threshold_db(dof: float) -> float:
    """Per-bin threshold [dB] of the finding band: the upper half-width of the 95 % chi-square
    interval of a Welch estimate with ``dof`` degrees of freedom, ``10·log10(χ²_{0.975,ν}/ν)``
    (1.08 dB for ν = 108, a 60 s record at 0.5 Hz)."""
    from scipy.stats import chi2

    return float(10 * np.log10(chi2.ppf(0.975, dof) / dof))


def _weighted_median(x: np.ndarray, w: np.ndarray) -> float:
    o = np.argsort(x, kind="stable")
    c = np.cumsum(w[o])
    return float(x[o][min(int(np.searchsorted(c, 0.5 * c[-1])), x.size - 1)])


def finding_band_gain(ctx: Context, before: ModelState, after: ModelState, channels) -> dict:
    """The finding's gain [dB]: error before − error after over the finding band (module docstring).

    The model change is ``Δ_c(f) = 10·log10(S_after/S_before)`` [dB] (road level re-fitted,
    as accepted). Its common part, the df/f-weighted median of Δ over all channels and
    bins, is a pure road-level shift (``road_level_shift_db``); the finding band is where
    ``|Δ − shift|`` exceeds :func:`finding_band_threshold_db`, on the finding's channels.
    There the df/f-weighted mean of ``|e_before| − |e_after|`` is returned, e the clipped
    ``10·log10(Ŝ/S_model)`` of the error figure. ``fraction`` is the share of the finding's
    channel-bins in the band; ``gain_db`` is None if the band is empty. ``error_before_db``
    and ``error_after_db`` are the two errors over the band: the "before" error is the
    ceiling of any extension's gain there (the "after" error cannot go below zero, and a
    converged fit leaves the estimator's own scatter, ≈ 0.2 dB for ν ≈ 108).
    """
    thr = finding_band_threshold_db(ctx.spectra.dof)
    Mb, Ma = ctx.evaluate(before), ctx.evaluate(after)
    S = ctx.spectra.psd
    k = 10.0 ** (CLIP_DB / 10.0)

    def err(M):
        return np.abs(10 * np.log10(S / np.clip(M, S / k, S * k)))

    eb, ea = err(Mb), err(Ma)
    d = np.clip(10 * np.log10(np.maximum(Ma, 1e-300) / np.maximum(Mb, 1e-300)), -CLIP_DB, CLIP_DB)
    w = np.gradient(ctx.f) / ctx.f
    shift = _weighted_median(d.ravel(), np.broadcast_to(w, d.shape).ravel())
    nb = na = den = tot = 0.0
    for c in channels:
        i = ctx.channels.index(c)
        sel = np.abs(d[i] - shift) > thr
        nb += np.sum(w[sel] * eb[i, sel])
        na += np.sum(w[sel] * ea[i, sel])
        den += np.sum(w[sel])
        tot += np.sum(w)
    mean = (lambda x: float(x / den)) if den > 0 else (lambda x: None)
    return {"gain_db": mean(nb - na), "error_before_db": mean(nb), "error_after_db": mean(na),
            "fraction": float(den / tot) if tot > 0 else 0.0, "threshold_db": thr, "road_level_shift_db": shift}


def _halves(run, band, resolution_hz, cache):
    """Contexts of the first and second half of the record, or None if a half is too short."""
    n = run.n_samples if hasattr(run, "n_samples") else len(run.time_s)
    try:
        a = measured_spectra({c: x[: n // 2] for c, x in run.channels.items()}, run.sample_rate_hz,
                             band=band, resolution_hz=resolution_hz)
        b = measured_spectra({c: x[n // 2:] for c, x in run.channels.items()}, run.sample_rate_hz,
                             band=band, resolution_hz=resolution_hz)
    except FreqscootError:
        return None
    return Context(a, cache), Context(b, cache)


def _holdout(cause: str, halves, state: ModelState):
    """Fit ``cause`` on half A; misfit drop on half B (positive = generalises), or None."""
    if halves is None:
        return None
    A, B = halves
    cand = CAUSES[cause](A, A.fit_level(state))
    if cand is None:
        return -np.inf
    return B.chi2(B.fit_level(state)) - B.chi2(B.fit_level(cand.state))


def diagnose(run, config=None, *, band=BAND_HZ, resolution_hz=RESOLUTION_HZ, causes=None,
             max_rounds: int = 4, holdout: bool = True) -> Diagnosis:
    """Diagnose what the model gets wrong on a measured run (module docstring).

    Parameters
    ----------
    run : MeasuredRun
        Channels in m/s², operating point from the sidecar.
    config : str, Path or Config, optional
        Model case (default: the paper case nearest in tire pressure); speed, pressure
        and rider mass are taken from the run.
    band : (float, float)
        Trusted band [Hz] of the fits and of the error figure.
    resolution_hz : float
        Welch bin spacing [Hz].
    causes : sequence of str, optional
        Causes to try (default all of :data:`~freqscoot.diagnosis.causes.CAUSES`).
    max_rounds : int
        Most extensions accepted.
    holdout : bool
        Require the split-half check as well as the information criterion.
    """
    names = list(CAUSES) if causes is None else list(causes)
    for c in names:
        if c not in CAUSES:
            raise FreqscootError("causes", c, f"must be among {', '.join(CAUSES)}")
    cfg = operating_config(config, run)
    cache: dict = {}
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=band, resolution_hz=resolution_hz), cache)
    halves = _halves(run, band, resolution_hz, cache) if holdout else None
    state0 = ctx.initial_state(cfg)
    state = state0
    err0 = ctx.error_db(state0)
    err = err0
    penalty = np.log(ctx.n_eff)
    findings, extensions, steps = [], [], []
    remaining = list(names)
    for _ in range(max_rounds):
        chi_now = ctx.chi2(state)
        scored = []
        for name in remaining:
            cand = CAUSES[name](ctx, state)
            if cand is None:
                continue
            d = chi_now - ctx.chi2(cand.state)
            scored.append((d - cand.n_params * penalty, d, cand))
        scored.sort(key=lambda s: -s[0])
        accepted = None
        for score, d, cand in scored:
            if score <= 0:
                break
            ho = _holdout(cand.cause, halves, state)
            if ho is not None and not ho > 0:
                continue
            accepted = (score, d, cand, ho)
            break
        if accepted is None:
            break
        score, d, cand, ho = accepted
        new_err = ctx.error_db(cand.state)
        gains = {c: err[c] - new_err[c] for c in ctx.channels}
        local = affected_band_gain_db(ctx, state, cand.state, cand.channels)
        fb = finding_band_gain(ctx, state, cand.state, cand.channels)
        ev = dict(cand.evidence)
        ev.update({"delta_chi2": d, "bic_gain": score, "n_params": cand.n_params,
                   "holdout_delta_chi2": ho, "gain_db_per_channel": gains, "gain_db_affected_band": local,
                   "gain_db_finding_band": fb["gain_db"], "finding_band_fraction": fb["fraction"],
                   "finding_band_error_before_db": fb["error_before_db"],
                   "finding_band_error_after_db": fb["error_after_db"],
                   "finding_band_threshold_db": fb["threshold_db"], "road_level_shift_db": fb["road_level_shift_db"]})
        findings.append({"cause": cand.cause, "channels": list(cand.channels), "frequency_hz": cand.frequency_hz,
                         "evidence": ev, "description": DESCRIPTIONS[cand.cause]})
        extensions.append({"name": cand.extension, "cause": cand.cause, "parameters": cand.parameters,
                           "gain_db": float(np.mean([gains[c] for c in cand.channels]))})
        steps.append((cand, new_err))
        state, err = cand.state, new_err
        remaining.remove(cand.cause)
    return Diagnosis(ctx, state0, state, err0, err, findings, extensions, steps, tuple(getattr(run, "notes", ())))
