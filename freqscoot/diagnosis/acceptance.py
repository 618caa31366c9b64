"""Stage 4 of the diagnosis: which candidate extension is accepted.

Each candidate is scored by the drop in misfit it buys, in independent-bin chi-square
units, less the Bayesian information criterion's price ``k·ln(n_eff)`` of its k
parameters (``n_eff`` = independent bins). The best candidate with a positive score
is then refitted on the first half of the record and must also lower the misfit on
the second half (split-half check); else the next best is tried. An accepted finding whose
check fails when the record is split at 40 % or 60 % instead is marked marginal
(:func:`split_robustness`).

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
from .road_level import Context, bin_ratios, speed_ratios
from ..spectra.welch import segment_length
from .spectra import measured_spectra


@dataclass(frozen=True)
class Record:
    """A run's time record: ``channels`` {location: (n,)} [m/s²], ``sample_rate_hz`` [Hz] and
    the other axes ``axes`` {name: (n,)} (triaxial ``<location>_x/_y/_z`` [m/s²], gyro
    ``<location>_gyro_*`` [rad/s]) where the run has them, and ``segments``, the
    ``[start, stop)`` ranges of its gap-free pieces (empty: one piece). ``speed_m_s``
    (n,) [m/s]: the speed at every sample, from a speed trace (None: one steady speed),
    for the line test's order tracking; ``wheel_tolerance`` [-]: the relative uncertainty
    of the true wheel rotation frequency about v/(πD) the line test searches (None: the
    default of :data:`freqscoot.diagnosis.causes.lines.WHEEL_UNCERTAINTY`); ``speed_tolerance`` [-]:
    the relative error the logged speed may have, which the speed scan covers (None: a
    speedometer's, :data:`freqscoot.diagnosis.causes.calibration.SPEED_RANGE`)."""

    channels: dict
    sample_rate_hz: float
    axes: dict = field(default_factory=dict)
    segments: tuple = ()
    speed_m_s: np.ndarray | None = None
    wheel_tolerance: float | None = None
    speed_tolerance: float | None = None

    @property
    def segment_ranges(self) -> tuple:
        """``[start, stop)`` ranges of the gap-free pieces (the whole record if none given)."""
        return tuple(self.segments) or ((0, len(next(iter(self.channels.values())))),)


def _half_ratios(part, speed, ratios):
    """A half's own speed bins ``(v_k / v̄, w_k)``, v̄ the whole record's mean speed (the state's):
    the half's Welch spectrum is a mixture over the speeds of that half, not of the record.
    Without a per-sample speed, the record's ``ratios``."""
    if speed is None or part.speed_m_s is None:
        return ratios
    return bin_ratios(part.speed_m_s, float(np.mean(speed)))


def _middle(ranges, n: int, window: int, fraction: float = 0.5) -> int:
    """The sample before which ``fraction`` of the data the spectra use lies: the samples of the
    gap-free pieces that hold a Welch window of ``window`` samples (the pooled Welch skips shorter
    ones), so pieces too short to be used do not move the split (``n // 2`` for one piece at 0.5;
    all pieces if none is long enough)."""
    used = [(a, b) for a, b in ranges if b - a >= window] or list(ranges) or [(0, n)]
    total, before = sum(b - a for a, b in used), 0
    half = total // 2 if fraction == 0.5 else int(round(fraction * total))
    for a, b in used:
        if before + (b - a) >= half:
            return a + half - before
        before += b - a
    return n // 2


#: Where else the record is split to tell whether an accepted finding is robust to the split
#: (:func:`split_robustness`): 40 % and 60 %, either side of the check's own 50 %.
OTHER_SPLITS = (0.4, 0.6)


def halves(run, band, resolution_hz, cache, speed_bins=None, fraction: float = 0.5):
    """Contexts of the first and second half of the record, or None if a half is too short.

    ``fraction`` [-]: the share of the used data in the first "half" (0.5: halves)."""
    n = len(next(iter(run.channels.values())))
    ranges = getattr(run, "segment_ranges", None) or ((0, n),)
    axes = getattr(run, "axes", None) or {}
    ratios = speed_ratios(run) if speed_bins is None else speed_bins
    mid = _middle(ranges, n, segment_length(run.sample_rate_hz, resolution_hz), fraction)
    # Each half keeps the gap-free segments (cut at the middle sample), for the pooled Welch.
    cuts = [(slice(0, mid), [(a, min(b, mid)) for a, b in ranges if a < mid]),
            (slice(mid, n), [(max(a, mid) - mid, b - mid) for a, b in ranges if b > mid])]
    speed = getattr(run, "speed_m_s", None)
    parts = [Record({c: x[sl] for c, x in run.channels.items()}, run.sample_rate_hz,
                    {c: x[sl] for c, x in axes.items()}, tuple(seg), None if speed is None else speed[sl],
                    getattr(run, "wheel_tolerance", None), getattr(run, "speed_tolerance", None))
             for sl, seg in cuts]
    try:
        return tuple(Context(measured_spectra(p.channels, p.sample_rate_hz, band=band, resolution_hz=resolution_hz,
                                              segments=p.segments), cache, p, _half_ratios(p, speed, ratios))
                     for p in parts)
    except FreqscootError:
        return None


#: Relative size [-] of a held-out misfit change below which it is no change: float64 rounding of
#: a chi-square summed over some 10³ bins is ~1e-13 of it, one independent bin's worth ~1e-4.
#: Without it an extension that the refit on half A left as the model was (a road cut-off placed
#: beyond the band) passed on a held-out "gain" of 4.5e-13 and failed on -0.0 when the split moved
#: by 1 % of the record (a parked scooter's clips, docs/diagnosis.md).
HOLDOUT_ROUNDING = 1e-9


def holdout_gain(cand, halves, state: ModelState):
    """Fit candidate ``cand``'s extension on half A; misfit drop on half B (positive = generalises), or None.

    A drop within :data:`HOLDOUT_ROUNDING` of half B's misfit is returned as 0.0 (no change, which
    does not generalise anything).

    The cause is fitted on A afresh, detector included, unless the candidate carries a
    ``refit``: then its detected structure (channels, terms) is refitted on A without the
    detector's gate. That is for a detector with its own false-alarm design on the whole
    record: a half has half the degrees of freedom, so asking the detection again on A
    would test a weak effect at about 1/√2 of its z and miss it, where the question of
    the split-half check is only whether what was found on the record predicts half B.
    """
    if halves is None:
        return None
    A, B = halves
    fit = cand.refit or CAUSES[cand.cause]
    cand = fit(A, A.fit_level(state))
    if cand is None:
        return -np.inf
    before = B.chi2(B.fit_level(state))
    gain = before - B.chi2(B.fit_level(cand.state))
    return 0.0 if abs(gain) <= HOLDOUT_ROUNDING * abs(before) else gain


def split_robustness(cand, other_halves, state: ModelState) -> dict:
    """The split-half check of an accepted candidate repeated at the :data:`OTHER_SPLITS`:
    ``{"holdout_delta_chi2_other_splits": {fraction: Δχ² or None}, "split_robust": bool or None}``.

    ``other_halves`` {fraction: halves or None} (:func:`halves`). A finding is split-robust when
    its extension, fitted on the first part, also lowers the misfit of the rest at every split
    (Δχ² None where no split could be made, −∞ where the cause finds nothing on the first part;
    ``split_robust`` None when no split could be made at all). On 22 real rides about a quarter
    of the findings came and went as the one split moved between 40 and 60 % of the record
    (docs/diagnosis.md, "Marginal findings"): their held-out gain is near zero, so whether they
    pass is the split's chance, not the data's verdict. A finding that is not split-robust is
    reported as *marginal*; it stays accepted.
    """
    gains = {f"{fr:g}": holdout_gain(cand, h, state) for fr, h in other_halves.items()}
    known = [g for g in gains.values() if g is not None]
    return {"holdout_delta_chi2_other_splits": gains,
            "split_robust": bool(all(g > 0 for g in known)) if known else None}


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
        ho = holdout_gain(cand, halves, state)
        if ho is not None and not ho > 0:
            continue
        return score, d, cand, ho
    return None
