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

import numpy as np

from ..errors import FreqscootError
from .causes import CAUSES
from .expected import ModelState
from .road_level import Context, speed_ratios
from .spectra import measured_spectra


def halves(run, band, resolution_hz, cache):
    """Contexts of the first and second half of the record, or None if a half is too short."""
    n = run.n_samples if hasattr(run, "n_samples") else len(run.time_s)
    ranges = getattr(run, "segment_ranges", ((0, n),))
    # Each half keeps the gap-free segments (cut at the middle sample), for the pooled Welch.
    first = [(a, min(b, n // 2)) for a, b in ranges if a < n // 2]
    second = [(max(a, n // 2) - n // 2, b - n // 2) for a, b in ranges if b > n // 2]
    try:
        a = measured_spectra({c: x[: n // 2] for c, x in run.channels.items()}, run.sample_rate_hz,
                             band=band, resolution_hz=resolution_hz, segments=first)
        b = measured_spectra({c: x[n // 2:] for c, x in run.channels.items()}, run.sample_rate_hz,
                             band=band, resolution_hz=resolution_hz, segments=second)
    except FreqscootError:
        return None
    return Context(a, cache, speed_ratios(run)), Context(b, cache, speed_ratios(run))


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
