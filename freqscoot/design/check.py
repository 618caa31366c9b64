"""``freqscoot check``: judge a design against its acceptance bands; text and JUnit XML output.

See :mod:`freqscoot.design.expect` for what a target is and what a mode band binds to.
"""

from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Mapping

from ..config import LABEL_KEYS, Config, load_config, not_numeric_path
from ..errors import MISSING, FreqscootError
from .expect import EXPECT_KEY, Band, parse_band

#: Label of a failed expectation's cause in JUnit XML (``<failure type=...>``).
FAILURE_TYPE = "ExpectationNotMet"


@dataclass(frozen=True)
class Outcome:
    """One expectation judged on one design."""

    name: str                 #: target: a mode label of the reference or a metric key
    kind: str                 #: "mode" or "metric"
    band: Band
    value: float              #: NaN when the target has no value (mode lost: no shape partner)
    unit: str
    passed: bool
    detail: str = ""          #: how the value was found (matched mode and MAC; metric source)

    def line(self) -> str:
        """``PASS  pitch  4.503 Hz  in [4, 5] Hz  (…)`` — one line of ``freqscoot check``."""
        u = f" {self.unit}" if self.unit and self.unit != "-" else ""
        v = "no value" if not math.isfinite(self.value) else f"{self.value:.4g}{u}"
        return (f"{'PASS' if self.passed else 'FAIL'}  {self.name:<20} {v:>12}  band {self.band.text(self.unit)}"
                + (f"  ({self.detail})" if self.detail else ""))


@dataclass(frozen=True)
class CheckResult:
    """All outcomes of one design check and where they hold."""

    source: str                       #: the case name or file checked
    outcomes: list
    operating_point: dict             #: :func:`freqscoot.metrics.operating_point` of the checked state
    at: dict = field(default_factory=dict)   #: overrides of the checked state (empty: the case as given)
    elapsed_s: float = 0.0

    @property
    def passed(self) -> bool:
        return all(o.passed for o in self.outcomes)

    @property
    def failures(self) -> list:
        return [o for o in self.outcomes if not o.passed]

    def summary(self) -> str:
        op = self.operating_point
        at = "" if not self.at else "; with " + ", ".join(f"{k} = {v}" for k, v in self.at.items())
        n, bad = len(self.outcomes), len(self.failures)
        from ..metrics import describe_operating_point
        return (f"check {self.source}: {n - bad} of {n} expectations hold "
                f"(metrics at {describe_operating_point(op)}{at})")


