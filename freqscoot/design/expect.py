"""Design acceptance bands: ``pitch = "4.0:5.0"``, ``deck.wk_rms = ":1.5"``, checked against a design.

An *expectation* is a target and a closed band ``[lo, hi]`` with either side open:

* a **mode label** of the case (``pitch``, ``front_wheel``, ``rear_wheel``, ``front_bounce``, ...,
  as :func:`freqscoot.modes` names them) — its undamped natural frequency [Hz];
* a **metric**: any name of :data:`freqscoot.metrics.METRICS` (``deck.wk_rms``, ``front.dlc``,
  ``mode.pitch_hz``, ...) or any numeric key of :func:`freqscoot.metrics.metrics_json`, dotted
  (``deck.a8``, ``front.hub_rms``, ``modes_hz.pitch``, ...), in the unit the metrics use.

Mode bands bind to a physical mode, not to a rank. The **reference** is the case exactly as
its file (or shipped case) defines it: its modes, labelled by :func:`freqscoot.modes`, name
the targets. The **checked state** is the case with the ``at`` overrides applied (an operating
point or a parameter change, e.g. ``rider_mass_kg = 110``; with no overrides the two coincide).
The checked state's modes are assigned to the reference modes one-to-one by mass-weighted MAC
(:func:`freqscoot.model.matching.match_modes`), and the band for label ``L`` is judged on the
mode that has the shape of the reference's ``L``, whatever label or rank it carries in the
checked state. A reference mode with no partner of MAC ≥ 0.5 fails its expectation (the mode
is gone), it is not silently replaced by the next mode of that name.

Metrics are evaluated at the checked state's operating point (speed, road class, λ_min) with
:func:`freqscoot.metrics.metrics_json` / :func:`freqscoot.metrics.evaluate`.

The band syntax is the same on the command line (``--expect pitch=4.0:5.0``) and in a case
file's ``[expect]`` table (``pitch = "4.0:5.0"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

from ..errors import FreqscootError

#: Top-level key of the acceptance-band table in a case TOML.
EXPECT_KEY = "expect"


@dataclass(frozen=True)
class Band:
    """A closed interval with optional open ends: ``lo <= x <= hi`` (None = unbounded)."""

    lo: float | None
    hi: float | None

    def holds(self, x: float) -> bool:
        """True when ``x`` is finite and inside the band."""
        return (math.isfinite(x) and (self.lo is None or x >= self.lo) and (self.hi is None or x <= self.hi))

    def text(self, unit: str = "") -> str:
        u = f" {unit}" if unit and unit != "-" else ""
        if self.lo is None:
            return f"<= {self.hi:g}{u}"
        if self.hi is None:
            return f">= {self.lo:g}{u}"
        return f"[{self.lo:g}, {self.hi:g}]{u}"


def parse_band(field: str, text) -> Band:
    """``"LO:HI"``, ``":HI"`` or ``"LO:"`` -> :class:`Band`; a (lo, hi) pair is accepted too.

    Raises
    ------
    FreqscootError
        Not of that form, a bound not a finite number, both ends open, or lo > hi.
    """
    form = 'must read "LO:HI", ":HI" or "LO:" (numbers; one side may be left open)'
    if isinstance(text, str):
        parts = text.split(":")
        if len(parts) != 2:
            raise FreqscootError(field, text, form)
        raw = [p.strip() or None for p in parts]
    elif isinstance(text, (tuple, list)) and len(text) == 2:
        raw = list(text)
    else:
        raise FreqscootError(field, text, form)
    bounds = []
    for b in raw:
        if b is None:
            bounds.append(None)
            continue
        try:
            x = float(b)
        except (TypeError, ValueError):
            raise FreqscootError(field, text, form) from None
        if isinstance(b, bool) or not math.isfinite(x):
            raise FreqscootError(field, text, form)
        bounds.append(x)
    lo, hi = bounds
    if lo is None and hi is None:
        raise FreqscootError(field, text, "needs at least one bound (\"LO:HI\", \":HI\" or \"LO:\")")
    if lo is not None and hi is not None and lo > hi:
        raise FreqscootError(field, text, "LO must be <= HI")
    return Band(lo, hi)


def parse_expect_option(spec: str) -> tuple[str, Band]:
    """``"NAME=LO:HI"`` (the ``--expect`` option) -> (name, band)."""
    name, eq, band = spec.partition("=")
    name = name.strip()
    if not eq or not name:
        raise FreqscootError("--expect", spec, "must read NAME=LO:HI, e.g. pitch=4.0:5.0 or deck.wk_rms=:1.5")
    return name, parse_band(f"--expect {name}", band)


def parse_expect_table(table) -> dict[str, Band]:
    """A case file's ``[expect]`` table (name -> ``"LO:HI"`` string) -> name -> band.

    Metric names contain dots, which TOML reads as nested tables (``deck.wk_rms = ":1.5"``
    is ``{"deck": {"wk_rms": ":1.5"}}``); both spellings (and quoted keys) give ``deck.wk_rms``.
    """
    if not isinstance(table, Mapping):
        raise FreqscootError(EXPECT_KEY, table, 'must be a table of NAME = "LO:HI" entries')
    out = {}

    def walk(node, prefix):
        for k, v in node.items():
            name = f"{prefix}{k}"
            if isinstance(v, Mapping):
                walk(v, name + ".")
            else:
                out[name] = parse_band(f"{EXPECT_KEY}.{name}", v)

    walk(table, "")
    return out
