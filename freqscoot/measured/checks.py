"""Quality checks of a measured accelerometer run.

Each check is a public function on plain arrays, so it can be used on its own; the
reader (:func:`freqscoot.measured.io.read_run`) runs them all through
:func:`check_record`. A check either raises :class:`~freqscoot.errors.FreqscootError`
(one line naming the channel or field and the problem) when the data cannot give a
trustworthy spectrum, or returns human-readable notes when it could and the user
should still know what was found or changed.

========================================  ======  =========================================
finding                                   kind    rule
========================================  ======  =========================================
NaN / Inf / missing sample                error   any, in the time column or a channel
duplicate or backwards timestamp          error   any ``diff(t) <= 0``
non-uniform sampling                      error   a sample > ``MAX_TIMING_JITTER`` of an
                                                  interval off the uniform grid
sample rate vs sidecar                    error   relative mismatch > ``RATE_TOLERANCE``
                                          note    mismatch in (``RATE_EXACT``, tolerance]
constant channel                          error   max == min (dead or unplugged sensor)
clipping (flat tops at full scale)        error   > ``MAX_CLIPPED_FRACTION`` of samples
                                          note    any clipped sample below that
DC / gravity offset                       note    always removed; noted if
                                                  ``|mean| > OFFSET_NOTE_FRACTION * std``
column not mapped to a location           note    any
record too short for a resolution         error   shorter than one Welch segment
few Welch segments                        note    fewer than 8 segments
========================================  ======  =========================================

:func:`~freqscoot.measured.io.read_run` applies this table as it stands to a record with one
uniform clock and no missing sample. Real recordings are first made so (issue #9): NaN/Inf
runs and dropped samples become gaps between segments, non-uniform clocks are resampled
(:mod:`freqscoot.measured.clocks`); clipping and offsets are then checked as here.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, NamedTuple

import numpy as np
from scipy import stats

from freqscoot.errors import FreqscootError
from freqscoot.spectra.welch import DEFAULT_MIN_SEGMENTS, check_record_length, welch_dof

__all__ = [
    "STANDARD_GRAVITY",
    "MAX_TIMING_JITTER",
    "RATE_TOLERANCE",
    "RATE_EXACT",
    "CLIP_MIN_RUN",
    "MAX_CLIPPED_FRACTION",
    "MAX_ACCELERATION_M_S2",
    "check_magnitude",
    "OFFSET_NOTE_FRACTION",
    "CheckedRecord",
    "check_finite_samples",
    "check_monotonic_time",
    "check_uniform_sampling",
    "check_sample_rate",
    "find_flat_tops",
    "PILEUP_ALPHA",
    "check_clipping",
    "remove_offset",
    "check_unmapped_columns",
    "check_duration",
    "check_record",
]

#: Standard acceleration of gravity [m/s^2] (ISO 80000-3; CGPM 1901).
STANDARD_GRAVITY = 9.80665

#: Largest allowed distance of a timestamp from the uniform grid, as a fraction of the
#: sampling interval. Timing error ``dt`` turns a tone at ``f`` into noise of relative
#: level ``(2 pi f dt)**2``; 1 % of an interval keeps that below -30 dB up to Nyquist,
#: while a dropped or doubled sample (a whole interval) is caught. Timestamps printed
#: with 6 decimals at 1 kHz are off by <= 0.05 %.
MAX_TIMING_JITTER = 0.01

#: Largest relative disagreement between the sidecar's ``sample_rate_hz`` and the rate of
#: the time column. Beyond 1 % every frequency would be shifted by more than the model's
#: parameter uncertainty, and the two are more likely inconsistent (wrong file, ms vs s).
RATE_TOLERANCE = 0.01

#: Below this relative disagreement the two rates are the same number up to timestamp
#: rounding and the sidecar's exact nominal value is used without comment.
RATE_EXACT = 1e-4

#: A flat top is a run of at least this many consecutive samples equal to the channel's
#: maximum (or minimum). Two equal extreme samples happen by chance in quantised data;
#: three or more at the very extreme indicate a saturated sensor or ADC.
CLIP_MIN_RUN = 3

#: Clipped fraction above which the run is rejected. A Gaussian signal clipped on 0.1 %
#: of its samples is cut at 3.3 sigma: the peaks that dominate crest factor and the
#: fourth-power vibration dose value (ISO 2631-1) are already lost, and the clipping
#: harmonics fill the weak high-frequency end of the spectrum.
MAX_CLIPPED_FRACTION = 1e-3

#: Largest magnitude [m/s²] a sample may have: 1e7 m/s² ≈ 1e6 g, five times the range of the
#: largest shock accelerometers made (±200 000 g, e.g. Endevco 7270A-200K). A larger number is a
#: corrupt cell or a wrong unit, not a measurement; one such sample would dominate every
#: spectrum, and near 1e154 m/s² its square overflows float64 (the diagnosis then fails).
MAX_ACCELERATION_M_S2 = 1e7

#: The mean of every channel is removed; it is reported when larger than this fraction
#: of the channel's standard deviation (a level visible in a plot of the signal).
#: Acceleration has no physical mean on a ride (it is the change of velocity over the
#: record divided by its length), so a visible mean is gravity or sensor bias.
OFFSET_NOTE_FRACTION = 0.05

#: An offset within this fraction of ``STANDARD_GRAVITY`` is labelled "gravity"
#: (the axis of a sensor tilted by up to about 25 degrees from vertical).
GRAVITY_BAND = 0.1


class CheckedRecord(NamedTuple):
    """Output of :func:`check_record`: the data ready for analysis."""

    time_s: np.ndarray
    sample_rate_hz: float
    channels: dict[str, np.ndarray]
    notes: list[str]


def check_finite_samples(name: str, x: np.ndarray) -> list[str]:
    """Reject NaN, Inf and missing (unparseable) samples.

    Parameters
    ----------
    name : str
        Channel or column label used in the message.
    x : ndarray, shape (n,)
        Samples (any unit).

    Returns
    -------
    list of str
        Always empty (kept for a uniform check signature).

    Raises
    ------
    FreqscootError
        Naming the channel, the first bad sample index and the count.
    """
    bad = ~np.isfinite(x)
    if bad.any():
        first = int(np.argmax(bad))
        raise FreqscootError(
            name,
            f"{x[first]} at sample {first} (counted from 0)",
            f"samples must be finite numbers ({int(bad.sum())} NaN/Inf/missing/non-numeric in total)",
        )
    return []


def check_monotonic_time(time_s: np.ndarray, name: str = "time_s") -> list[str]:
    """Reject duplicate or backwards timestamps.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Timestamps [s], at least two.
    name : str, optional
        Column label used in the message.

    Raises
    ------
    FreqscootError
        At the first interval ``<= 0``.
    """
    if time_s.size < 2:
        raise FreqscootError(name, f"{time_s.size} sample(s)", "a run needs at least 2 samples")
    dt = np.diff(time_s)
    bad = dt <= 0
    if bad.any():
        # A backwards step is named first: in a clock with repeated stamps the first duplicate hid it.
        i = int(np.argmax(dt < 0)) if np.any(dt < 0) else int(np.argmax(bad))
        what = "duplicate timestamp" if dt[i] == 0 else "timestamp goes backwards"
        raise FreqscootError(
            name,
            f"{float(time_s[i + 1]):.9g} s at sample {i + 1} (counted from 0) after {float(time_s[i]):.9g} s",
            f"time must increase strictly ({what}; {int(bad.sum())} such interval(s))",
        )
    return []


def check_uniform_sampling(
    time_s: np.ndarray, name: str = "time_s", *, max_jitter: float = MAX_TIMING_JITTER
) -> list[str]:
    """Reject timestamps that stray from a uniform grid.

    Each timestamp is compared with the grid ``t0 + i * T / (n - 1)`` through the first
    and last one, in units of the mean interval. Measuring distance from the grid, not
    interval-to-interval scatter, is what matters for an FFT (the sampling instant), it
    does not double-count one late sample, and a constant clock-rate error is not
    jitter (that is :func:`check_sample_rate`'s business).

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing timestamps [s].
    name : str, optional
        Column label used in the message.
    max_jitter : float, optional
        Allowed distance from the grid as a fraction of one interval.

    Raises
    ------
    FreqscootError
        With the first offending sample, its offset and the largest interval.
    """
    n = time_s.size
    interval = (time_s[-1] - time_s[0]) / (n - 1)
    offset = np.abs(time_s - (time_s[0] + interval * np.arange(n))) / interval
    # Report the worst sample: with a grid through the end points a dropped sample shows
    # up as a growing offset that peaks at the gap, not where it first exceeds the limit.
    i = int(np.argmax(offset))
    if offset[i] > max_jitter:
        dt = np.diff(time_s)
        j = int(np.argmax(np.abs(dt - interval)))
        raise FreqscootError(
            name,
            f"{float(time_s[i]):.9g} s at sample {i} (counted from 0)",
            f"sampling must be uniform: {offset[i]:.3g} interval(s) off the grid (allowed {max_jitter:g}); "
            f"most irregular interval {dt[j]:.6g} s at sample {j + 1}, mean {interval:.6g} s -- "
            "dropped samples or a jittery clock; resample first",
        )
    return []


def check_sample_rate(
    time_s: np.ndarray,
    declared_hz: float | None,
    name: str = "time_s",
    *,
    tolerance: float = RATE_TOLERANCE,
) -> tuple[float, list[str]]:
    """Sample rate of a record, checked against the one declared in the sidecar.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Uniform timestamps [s].
    declared_hz : float or None
        ``sample_rate_hz`` from the sidecar [Hz], if any.
    name : str, optional
        Time column label used in messages.
    tolerance : float, optional
        Largest accepted relative disagreement.

    Returns
    -------
    sample_rate_hz : float
        The declared rate when it agrees within ``RATE_EXACT`` (timestamp rounding);
        otherwise the rate of the time column, ``(n - 1) / (t[-1] - t[0])`` [Hz].
    notes : list of str
        A note when the declared rate was overruled by the time column.

    Raises
    ------
    FreqscootError
        Naming ``sample_rate_hz`` when the disagreement exceeds ``tolerance``.
    """
    measured = (time_s.size - 1) / (time_s[-1] - time_s[0])
    if declared_hz is None:
        return float(measured), []
    mismatch = abs(measured / declared_hz - 1)
    if mismatch <= RATE_EXACT:
        return float(declared_hz), []
    if mismatch > tolerance:
        raise FreqscootError(
            "sample_rate_hz",
            declared_hz,
            f"disagrees with the {name} column ({measured:.6g} Hz from {time_s.size} samples over "
            f"{time_s[-1] - time_s[0]:.6g} s, {mismatch:.2%} off, allowed {tolerance:.0%}); fix the time column or leave "
            "sample_rate_hz out of the sidecar (the time column then gives the rate)",
        )
    return float(measured), [
        f"sample_rate_hz: sidecar says {declared_hz:g} Hz, {name} gives {measured:.6g} Hz ({mismatch:.2%}); using {name}"
    ]


def _runs(mask: np.ndarray, min_run: int) -> tuple[int, int]:
    """Number of True-runs of length >= ``min_run`` in ``mask`` and their total length."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    lengths = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    long = lengths[lengths >= min_run]
    return int(long.size), int(long.sum())


#: One-sided level [-] of the pile-up test of :func:`find_flat_tops`: an unsaturated signal's
#: tail thins outwards, so its extreme value holds no more samples than the nearest value
#: inside it (in expectation; about one each for continuous values), and the extreme's share
#: of the two is binomial with p ≤ 1/2. A share that p = 1/2 makes this unlikely is a pile-up
#: at a limit: a saturated sensor or ADC, whatever the length of its excursions (at 2 kHz,
#: clipped excursions of a hub sensor are mostly one or two samples long, which the run rule
#: misses). Small, so quantised data with a few equal peak codes never trip it.
PILEUP_ALPHA = 1e-6


def find_flat_tops(x: np.ndarray, *, min_run: int = CLIP_MIN_RUN) -> dict[str, tuple[float, int, int]]:
    """Flat tops at the extremes of a signal, the signature of clipping.

    A sample at the channel's maximum (or minimum) counts as clipped when it lies in a run
    of at least ``min_run`` equal samples, or — a pile-up at the limit — when the extreme
    value holds significantly more samples than the nearest value inside it (binomial test
    at :data:`PILEUP_ALPHA`); then every sample at the extreme counts.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Finite samples (any unit).
    min_run : int, optional
        Minimum number of consecutive samples exactly equal to the extreme.

    Returns
    -------
    dict
        ``{"max": (value, n_runs, n_samples), "min": (value, n_runs, n_samples)}``:
        the extreme value, the number of clipped runs (excursions) at it and the samples they cover.
    """
    from scipy.stats import binom

    out = {}
    for side, value in (("max", x.max()), ("min", x.min())):
        at = x == value
        n_runs, n_samples = _runs(at, min_run)
        n_e = int(np.count_nonzero(at))
        inner = x[~at]
        if inner.size and n_e >= min_run:
            nearest = inner.max() if side == "max" else inner.min()
            n_a = int(np.count_nonzero(x == nearest))
            if binom.sf(n_e - 1, n_e + n_a, 0.5) < PILEUP_ALPHA:
                n_runs, n_samples = _runs(at, 1)
        out[side] = (float(value), n_runs, n_samples)
    return out


def check_clipping(
    name: str,
    x: np.ndarray,
    *,
    min_run: int = CLIP_MIN_RUN,
    max_fraction: float = MAX_CLIPPED_FRACTION,
    unit: str = "m/s²",
) -> list[str]:
    """Detect a saturated sensor from flat tops at the channel's max/min.

    A sample counts as clipped when it lies in a run of ``min_run`` or more consecutive
    samples exactly equal to the channel's maximum or minimum, or when samples pile up at
    that extreme (:func:`find_flat_tops`): a sensor or ADC at full scale repeats its limit,
    while an unsaturated random signal reaches its extreme once.
    The full scale itself is rarely known, so the extremes of the record stand in for it.
    The rule relies on oversampling (signal bandwidth well below ``fs/2``, as after any
    anti-alias filter), so that a saturated excursion spans several samples; clipping of
    a signal that is white up to Nyquist yields single-sample tops it cannot tell from
    peaks.

    Parameters
    ----------
    name : str
        Channel label used in messages.
    x : ndarray, shape (n,)
        Finite samples [unit].
    min_run : int, optional
        Minimum flat-run length [samples].
    max_fraction : float, optional
        Clipped fraction above which the channel is rejected.
    unit : str, optional
        Unit printed with the clipping levels.

    Returns
    -------
    list of str
        A note ("possible clipping ...") when some but at most ``max_fraction`` of the
        samples are clipped.

    Raises
    ------
    FreqscootError
        If the channel is constant, or more than ``max_fraction`` is clipped.
    """
    tops = find_flat_tops(x, min_run=min_run)
    hi, lo = tops["max"][0], tops["min"][0]
    if hi == lo:
        raise FreqscootError(name, f"constant {hi:g} {unit}", "signal must vary (dead or disconnected sensor?)")
    n_runs = tops["max"][1] + tops["min"][1]
    n_clipped = tops["max"][2] + tops["min"][2]
    if n_clipped == 0:
        return []
    fraction = n_clipped / x.size
    levels = (f"excursion(s) at the channel max {hi:+.4g} / min {lo:+.4g} {unit} (flat runs of >= {min_run} "
              "samples, or a pile-up of samples at the limit)")
    if fraction > max_fraction:
        raise FreqscootError(
            name,
            f"{fraction:.3%} clipped",
            f"at most {max_fraction:.3%} of samples may be clipped ({n_clipped} samples in {n_runs} {levels}); "
            "the sensor saturated -- re-measure with a larger range",
        )
    return [f"{name}: possible clipping, {n_clipped} samples ({fraction:.3%}) in {n_runs} {levels}"]


def remove_offset(name: str, x: np.ndarray, *, unit: str = "m/s²") -> tuple[np.ndarray, list[str]]:
    """Remove the mean of a channel (gravity, sensor bias) and report it if visible.

    Parameters
    ----------
    name : str
        Channel label used in the note.
    x : ndarray, shape (n,)
        Samples [m/s^2].
    unit : str, optional
        Unit printed with the offset.

    Returns
    -------
    centred : ndarray, shape (n,)
        ``x - mean(x)`` [m/s^2] (a new array).
    notes : list of str
        E.g. ``"deck: removed DC offset of 9.79 m/s² (gravity)"`` when
        ``|mean| > OFFSET_NOTE_FRACTION * std``; labelled "gravity" when ``|mean|`` is
        within ``GRAVITY_BAND`` of standard gravity, else "sensor offset".
    """
    mean = float(np.mean(x))
    centred = x - mean
    if abs(mean) <= OFFSET_NOTE_FRACTION * float(np.std(centred)):
        return centred, []
    cause = "gravity" if abs(abs(mean) - STANDARD_GRAVITY) <= GRAVITY_BAND * STANDARD_GRAVITY else "sensor offset"
    return centred, [f"{name}: removed DC offset of {mean:.3g} {unit} ({cause})"]


def check_unmapped_columns(columns: Iterable[str], used: Iterable[str]) -> list[str]:
    """Note data columns that are neither the time column nor mapped to a location.

    Parameters
    ----------
    columns : iterable of str
        All column (or variable/channel) names of the data file.
    used : iterable of str
        The names that were used (time column and mapped channels).

    Returns
    -------
    list of str
        One note listing the ignored columns, or nothing.
    """
    used = set(used)
    unmapped = [c for c in columns if c not in used]
    if not unmapped:
        return []
    names = ", ".join(repr(c) for c in unmapped)
    return [f"ignored column(s) not mapped to a location: {names} (map them in the sidecar's [channels] table)"]


def check_duration(run: Any, resolution_hz: float, *, window: Any = "hann", overlap: float = 0.5) -> list[str]:
    """Check that a run is long enough for a Welch PSD at ``resolution_hz``.

    Parameters
    ----------
    run : MeasuredRun
        Any object with ``time_s`` (ndarray [s]) and ``sample_rate_hz`` [Hz].
    resolution_hz : float
        Requested bin spacing [Hz] (see :func:`freqscoot.spectra.welch.segment_length`).
    window, overlap
        As for :func:`freqscoot.spectra.welch.welch_psd`.

    Returns
    -------
    list of str
        A note when fewer than 8 segments fit, with the degrees of freedom and the
        width of the 95 % interval, since such a spectrum is very noisy.

    Raises
    ------
    FreqscootError
        Naming ``resolution_hz``, its value and the minimum duration needed when the
        record is shorter than one segment.
    """
    n = int(np.asarray(run.time_s).size)
    nperseg = check_record_length(n, run.sample_rate_hz, resolution_hz=resolution_hz)
    noverlap = min(int(round(overlap * nperseg)), nperseg - 1)
    n_segments = (n - noverlap) // (nperseg - noverlap)
    if n_segments >= DEFAULT_MIN_SEGMENTS:
        return []
    nu = welch_dof(n_segments, nperseg, window=window, overlap=overlap)
    spread = stats.chi2.ppf(0.975, nu) / stats.chi2.ppf(0.025, nu)
    return [
        f"resolution_hz = {resolution_hz:g}: only {n_segments} Welch segment(s) fit ({nperseg / run.sample_rate_hz:.4g} s each, "
        f"dof {nu:.3g}); the 95 % interval spans a factor {spread:.3g} -- record longer or ask for a coarser resolution"
    ]


def check_record(
    time_s: np.ndarray,
    channels: Mapping[str, np.ndarray],
    *,
    declared_rate_hz: float | None = None,
    time_name: str = "time_s",
    labels: Mapping[str, str] | None = None,
    max_jitter: float = MAX_TIMING_JITTER,
    clip_min_run: int = CLIP_MIN_RUN,
    max_clipped_fraction: float = MAX_CLIPPED_FRACTION,
) -> CheckedRecord:
    """Run every data check on a record and return it ready for analysis.

    Order matters: timestamps first (every later check relies on them), then per
    channel finiteness, clipping on the raw levels (full scale is a raw level), and
    offset removal last.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Timestamps [s].
    channels : mapping of str to ndarray, shape (n,)
        Accelerations [m/s^2] keyed by location.
    declared_rate_hz : float, optional
        ``sample_rate_hz`` of the sidecar [Hz].
    time_name : str, optional
        Time column label for messages.
    labels : mapping of str to str, optional
        Message label per location (e.g. ``"deck (column 'acc_z')"``).
    max_jitter, clip_min_run, max_clipped_fraction
        Thresholds, see :func:`check_uniform_sampling` and :func:`check_clipping`.

    Returns
    -------
    CheckedRecord
        Timestamps, sample rate [Hz], mean-free channels [m/s^2] and the notes.
    """
    labels = labels or {}
    time_s = np.asarray(time_s, dtype=float)
    notes: list[str] = []
    notes += check_finite_samples(time_name, time_s)
    notes += check_monotonic_time(time_s, time_name)
    notes += check_uniform_sampling(time_s, time_name, max_jitter=max_jitter)
    rate, rate_notes = check_sample_rate(time_s, declared_rate_hz, time_name)
    notes += rate_notes
    out = {}
    for location, x in channels.items():
        label = labels.get(location, location)
        x = np.asarray(x, dtype=float)
        notes += check_finite_samples(label, x)
        notes += check_clipping(label, x, min_run=clip_min_run, max_fraction=max_clipped_fraction)
        out[location], offset_notes = remove_offset(label, x)
        notes += offset_notes
    return CheckedRecord(time_s, rate, out, notes)


def check_magnitude(label: str, x: np.ndarray) -> None:
    """Raise if a finite sample of ``x`` [m/s²] exceeds ``MAX_ACCELERATION_M_S2`` in magnitude,
    naming the first such sample (``label``: the channel as messages call it)."""
    a = np.abs(np.asarray(x, dtype=float))
    big = np.isfinite(a) & (a > MAX_ACCELERATION_M_S2)     # NaN/Inf are gaps, the gap handling's
    if big.any():
        i = int(np.argmax(big))
        raise FreqscootError(label, f"{float(x[i]):.6g} m/s² at sample {i} (counted from 0)",
                             f"accelerations must be within ±{MAX_ACCELERATION_M_S2:g} m/s² (10^6 g; "
                             f"{int(big.sum())} sample(s) beyond): a corrupt cell or a wrong unit")
