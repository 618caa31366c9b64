"""Stage 4 of the diagnosis: which candidate extension is accepted.

Each candidate is scored by the drop in misfit it buys, in independent-bin chi-square
units, less the Bayesian information criterion's price ``k·ln(n_eff)`` of its k
parameters (``n_eff`` = independent bins). The best candidate with a positive score
is then refitted on the first half of the record and must also lower the misfit on
the second half (split-half check); else the next best is tried.

Estimation noise alone lowers the chi-square of a k-parameter fit by about k, far less
than ``k·ln(n_eff)`` (≈ 7k for 4 channels × 200 bins), so runs the model explains get
no finding, and no threshold depends on the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import FreqscootError
from .causes import CAUSES
from .expected import ModelState
from .road_level import Context
from .spectra import measured_spectra


@dataclass(frozen=True)
class Record:
    """A run's time record: ``channels`` {location: (n,)} [m/s²], ``sample_rate_hz`` [Hz] and
    the other axes ``axes`` {name: (n,)} (triaxial ``<location>_x/_y/_z`` [m/s²], gyro
    ``<location>_gyro_*`` [rad/s]) where the run has them."""

    channels: dict
    sample_rate_hz: float
    axes: dict = field(default_factory=dict)


def halves(run, band, resolution_hz, cache):
    """Contexts of the first and second half of the record, or None if a half is too short."""
    n = len(next(iter(run.channels.values())))
    axes = getattr(run, "axes", None) or {}
    parts = [Record({c: x[: n // 2] for c, x in run.channels.items()}, run.sample_rate_hz,
                    {c: x[: n // 2] for c, x in axes.items()}),
             Record({c: x[n // 2:] for c, x in run.channels.items()}, run.sample_rate_hz,
                    {c: x[n // 2:] for c, x in axes.items()})]
    try:
        return tuple(Context(measured_spectra(p.channels, p.sample_rate_hz, band=band, resolution_hz=resolution_hz),
                             cache, p) for p in parts)
    except FreqscootError:
        return None


def holdout_gain(cause: str, halves, state: ModelState):
    """Fit ``cause`` on half A; misfit drop on half B (positive = generalises), or None."""
    if halves is None:
        return None
    A, B = halves
    cand = CAUSES[cause](A, A.fit_level(state))
    if cand is None:
        return -np.inf
    return B.chi2(B.fit_level(state)) - B.chi2(B.fit_level(cand.state))


def best_candidate(ctx: Context, state: ModelState, remaining, halves):
    """The accepted candidate of one round, ``(score, Δχ², Candidate, holdout Δχ²)``, or None.

    Every cause in ``remaining`` fits its extension to ``state``; candidates are ranked by
    ``Δχ² − k·ln(n_eff)`` and the best positive one that also passes the split-half check
    (``halves`` from :func:`halves`, None to skip it) is returned.
    """
    chi_now = ctx.chi2(state)
    penalty = np.log(ctx.n_eff)
    scored = []
    for name in remaining:
        cand = CAUSES[name](ctx, state)
        if cand is None:
            continue
        d = chi_now - ctx.chi2(cand.state)
        scored.append((d - cand.n_params * penalty, d, cand))
    scored.sort(key=lambda s: -s[0])
    for score, d, cand in scored:
        if score <= 0:
            break
        ho = holdout_gain(cand.cause, halves, state)
        if ho is not None and not ho > 0:
            continue
        return score, d, cand, ho
    return None