def _flat_numeric(doc: Mapping, prefix: str = "") -> dict:
    out = {}
    for k, v in doc.items():
        if k == "units" and not prefix:
            continue
        if isinstance(v, Mapping):
            out.update(_flat_numeric(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[f"{prefix}{k}"] = float(v)
    return out


def metric_values(cfg: Config, riding_time_h: float = 1.0) -> tuple[dict, dict, set]:
    """Every numeric metric of ``cfg`` by dotted name, its unit, and the names of text metrics.

    Names: :data:`freqscoot.metrics.METRICS` plus the numeric keys of
    :func:`freqscoot.metrics.metrics_json` (dotted). Units from ``METRICS`` or from the
    document's ``units`` table (by leaf or group name).
    """
    from ..metrics import METRICS, evaluate, metrics_json

    doc = metrics_json(cfg, riding_time_h=riding_time_h)
    values = _flat_numeric(doc)
    units = {}
    doc_units = doc.get("units", {})
    for k in values:
        group, _, leaf = k.rpartition(".")
        units[k] = doc_units.get(leaf, doc_units.get(group, ""))
    r = evaluate(cfg, riding_time_h=riding_time_h)
    for k, u in METRICS.items():
        values.setdefault(k, float(r[k][0]))
        units[k] = u
    texts = {f"{g}.{k}" for g, d in doc.items() if isinstance(d, Mapping) for k, v in d.items() if isinstance(v, str)}
    return values, units, texts


def expectations_of(cfg: Config) -> dict[str, Band]:
    """The ``[expect]`` table of a configuration as name -> band (empty if it has none)."""
    from .expect import parse_expect_table

    table = cfg.get(EXPECT_KEY)
    return parse_expect_table(table) if table is not None else {}


def _bands(expectations) -> dict[str, Band]:
    out = {}
    for name, b in dict(expectations or {}).items():
        out[str(name)] = b if isinstance(b, Band) else parse_band(f"expect {name}", b)
    return out


def check_design(config, expectations=None, *, at: Mapping | None = None, riding_time_h: float = 1.0,
                 use_file_expectations: bool = True) -> CheckResult:
    """Judge a design against acceptance bands.

    Parameters
    ----------
    config : str, Path or Config
        The design (case name or TOML path). Its modes are the reference that names the
        mode targets; its ``[expect]`` table, if any, gives bands.
    expectations : mapping, optional
        Target -> band: a :class:`~freqscoot.design.expect.Band`, a ``"LO:HI"`` string or a
        ``(lo, hi)`` pair with None for an open side. They override the file's bands of the
        same name. Targets: mode labels of the reference [Hz] and metric names (see
        :func:`metric_values`).
    at : mapping, optional
        Dotted-path overrides of the checked state (``{"rider_mass_kg": 110, "speed_kmh": 15}``);
        modes are matched by shape from the reference to this state, metrics evaluated here.
        The labels ``case`` and ``description`` are refused: they set no condition.
    riding_time_h : float
        Daily riding time for A(8) [h].
    use_file_expectations : bool
        Take the configuration's own ``[expect]`` table into account (default True).

    Returns
    -------
    CheckResult

    Raises
    ------
    FreqscootError
        No expectation at all, an unknown target (the message lists the mode labels), a
        non-numeric metric, a bad band, or an invalid override.
    """
    from ..analysis import modes
    from ..metrics import describe_operating_point, operating_point
    from ..model.matching import match_modes

    t0 = time.perf_counter()
    reference = load_config(config)
    bands = expectations_of(reference) if use_file_expectations else {}
    bands.update(_bands(expectations))
    if not bands:
        raise FreqscootError("expect", MISSING, "no expectation given: use --expect NAME=LO:HI or an [expect] table "
                                             "in the case file")
    at = dict(at or {})
    for name in at:
        if name in LABEL_KEYS:      # Config.replace takes them, and the check would say "with case = x"
            raise FreqscootError("at", name, not_numeric_path(name, text_keys=True))
    state = reference.replace(**at) if at else reference
    ref_modes = modes(reference)
    ref_by_label = {m.label: m for m in ref_modes}
    values, units, strings = metric_values(state, riding_time_h)
    for name in bands:
        if name in ref_by_label or name in values:
            continue
        if name in strings:
            raise FreqscootError("expect", name, "is a label, not a number; bands apply to numeric metrics")
        raise FreqscootError("expect", name, f"is neither a mode label of the case ({', '.join(ref_by_label)}) "
                                             "nor a metric (see `freqscoot metrics --json`, e.g. deck.wk_rms)")
    matches = {}
    if any(n in ref_by_label for n in bands):
        state_modes = ref_modes if state is reference else modes(state)
        matches = {mm.reference.label: mm for mm in match_modes(ref_modes, state_modes)}
    outcomes = []
    for name, band in bands.items():
        if name in ref_by_label:
            mm = matches[name]
            if mm.mode is None:
                outcomes.append(Outcome(name, "mode", band, math.nan, "Hz", False,
                                        f"no mode has this shape any more: best MAC {mm.mac:.2f} < 0.5"))
                continue
            value = mm.mode.frequency_hz
            same = mm.mode.label == name
            detail = (f"mode {name}, MAC {mm.mac:.3f}" if same else
                      f"reference mode {name} is now labelled {mm.mode.label}, MAC {mm.mac:.3f}")
            outcomes.append(Outcome(name, "mode", band, value, "Hz", band.holds(value), detail))
        else:
            value = values[name]
            if not math.isfinite(value):
                # e.g. the enveloping contact length of a case on the 'cutoff' road model
                raise FreqscootError("expect", name, f"is not defined for this configuration at "
                                                     f"{describe_operating_point(operating_point(state))}")
            outcomes.append(Outcome(name, "metric", band, value, units.get(name, ""), band.holds(value)))
    return CheckResult(str(reference.source), outcomes, operating_point(state), at, time.perf_counter() - t0)


def junit_xml(result: CheckResult, *, suite: str | None = None) -> str:
    """The check as JUnit XML: one ``<testsuite>``, one ``<testcase>`` per expectation.

    A failed expectation has a ``<failure message=... type="ExpectationNotMet">`` child
    with the value, band and detail; the suite's ``properties`` give the operating point.
    This is the schema CI systems read (Jenkins/GitLab/GitHub test reporters).
    """
    name = suite or f"freqscoot check {result.source}"
    root = ET.Element("testsuites", name="freqscoot check", tests=str(len(result.outcomes)),
                      failures=str(len(result.failures)), errors="0", time=f"{result.elapsed_s:.3f}")
    ts = ET.SubElement(root, "testsuite", name=name, tests=str(len(result.outcomes)),
                       failures=str(len(result.failures)), errors="0", skipped="0", time=f"{result.elapsed_s:.3f}")
    props = ET.SubElement(ts, "properties")
    for k, v in {**result.operating_point, **{f"at.{k}": v for k, v in result.at.items()}}.items():
        ET.SubElement(props, "property", name=str(k), value=str(v))
    classname = f"freqscoot.check.{result.source}"
    for o in result.outcomes:
        tc = ET.SubElement(ts, "testcase", classname=classname, name=f"{o.name} {o.band.text(o.unit)}", time="0")
        if not o.passed:
            fl = ET.SubElement(tc, "failure", message=o.line(), type=FAILURE_TYPE)
            fl.text = o.line()
        else:
            ET.SubElement(tc, "system-out").text = o.line()
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
