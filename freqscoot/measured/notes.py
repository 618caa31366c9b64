"""Data notes: what reading and checking a run did to it, as text with a kind and its numbers.

A :class:`Note` is a ``str`` (so every caller that prints or searches notes keeps working)
that also carries ``kind`` and ``numbers``, so that scripts can act on them without parsing
the sentence. Kinds:

===================  ==========================================================================
kind                 what was done or found
===================  ==========================================================================
``resampled``        non-uniform timestamps put on a uniform grid (rates [Hz], jitter [-]); a gyroscope
                     file interpolated onto the run's instants
``gap``              NaN/Inf runs or time gaps split the run; segments dropped (durations [s])
``tilt``             triaxial sensor projected on the gravity direction (tilt [deg])
``orientation``      projection on a given ``[orientation]`` (linear-acceleration records)
``speed``            speed trace read, slow stretches excluded (speeds [km/h], shares [-]); a GNSS
                     track's speed taken as known (``speed_tolerance`` [-], by the diagnosis)
``offset``           a DC offset (gravity, bias) removed [m/s²]
``ignored``          columns/variables not used
``band``             the diagnosable band limited by the sample rate [Hz]
``units``            a unit conversion, or a unit that looks wrong (data in g read as m/s²)
``format``           how the text file was read (encoding, delimiter, decimal, preamble)
``rate``             the sidecar's sample rate overruled by the time column
``clipping``         some flat tops at the channel extremes (below the refusal limit)
``resolution``       few Welch segments at the resolution asked
``quantised_clock``  stamps coarser than the interval (repeated stamps): instants rebuilt from the
                     steady-rate line per stretch (quantum [s], rate [Hz], stamp residual [intervals])
``gyro_units``       a gyroscope whose rates disagree with the turning of its accelerometer's gravity
                     direction by the deg/s-rad/s factor (scale [-] and its standard error)
===================  ==========================================================================
"""

from __future__ import annotations

from typing import Any

__all__ = ["KINDS", "Note", "note", "kind_of", "as_records"]

KINDS = ("resampled", "gap", "tilt", "orientation", "speed", "offset", "ignored", "band",
         "units", "format", "rate", "clipping", "resolution", "quantised_clock", "clock_step",
         "gyro_units")


class Note(str):
    """A note's text, with ``kind`` (one of :data:`KINDS`) and ``numbers`` (dict, SI units)."""

    kind: str
    numbers: dict

    def __new__(cls, text: str, kind: str, numbers: dict | None = None):
        if kind not in KINDS:
            raise ValueError(f"note kind {kind!r} not in {KINDS}")
        self = super().__new__(cls, text)
        self.kind = kind
        self.numbers = dict(numbers or {})
        return self

    def __reduce__(self):
        return (Note, (str(self), self.kind, self.numbers))


def note(kind: str, text: str, **numbers: Any) -> Note:
    """Build a :class:`Note`: ``note("gap", "...", dropped_s=1.2)``."""
    return Note(text, kind, {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
                             for k, v in numbers.items()})


def kind_of(text: str) -> str:
    """Kind of a note; plain strings from older checks are classified by their wording."""
    if isinstance(text, Note):
        return text.kind
    t = text.lower()
    for key, kind in (("offset", "offset"), ("clipping", "clipping"), ("ignored", "ignored"),
                      ("sample_rate_hz", "rate"), ("converted from g", "units"), ("welch segment", "resolution"),
                      ("no time column", "rate")):
        if key in t:
            return kind
    return "format"


def as_records(notes) -> list[dict]:
    """``[{"kind", "text", "numbers"}]`` for JSON output."""
    return [{"kind": kind_of(n), "text": str(n), "numbers": dict(getattr(n, "numbers", {}))} for n in notes]
