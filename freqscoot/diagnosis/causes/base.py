"""What every cause shares: the :class:`Candidate` contract and small fitting helpers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import minimize_scalar

from ..expected import ModelState
from ..road_level import Context
from ..spectra import BIN_CORRELATION

_DB = 10.0 / np.log(10.0)


@dataclass(frozen=True, eq=False)
class Candidate:
    """A fitted extension, not yet accepted."""

    cause: str
    extension: str
    state: ModelState
    parameters: dict
    channels: tuple
    frequency_hz: float | None
    n_params: int
    evidence: dict = field(default_factory=dict)
    #: ``refit(ctx, state) -> Candidate | None``: the same extension (its channels and terms)
    #: fitted on another record without its detector's gate, for the split-half check
    #: (:func:`freqscoot.diagnosis.acceptance.holdout_gain`); None: the cause is run afresh.
    refit: Callable | None = field(default=None, repr=False)


def _chi2_per_channel(ctx: Context, state: ModelState) -> np.ndarray:
    r = ctx.residual(state)
    return np.sum(ctx.weight * r ** 2, axis=1) / ctx.var / BIN_CORRELATION


def _helped(ctx: Context, before: ModelState, after: ModelState) -> tuple:
    """Channels whose own chi-square drops by more than the BIC cost of one parameter.

    ``before`` is taken at ``after``'s road level: the level is shared by all channels,
    so re-fitting it moves every channel and would credit the extension with all of them.
    """
    before = before.with_(log_gd=after.log_gd)
    d = _chi2_per_channel(ctx, before) - _chi2_per_channel(ctx, after)
    return tuple(c for c, x in zip(ctx.channels, d) if x > np.log(ctx.n_eff))


def _scan(objective, grid):
    """Minimise a 1-D objective: evaluate on ``grid``, then bounded Brent between the best's neighbours."""
    vals = np.array([objective(x) for x in grid])
    i = int(np.argmin(vals))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    if hi > lo:
        res = minimize_scalar(objective, bounds=(lo, hi), method="bounded", options={"xatol": 1e-4 * max(abs(grid[i]), 1e-9), "maxiter": 25})
        if res.fun < vals[i]:
            return float(res.x), float(res.fun)
    return float(grid[i]), float(vals[i])
