"""Baseline against variants: the design memo (``freqscoot compare``, :func:`compare`).

Every design is evaluated at **one operating point**: the base design's speed, ISO 8608
road class, short-wavelength model (``short_wavelength``) and λ_min, unless ``speed_kmh`` /
``road_class`` say otherwise, so that the comparison is between designs, not between roads.
Where a variant's own setting differs from the base's and is replaced, the memo and the console
say so (:attr:`Comparison.road_notes`). Over a speed range the comfort and
road-holding metrics are also evaluated at every speed (one batched
:func:`freqscoot.metrics.evaluate` per design).

Designs are named by their ``case`` key; a design given as a file whose case name another design
shares (two copies of one ``freqscoot config show``) is named by its file name without the
suffix, or by its path when the file names are equal too (:func:`design_labels`).

Modes are compared by shape: each variant's modes are assigned one-to-one to the base's by
mass-weighted MAC (:func:`freqscoot.model.matching.match_modes`) on the DOFs both designs
have; variant modes left without a base partner (new DOFs, e.g. a suspension's wheel) are
listed as new.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import Config, load_config
from ..errors import FreqscootError, check_positive

#: Comfort and road-holding metrics of the memo: (group, key, label, unit, ISO label key or None).
MEMO_METRICS = (
    ("deck", "wk_rms", "feet: Wk-weighted RMS (ISO 2631-1)", "m/s²", "comfort"),
    ("deck", "rms", "feet: unweighted RMS", "m/s²", None),
    ("deck", "a8", "feet: A(8) (Directive 2002/44/EC)", "m/s²", "exposure"),
    ("handlebar", "wh_rms", "grip: Wh-weighted RMS (ISO 5349-1)", "m/s²", None),
    ("handlebar", "rms", "grip: unweighted RMS", "m/s²", None),
    ("handlebar", "a8", "grip: A(8) (Directive 2002/44/EC)", "m/s²", "exposure"),
    ("front", "dlc", "front tire: dynamic load coefficient", "-", None),
    ("front", "contact_loss_probability", "front tire: P(contact loss)", "-", None),
    ("front", "deflection_rms_m", "front tire: deflection RMS", "m", None),
    ("front", "hub_rms", "front hub: acceleration RMS", "m/s²", None),
    ("rear", "dlc", "rear tire: dynamic load coefficient", "-", None),
    ("rear", "contact_loss_probability", "rear tire: P(contact loss)", "-", None),
    ("rear", "deflection_rms_m", "rear tire: deflection RMS", "m", None),
    ("rear", "hub_rms", "rear hub: acceleration RMS", "m/s²", None),
)
#: The metrics ``freqscoot compare`` prints (the memo has all of :data:`MEMO_METRICS`).
HEADLINE = (("deck", "wk_rms"), ("handlebar", "wh_rms"), ("front", "dlc"), ("rear", "dlc"))
#: Metrics over the speed range: :data:`freqscoot.metrics.METRICS` names.
SPEED_METRICS = ("deck.wk_rms", "handlebar.wh_rms", "front.dlc", "rear.dlc")
#: Frequency grid of the overlaid PSDs [Hz] (the paper's 1-100 Hz band, log-spaced).
MEMO_FREQUENCIES = np.logspace(0, 2, 1024)


def parse_speed_range(text: str) -> np.ndarray:
    """``"LO:HI:N"`` -> ``linspace(LO, HI, N)`` [km/h]; 0 < LO < HI, 2 <= N <= 1000."""
    form = "must read LO:HI:N (km/h, N speeds), e.g. 10:30:21"
    try:
        lo, hi, n = text.split(":")
        lo, hi, n = float(lo), float(hi), int(n)
    except (AttributeError, ValueError):
        raise FreqscootError("--speed-range", text, form) from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi and 2 <= n <= 1000):
        raise FreqscootError("--speed-range", text, "needs 0 < LO < HI [km/h] and 2 <= N <= 1000")
    return np.linspace(lo, hi, n)


def change_pct(base: float, variant: float) -> float:
    """Change from ``base`` to ``variant`` [%]; NaN when the base is 0 or not finite."""
    if not np.isfinite(base) or base == 0:
        return float("nan")
    return 100.0 * (variant - base) / base


def fmt_change(base: float, variant: float) -> str:
    """A change as "−42.1 %"; a change beyond ±1000 % as a ratio ("× 3.2e+05")."""
    pct = change_pct(base, variant)
    if not np.isfinite(pct):
        return "—"
    if abs(pct) > 1000 or variant / base < 0.01:
        return f"× {variant / base:.2g}"
    return f"{pct:+.1f} %"


def _name(cfg: Config) -> str:
    """A design's own name: the report's short title (a changed copy of a case by its file's stem)."""
    from ..report.figures import case_title

    return case_title(cfg, short=True)


def design_labels(designs) -> list[str]:
    """Display names of ``designs`` (Configs, base first): the case name; where another design
    has the same one, a design read from a file is named by the file's stem, then by its path if
    the stems are equal too; names still equal get their position, " (k)"."""
    from ..files import config_input

    def rename(names, new):
        counts = {n: names.count(n) for n in names}          # the names before this pass
        return [new(i) or n if counts[n] > 1 else n for i, n in enumerate(names)]

    files = [config_input(c) for c in designs]
    names = [_name(c) for c in designs]
    names = rename(names, lambda i: files[i] and files[i].stem)
    names = rename(names, lambda i: files[i] and str(files[i]))
    return rename(names, lambda i: f"{names[i]} ({i})")


def _road_notes(loaded, names, road: dict, given: set) -> list[str]:
    """One line per variant setting that the common road replaced (not those the caller gave)."""
    from ..config import SCHEMA
    from ..enveloping import model_of

    def shown(key, v):
        return f"{v:g} {SCHEMA[key].unit}" if isinstance(v, float) else repr(v)

    notes = []
    for cfg, name in zip(loaded[1:], names[1:]):
        own, base = [], []
        for key, v in road.items():
            mine = model_of(cfg) if key == "short_wavelength" else cfg[key]
            if key in given or mine == v or (key == "road_class" and str(mine).upper() == v):
                continue
            own.append(f"{key} = {shown(key, mine)}")
            base.append(shown(key, v))
        if own:
            notes.append(f"design {name}'s {' and '.join(own)} replaced by the base's {' and '.join(base)} so that "
                         "all designs ride one road")
    return notes


def _options(cfg: Config) -> str:
    from ..config import OPTIONAL_SECTIONS
    fitted = [s for s in OPTIONAL_SECTIONS if s in cfg]
    return ", ".join(fitted) if fitted else "none"


@dataclass
class Comparison:
    """A base design and its variants at one operating point (and optionally over speed)."""

    designs: list                     #: Config of each design at the operating point, base first
    names: list                       #: display names, base first
    operating_point: dict             #: :func:`freqscoot.metrics.operating_point` (every design's road)
    frequency_hz: np.ndarray          #: PSD grid [Hz]
    psd: list                         #: per design: point -> PSD [(m/s²)²/Hz]
    modes: list                       #: per design: list of Mode
    matches: list                     #: per variant: list of ModeMatch against the base modes
    metrics: list                     #: per design: the metrics_json document
    riding_time_h: float = 1.0
    speeds_kmh: np.ndarray | None = None
    speed_metrics: list = field(default_factory=list)   #: per design: SPEED_METRICS name -> (n,) array
    #: a variant's own road setting replaced by the base's, one sentence each
    road_notes: list = field(default_factory=list)

    # -- tables (shared by the text summary, the PDF and the HTML memo)
    def metric_rows(self, variant: int = 1) -> list[tuple]:
        """(metric, unit, base, variant, change, ISO label base → variant) for one variant."""
        b, v = self.metrics[0], self.metrics[variant]
        rows = []
        for group, key, label, unit, iso in MEMO_METRICS:
            x0, x1 = b[group][key], v[group][key]
            scale, u = (1e3, "mm") if unit == "m" else (1.0, unit)
            fmt = (lambda x: f"{x:.2e}") if key == "contact_loss_probability" else (lambda x: f"{x * scale:.4g}")
            lab = f"{b[group][iso]} → {v[group][iso]}" if iso else "—"
            rows.append((label, u, fmt(x0), fmt(x1), fmt_change(x0, x1), lab))
        return rows

    def mode_rows(self, variant: int = 1) -> list[tuple]:
        """Base mode, its frequency, the variant mode of the same shape, its frequency, change, MAC;
        then the variant's modes no base mode claims ("new")."""
        rows, used = [], set()
        for mm in self.matches[variant - 1]:
            r = mm.reference
            if mm.mode is None:
                rows.append((r.label, f"{r.frequency_hz:.2f}", "— (no shape partner)", "—", "—", f"{mm.mac:.2f}"))
                continue
            used.add(id(mm.mode))
            rows.append((r.label, f"{r.frequency_hz:.2f}", mm.mode.label, f"{mm.mode.frequency_hz:.2f}",
                         fmt_change(r.frequency_hz, mm.mode.frequency_hz), f"{mm.mac:.2f}"))
        for m in self.modes[variant]:
            if id(m) not in used:
                rows.append(("— (new)", "—", m.label, f"{m.frequency_hz:.2f}", "—", "—"))
        return rows

    def speed_rows(self, variant: int = 1, every: int = 1) -> list[tuple]:
        """Speed, then base / variant / change for each of :data:`SPEED_METRICS`."""
        rows = []
        for i in range(0, len(self.speeds_kmh), every):
            cells = [f"{self.speeds_kmh[i]:g}"]
            for k in SPEED_METRICS:
                x0, x1 = float(self.speed_metrics[0][k][i]), float(self.speed_metrics[variant][k][i])
                cells += [f"{x0:.3g}", f"{x1:.3g}", fmt_change(x0, x1)]
            rows.append(tuple(cells))
        return rows

    def operating_point_text(self) -> str:
        from ..report.figures import operating_point_text
        return operating_point_text(self.designs[0], self.riding_time_h)

    def summary_lines(self) -> list[str]:
        """What ``freqscoot compare`` prints: the headline metrics and the shape-matched main modes."""
        lines = [f"compare at {self.operating_point_text()}"] + [f"note: {n}" for n in self.road_notes]
        for i in range(1, len(self.designs)):
            lines.append(f"{self.names[i]} vs {self.names[0]}:")
            for (group, key, *_), row in zip(MEMO_METRICS, self.metric_rows(i)):
                if (group, key) in HEADLINE:
                    lines.append(f"  {row[0]:<42} {row[2]:>9} → {row[3]:>9} {row[1]:<5} {row[4]:>9}"
                                 + (f"  ({row[5]})" if row[5] != "—" else ""))
            for row in self.mode_rows(i):
                if any(w in row[0] for w in ("pitch", "wheel", "bounce")):
                    lines.append(f"  mode {row[0]:<14} {row[1]:>7} Hz → {row[2]} {row[3]} Hz ({row[4]}, MAC {row[5]})")
        return lines

    # -- output
    def pages(self) -> list:
        """The memo as :mod:`freqscoot.report.document` pages."""
        from .memo import memo_pages
        return memo_pages(self)

    def write(self, out, *, format: str | None = None) -> Path:
        """Write the memo as PDF or HTML (default from the suffix of ``out``), atomically."""
        from .. import __version__
        from ..report.document import Metadata
        from ..report.pdf import output_format, write_document

        out = Path(out)
        fmt = output_format(out, format, "--out")
        meta = Metadata(title=f"Design memo: {', '.join(self.names[1:])} vs {self.names[0]}",
                        subject=f"freqscoot compare at {self.operating_point_text()}",
                        creator=f"freqscoot {__version__}", keywords="e-scooter, design comparison, MAC")
        write_document(self.pages(), out, meta, fmt, footer=lambda k: f"freqscoot {__version__} · compare · page {k}",
                       field="--out")
        return out


def compare(base, *variants, speed_kmh: float | None = None, speed_range_kmh=None, road_class: str | None = None,
            riding_time_h: float = 1.0) -> Comparison:
    """Compare a base design with one or more variants.

    Parameters
    ----------
    base : str, Path or Config
        The reference design (case name or TOML path).
    *variants : str, Path or Config
        Designs compared with ``base`` (at least one).
    speed_kmh : float, optional
        Operating speed of every design [km/h]; default the base design's.
    speed_range_kmh : array_like, optional
        Speeds [km/h] at which the comfort and road-holding metrics are also evaluated.
    road_class : str, optional
        ISO 8608 class of every design; default the base design's. λ_min is the base's.
    riding_time_h : float
        Daily riding time for A(8) [h].

    Returns
    -------
    Comparison
        ``.metric_rows()``, ``.mode_rows()``, ``.summary_lines()``, ``.write(out)``.

    Raises
    ------
    FreqscootError
        No variant, an invalid design or operating point.
    """
    from ..analysis import POINTS, modes, psd
    from ..enveloping import model_of
    from ..metrics import evaluate, metrics_json, operating_point
    from ..model.matching import match_modes

    if not variants:
        raise FreqscootError("variants", [], "compare needs at least one variant design besides the base")
    loaded = [load_config(c) for c in (base, *variants)]
    base_cfg = loaded[0]
    # The road is the base's (class, short-wavelength model, λ_min), the speed too unless given.
    road = {"speed_kmh": check_positive("speed_kmh", speed_kmh) if speed_kmh is not None else base_cfg["speed_kmh"],
            "road_class": str(road_class or base_cfg["road_class"]).upper(), "lambda_min_m": base_cfg["lambda_min_m"],
            "short_wavelength": model_of(base_cfg)}
    designs = [c.replace(**road) for c in loaded]
    op = operating_point(designs[0])
    names = design_labels(loaded)              # the designs as given, before they share the base's road
    given = {k for k, v in (("speed_kmh", speed_kmh), ("road_class", road_class)) if v is not None}
    notes = _road_notes(loaded, names, road, given)
    f = MEMO_FREQUENCIES
    spectra = [psd(c, f, outputs=POINTS).psd for c in designs]
    mode_lists = [modes(c) for c in designs]
    matches = [match_modes(mode_lists[0], ms) for ms in mode_lists[1:]]
    docs = [metrics_json(c, riding_time_h=riding_time_h) for c in designs]
    cmp = Comparison(designs, names, op, f, spectra, mode_lists, matches, docs, riding_time_h, road_notes=notes)
    if speed_range_kmh is not None:
        v = np.asarray(speed_range_kmh, dtype=float)
        if v.ndim != 1 or v.size < 2 or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise FreqscootError("speed_range_kmh", speed_range_kmh, "must hold at least two speeds > 0 km/h")
        cmp.speeds_kmh = v
        for c, name in zip(designs, names):
            r = evaluate(c, {"speed_kmh": v}, riding_time_h=riding_time_h)
            bad = ~r["valid"]
            if bad.any():
                raise FreqscootError("speed_range_kmh", float(v[bad][0]),
                                     f"gives an invalid point for {name}: "
                                     f"{r['invalid_reason'][bad][0]}")
            cmp.speed_metrics.append({k: r[k] for k in SPEED_METRICS})
    return cmp
