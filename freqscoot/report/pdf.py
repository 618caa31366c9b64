"""The report: one A4 PDF (or one HTML file) per run, written atomically.

Sections (each holds one page or more per case, cases in the order given, so the
cases of one section can be compared page by page):

1. title page: version, date, cases, run settings, model summary;
2. configuration: every parameter with unit and source;
3. modes vs the paper, the wheelbase delay and its Padé approximants, the note on the
   1.5 bar rear-wheel mode;
4. direct acceleration PSDs (paper Figs. 4-5);
5. time-domain run vs direct PSD;
6. linearity check: contact loss and nonlinear-vs-linear PSD deviation by road class;
7. comfort and road holding per case: metrics at the case's operating point and the
   frequency-weighted PSDs at the rider's feet and grip;
8. comfort and road holding against speed, all cases on one page.

Pages are built from :mod:`freqscoot.report.document` blocks (typeset tables and wrapped
paragraphs in a proportional font, figures) and rendered to PDF with a bookmark outline and
document metadata, or to one self-contained HTML file.
"""

from __future__ import annotations

import datetime as _dt
import numbers
import os
import time
from pathlib import Path

import numpy as np

from ..analysis import POINTS, modes
from ..config import CASES, Config, load_config, parameter_table
from ..errors import FreqscootError, check_positive
from ..files import check_suffix
from ..linearity import linearity_check
from ..model.delay import pade_error
from ..paper import (PAPER_CUTOFF_HZ, PAPER_MODES, PAPER_WHEELBASE_FILTER_HZ, paper_case, rear_wheel_gap,
                     road_cutoff_hz, wheelbase_filter_hz)
from ..road import class_gd_n0
from ..simulation import simulate
from .document import FigurePage, Heading, Metadata, Page, Paragraph, Plot, Table, write_html, write_pdf
from .figures import (case_title, comfort_psd_figure, linearity_figure, operating_point_text,
                      overlay_figure, psd_figure, speed_figure)

#: A rear-wheel mode further than this from the paper's value gets the explanatory note.
REAR_WHEEL_NOTE_TOLERANCE = 0.05
#: A rider standing on the deck, near the rear axle, puts well over a quarter of the
#: total weight on the rear wheel; a fitted rear load below this share (or above the
#: total) is declared implausible.
PLAUSIBLE_REAR_LOAD_SHARE = (0.25, 1.0)
#: Integrator of the nonlinear tire force is explicit and tuned for 2 kHz (see
#: :mod:`freqscoot.simulation`), so the linearity runs keep that rate whatever ``fs`` is.
LINEARITY_FS = 2000.0
#: Padé orders tabulated, and the complex-error tolerances [-] of the table's columns.
PADE_ORDERS = (4, 8, 12, 16)
PADE_TOLERANCES = (0.01, 0.10)
#: Output formats of :func:`build_report` by file suffix.
FORMATS = {".pdf": "pdf", ".html": "html", ".htm": "html"}

SECTIONS = ("1  Title page", "2  Configuration and parameters", "3  Vibration modes vs the paper",
            "4  Acceleration PSDs (paper Figs. 4-5)", "5  Time-domain run vs direct PSD", "6  Linearity check",
            "7  Comfort and road holding", "8  Comfort and road holding against speed")

MODEL_SUMMARY = (
    "The e-scooter is a rigid frame (heave and pitch) on two single-contact-point tires whose radial "
    "force follows the paper's measured law F = a1·δ + a2·δ² (Table 1), linearised at the static "
    "deflection of each tire. The standing rider is the two-mass impedance model of Table 2 "
    "(scaled with the rider's mass) pitching on an ankle spring at the deck, and the hands load the "
    "handlebar through the two-DOF hand-arm model of Table 3. The road is an ISO 8608 profile with "
    "wavelengths between λ_min and λ_max; the rear wheel sees the front wheel's profile delayed by "
    "p/v. Output PSDs are computed directly in frequency, S = |H_f + H_r·exp(−j2πf·p/v)|²·G_d(f/v)/v, "
    "and are checked against an independent time-domain simulation (random-phase road, exact delay, "
    "exact discretisation); a nonlinear run with the full tire law and loss of contact shows where "
    "the linearisation holds.")


def _version() -> str:
    # Read at call time: the package's __init__ may import this module before defining it.
    from .. import __version__
    return __version__


def _fmt_value(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _fmt_paper(table: dict, key) -> str:
    return f"{table[key]:g}" if key in table else "—"


def _pct(model: float, ref: float | None) -> str:
    return "—" if ref is None else f"{100 * (model - ref) / ref:+.1f}"


R = "right"
L = "left"


# ----------------------------------------------------------------------------- sections

def title_page(cfgs, settings: dict) -> Page:
    """Title page: version, date, cases, settings, model summary and contents."""
    cases = Table(("case", "description", "source", "v [km/h]", "p [bar]", "road"),
                  [(case_title(c), c.get("description", "—"), "built-in" if c.source in CASES else c.source,
                    f"{c['speed_kmh']:g}", f"{c['tire_pressure_bar']:g}", str(c["road_class"])) for c in cfgs],
                  (22, 38, 16, 8, 7, 6), (L, L, L, R, R, L))
    run = (f"Time-domain check: {settings['duration_s']:g} s at {settings['fs']:g} Hz, road seed "
           f"{settings['seed']}. Linearity check: road classes {', '.join(settings['linearity_classes'])}, "
           f"{settings['linearity_duration_s']:g} s at {LINEARITY_FS:g} Hz, same seed, at the case speed × "
           f"{', '.join(f'{k:g}' for k in settings['linearity_speed_factors'])}.")
    blocks = [Paragraph("Vertical dynamics of a kick e-scooter on distributed road irregularity", size=13,
                        align="center", space_after_pt=3),
              Paragraph("after Asperti, Vignati, Braghin, Modeling of the Vertical Dynamics of a Kick e-Scooter on "
                        "Distributed Road Irregularity", size=9, style="italic", align="center"),
              Paragraph(f"freqscoot {_version()}  ·  {settings['date']}", size=11, align="center",
                        space_after_pt=14),
              Heading("Cases"), cases, Heading("Run settings"), Paragraph(run, size=10),
              Heading("Model"), Paragraph(MODEL_SUMMARY, size=10), Heading("Contents"),
              Paragraph("\n".join(SECTIONS), size=10)]
    return Page("freqscoot report", blocks, bookmark=(SECTIONS[0], ""), title_size=22)


def parameter_page(cfg: Config) -> Page:
    """Every parameter of ``cfg`` with value, unit and source."""
    rows = [(path, _fmt_value(value), unit, source) for path, value, unit, source in parameter_table(cfg)]
    intro = f"Source: {cfg.source}" + (f" — {cfg['description']}" if cfg.get("description") else "")
    return Page(f"2  Configuration — {case_title(cfg)}",
                [Paragraph(intro), Table(("parameter", "value", "unit", "source"), rows, (34, 14, 11, 41), (L, R, L, L))],
                subtitle="SI units as named; 'calibrated' parameters were fitted to the paper's modes",
                bookmark=(SECTIONS[1], case_title(cfg)))


def rear_wheel_note(cfg: Config, model_hz: dict) -> str | None:
    """Why the rear-wheel mode misses the paper, or None when it does not (within 5 %).

    The numbers come from :func:`freqscoot.paper.rear_wheel_gap` at the paper's value.
    """
    paper_hz = PAPER_MODES.get(paper_case(cfg) or "", {}).get("rear_wheel")
    if paper_hz is None or "rear_wheel" not in model_hz:
        return None
    if abs(model_hz["rear_wheel"] - paper_hz) <= REAR_WHEEL_NOTE_TOLERANCE * paper_hz:
        return None
    g = rear_wheel_gap(cfg, target_hz=paper_hz)
    share = g["load_needed_n"] / g["total_weight_n"]
    lo, hi = PLAUSIBLE_REAR_LOAD_SHARE
    verdict = ("not plausible for a rider standing on the deck, so it is not forced." if not lo <= share <= hi
               else "a different weight distribution, which this configuration does not assume, so it is not forced.")
    reached = (f" (the nearest the fit reaches is {g['reached_hz']:.1f} Hz)"
               if abs(g["reached_hz"] - g["target_hz"]) > 0.01 * g["target_hz"] else "")
    return (f"With the paper's Table 1 law the rear-wheel mode sits at {g['model_hz']:.1f} Hz; "
            f"{g['target_hz']:g} Hz would need a rear tire stiffness of {g['stiffness_needed_n_m'] / 1e3:.1f} kN/m "
            f"instead of {g['stiffness_model_n_m'] / 1e3:.1f} kN/m{reached}, i.e. a static rear load of "
            f"{g['load_needed_n']:.0f} N out of {g['total_weight_n']:.0f} N (the model has "
            f"{g['load_model_n']:.0f} N) — {verdict}")


def pade_rows(tau_s: float, band_hz=(0.5, 100.0), n: int = 800) -> list[tuple]:
    """One row per Padé order: order, the frequency up to which the complex error stays below
    each of :data:`PADE_TOLERANCES` [Hz], and the largest magnitude error [-] over the band.

    The approximant is all-pass, so the magnitude column is round-off and every error is
    phase (:func:`freqscoot.model.delay.pade_error`)."""
    band = np.linspace(*band_hz, n)
    rows = []
    for order in PADE_ORDERS:
        cells = [f"{order}"]
        for tol in PADE_TOLERANCES:
            e = pade_error(tau_s, order, band, tolerance=tol)
            hz = e["valid_up_to_hz"]
            cells.append(f"≥ {band_hz[1]:g} (whole band)" if hz >= band[-1] else f"{hz:.1f}")
        cells.append(f"{pade_error(tau_s, order, band)['max_magnitude_error']:.1e}")
        rows.append(tuple(cells))
    return rows


def _no_paper_text(cfg: Config) -> str:
    """Why a configuration's modes are not compared with the paper."""
    from ..config import differences_from_case

    diffs = differences_from_case(cfg)
    if diffs and cfg.get("case") in PAPER_MODES:
        shown = ", ".join(diffs[:6]) + (f" and {len(diffs) - 6} more" if len(diffs) > 6 else "")
        return (f"This configuration started from {cfg['case']} but differs from it in {shown}, so it is not the "
                "paper's case and is not compared with the paper.")
    return "This configuration has no paper case, so there is nothing to compare with."


def modes_page(cfg: Config) -> Page:
    """Mode table against the paper's Section 4 values, the delay and Padé table, the rear-wheel note."""
    name = paper_case(cfg)
    paper = PAPER_MODES.get(name or "", {})
    ms = modes(cfg)
    blocks = [Table(("mode", "model [Hz]", "damping ratio [-]", "paper [Hz]", "difference [%]"),
                    [(m.label, f"{m.frequency_hz:.2f}", f"{m.damping_ratio:.3f}", _fmt_paper(paper, m.character),
                      _pct(m.frequency_hz, paper.get(m.character))) for m in ms],
                    (24, 14, 18, 14, 16), (L, R, R, R, R))]
    fw, fc = wheelbase_filter_hz(cfg), road_cutoff_hz(cfg)
    blocks.append(Table(("paper Eq. 3 / Section 4", "model [Hz]", "paper [Hz]", "difference [%]"),
                        [("wheelbase filter v/p", f"{fw:.2f}", _fmt_paper(PAPER_WHEELBASE_FILTER_HZ, name),
                          _pct(fw, PAPER_WHEELBASE_FILTER_HZ.get(name))),
                         # With tire enveloping λ_min is a numerical limit only (docs/enveloping.md): the
                         # patch filters the road well below v/λ_min, so it is no cut-off of the answers.
                         ("road cut-off v/λ_min" if cfg.get("short_wavelength", "cutoff") != "enveloping"
                          else "numerical limit v/λ_min (tire enveloping)", f"{fc:.2f}", _fmt_paper(PAPER_CUTOFF_HZ, name),
                          _pct(fc, PAPER_CUTOFF_HZ.get(name)))], (30, 14, 14, 16), (L, R, R, R)))
    tau = cfg["wheelbase_m"] / (cfg["speed_kmh"] / 3.6)
    blocks += [Heading("Wheelbase delay and its Padé approximants"),
               Paragraph(f"Wheelbase delay τ = p/v = {1e3 * tau:.1f} ms: every PSD here uses the exact factor "
                         "e^(−j2πfτ). Padé approximants stand in for it where a rational (time-domain) system is "
                         "needed. They are all-pass, |P(j2πf)| = 1, so the magnitude is exact (last column: round-off) "
                         "and the whole error is phase: |P − e^(−j2πfτ)| = 2·|sin(Δφ/2)|, so 1 % is a phase error of "
                         "0.57° and 10 % one of 5.7°. Beyond that the approximant's phase stops following the delay's "
                         "and the two drift into antiphase, where |P − e^(−j2πfτ)| reaches 2."),
               Table(("Padé order", "error < 1 % up to [Hz]", "error < 10 % up to [Hz]",
                      "max ||P| − 1|, 0.5-100 Hz [-]"), pade_rows(tau), (12, 22, 22, 24), (R, R, R, R))]
    blocks.append(Paragraph(
        "Labels follow each mode's energy (frame-dominated modes are wheel hops, named after the tire that "
        "stores more strain energy; with a suspension, frame bounce), not its frequency. The paper names three "
        "modes in its Section 4: the pitch mode (seen in its Fig. 5 only), the front-wheel and the rear-wheel mode."
        + ("" if paper else " " + _no_paper_text(cfg))))
    note = rear_wheel_note(cfg, {m.character: m.frequency_hz for m in ms})
    if note:
        blocks += [Heading("Rear-wheel mode"), Paragraph(note)]
    return Page(f"3  Modes vs the paper — {case_title(cfg)}", blocks,
                subtitle="Undamped natural frequencies |λ|/2π and damping ratios of the linearised model",
                bookmark=(SECTIONS[2], case_title(cfg)))


def linearity_page(cfg: Config, rows: list[dict]) -> Page:
    """Linearity table with :func:`linearity_figure` beneath."""
    table = Table(("class", "v [km/h]", "loss F [%]", "loss R [%]", *POINTS, "max [dB]"),
                  [(r["road_class"], f"{r['speed_kmh']:g}", f"{100 * r['contact_loss_front']:.2f}",
                    f"{100 * r['contact_loss_rear']:.2f}", *(f"{r['psd_deviation_db'][p]:.2f}" for p in POINTS),
                    f"{r['max_psd_deviation_db']:.2f}") for r in rows],
                  (6, 8, 9, 9, 10, 10, 8, 10, 9), (L,) + (R,) * 8)
    text = Paragraph(
        "Same road (same seed) through the linear model and the nonlinear one (Table 1 tire law about the "
        "static deflection, no force once a tire unloads). Loss F/R: share of time the front/rear tire is "
        "off the road. Point columns: mean |10·log10(S_nonlinear/S_linear)| of Welch PSDs from 1 Hz to "
        "min(100 Hz, v/λ_min) [dB], df/f weighted. The linearised PSDs of sections 4-5 hold where both stay small.")
    plot = Plot(lambda fig: linearity_figure(rows, fig=fig, title=""), 4.6)
    return Page(f"6  Linearity check — {case_title(cfg)}", [table, text, plot],
                subtitle="Nonlinear vs linearised tires on ISO 8608 roads", bookmark=(SECTIONS[5], case_title(cfg)))


def metrics_tables(m: dict) -> list:
    """The comfort and road-holding tables of one ``metrics_json`` document."""
    d, h = m["deck"], m["handlebar"]
    comfort = Table(("interface", "weighting", "a_w [m/s²]", "rms [m/s²]", "A(8) [m/s²]", "2002/44/EC",
                     "ISO 2631-1 Annex C"),
                    [("feet (deck or plate)", "Wk", f"{d['wk_rms']:.3f}", f"{d['rms']:.3f}", f"{d['a8']:.3f}",
                      d["exposure"], d["comfort"]),
                     ("hands (handlebar or sleeve)", "Wh", f"{h['wh_rms']:.3f}", f"{h['rms']:.3f}", f"{h['a8']:.3f}",
                      h["exposure"], "—")], (20, 11, 9, 9, 9, 16, 19), (L, L, R, R, R, L, L))
    holding = Table(("tire", "DLC [-]", "P(contact loss) [-]", "deflection rms [mm]", "hub rms [m/s²]"),
                    [(end, f"{m[end]['dlc']:.3f}", f"{m[end]['contact_loss_probability']:.2e}",
                      f"{1e3 * m[end]['deflection_rms_m']:.3f}", f"{m[end]['hub_rms']:.3f}")
                     for end in ("front", "rear")], (10, 12, 20, 20, 16), (L, R, R, R, R))
    return [comfort, holding]


METRICS_NOTE = (
    "Weighted RMS a_w = sqrt(∫|W|²S df) from the direct PSDs at the rider's interfaces (deck, or the "
    "isolation plate when fitted; handlebar, or the grip sleeve): ISO 2631-1 Wk at the feet, ISO 5349-1 Wh at "
    "the grip. A(8) against Directive 2002/44/EC action/limit values (whole body 0.5/1.15, hand-arm 2.5/5 m/s²). "
    "DLC = σ(dynamic tire load)/static load; contact-loss probability under the Gaussian assumption, "
    "½·erfc(1/(√2·DLC)).")


def metrics_page(cfg: Config, riding_time_h: float = 1.0) -> Page:
    """Comfort (ISO 2631-1, ISO 5349-1, 2002/44/EC) and road-holding metrics of one case, with its
    weighted PSDs at feet and grip."""
    from ..metrics import metrics_json

    m = metrics_json(cfg, riding_time_h=riding_time_h)
    op = operating_point_text(cfg, riding_time_h)
    blocks = [Paragraph(f"Operating point: {op}.", weight="bold"), *metrics_tables(m), Paragraph(METRICS_NOTE),
              Heading("Frequency-weighted PSDs at the rider's feet and grip"),
              Plot(lambda fig: comfort_psd_figure(cfg, fig=fig), 4.0),
              Paragraph("Grey: unweighted PSD at the interface; blue: the PSD times the ISO weighting's |W|², whose "
                        "integral is a_w²; red dashed: the weighting's gain |W(f)| (right axis). Wk passes 4-16 Hz "
                        "(whole-body vertical), Wh falls as 1/f above 16 Hz (hand-arm).", size=8.5)]
    return Page(f"7  Comfort and road holding — {case_title(cfg)}", blocks,
                subtitle="ISO 2631-1 / ISO 5349-1 comfort, Directive 2002/44/EC exposure and road holding",
                bookmark=(SECTIONS[6], case_title(cfg)))


def speed_page(cfgs, riding_time_h: float = 1.0) -> Page:
    """Wk/Wh RMS and DLC against speed for every case (batched :func:`freqscoot.metrics.evaluate`)."""
    where = "; ".join(f"{case_title(c)}: {operating_point_text(c).split(', ', 1)[1]}" for c in cfgs)
    return Page(SECTIONS[7], [
        Paragraph(f"Each case on its own road ({where}), all other parameters as in the case; 32 speeds, one "
                  "batched evaluation per case. Dots: the case's own speed (the values of section 7)."),
        Plot(lambda fig: speed_figure(cfgs, fig=fig, riding_time_h=riding_time_h), 5.6),
        Paragraph("The road input's temporal PSD G_d(n0)·n0²·v/f² grows with speed and its cut-off v/λ_min moves up, "
                  "so a_w and DLC grow with speed; the wheelbase filter v/p moves its notches through the modes, "
                  "which gives the ripples.", size=8.5)],
        subtitle="ISO 2631-1 Wk at the feet, ISO 5349-1 Wh at the grip, dynamic load coefficient per tire",
        bookmark=(SECTIONS[7], ""))


# ----------------------------------------------------------------------------- build

def _input_tomls(configs, cfgs) -> list[Path]:
    """Files the configurations were read from (case names are package data, not inputs)."""
    paths = []
    for item, cfg in zip(configs, cfgs):
        src = cfg.source if isinstance(item, Config) else item
        if isinstance(src, (str, os.PathLike)) and str(src) not in CASES and Path(src).exists():
            paths.append(Path(src))
    return paths


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def report_pages(cfgs, settings: dict, say=lambda _m: None):
    """The report's pages in order (a generator: each time-domain record is freed after its page)."""
    yield title_page(cfgs, settings)
    for c in cfgs:
        say(f"report: parameters ({case_title(c)})")
        yield parameter_page(c)
    for c in cfgs:
        say(f"report: modes vs the paper ({case_title(c)})")
        yield modes_page(c)
    for c in cfgs:
        say(f"report: direct PSDs ({case_title(c)})")
        yield FigurePage(psd_figure(c, title=f"4  Acceleration PSDs — {case_title(c)}"), (SECTIONS[3], case_title(c)))
    for c in cfgs:
        say(f"report: time-domain run, {settings['duration_s']:g} s at {settings['fs']:g} Hz ({case_title(c)})")
        sim = simulate(c, settings["duration_s"], settings["fs"], settings["seed"])
        fig = overlay_figure(c, sim, title=f"5  Time-domain run vs direct PSD — {case_title(c)}")
        del sim          # 120 s at 2 kHz is ~25 MB per case; do not keep it for section 6
        yield FigurePage(fig, (SECTIONS[4], case_title(c)))
    for c in cfgs:
        say(f"report: linearity check, classes {','.join(settings['linearity_classes'])}, "
            f"{settings['linearity_duration_s']:g} s each ({case_title(c)})")
        rows = linearity_check(c, road_classes=settings["linearity_classes"],
                               duration_s=settings["linearity_duration_s"],
                               speeds_kmh=[round(k * c["speed_kmh"], 1) for k in settings["linearity_speed_factors"]],
                               fs=LINEARITY_FS, seed=settings["seed"],
                               progress=lambda step: say(f"report: linearity check, {step}"))
        yield linearity_page(c, rows)
    for c in cfgs:
        say(f"report: comfort and road holding ({case_title(c)})")
        yield metrics_page(c)
    say("report: comfort and road holding against speed")
    yield speed_page(cfgs)


def report_metadata(cfgs, title: str = "freqscoot report") -> Metadata:
    """Document information of a report: title, subject naming the cases, creator with the version."""
    return Metadata(title=title, creator=f"freqscoot {_version()}",
                    subject="Vertical dynamics of a kick e-scooter (Asperti, Vignati, Braghin): "
                            + ", ".join(case_title(c) for c in cfgs),
                    keywords="e-scooter, vertical dynamics, ISO 8608, ISO 2631-1, PSD")


def output_format(out, fmt: str | None, field: str = "out_path") -> str:
    """``"pdf"`` or ``"html"``: ``fmt`` if given, else from the suffix of ``out``.

    Raises :class:`FreqscootError` naming ``field`` unless the suffix of ``out`` is one of
    that format's (:data:`FORMATS`; any of them without ``fmt``): a PDF named ``r.txt``
    is refused before any work, not written after it.
    """
    if fmt is not None and fmt not in ("pdf", "html"):
        raise FreqscootError("format", fmt, "must be pdf or html")
    check_suffix(field, out, [s for s, f in FORMATS.items() if fmt in (None, f)])
    return fmt or FORMATS[Path(out).suffix.lower()]


def write_document(pages, out, meta: Metadata, fmt: str, *, footer=None, field: str = "out_path") -> int:
    """Render pages to ``out`` as PDF or HTML; returns the page (PDF) or section (HTML) count."""
    if fmt == "html":
        return write_html(pages, out, meta, field=field)
    return write_pdf(pages, out, meta, footer=footer, field=field)


def build_report(configs, out_path, *, seed: int = 1, duration_s: float = 120.0, fs: float = 2000.0,
                 progress=None, linearity_classes=("A", "B", "C", "D", "E"),
                 linearity_duration_s: float = 30.0, linearity_speed_factors=(1.0, 1.5),
                 format: str | None = None) -> Path:
    """Write the report of one or more configurations, as PDF or as one HTML file.

    Parameters
    ----------
    configs : list of (str, Path or Config)
        Case names, TOML paths or configurations (a single one is accepted too).
    out_path : str or Path
        The PDF (or HTML) to write. Its directory is created if missing. The file is written to
        a temporary file beside it and moved into place only when complete, so a
        failed run leaves any previous report untouched and no partial file.
    seed : int
        Road seed of the time-domain and linearity runs.
    duration_s, fs : float
        Length [s] and sample rate [Hz] of the time-domain run of section 5.
    progress : callable(str), optional
        Called with one status line per step (the CLI prints them to stderr).
    linearity_classes : sequence of str
        ISO 8608 classes of the linearity check (section 6); each costs about 1 s per
        30 s of ``linearity_duration_s``.
    linearity_speed_factors : sequence of float
        Speeds of the linearity check as multiples of each case's speed [-] (the check is
        against road class and speed).
    linearity_duration_s : float
        Length of each linearity run [s] (at 2 kHz, :data:`LINEARITY_FS`).
    format : {"pdf", "html"}, optional
        Default from the suffix of ``out_path`` (``.pdf``: PDF, ``.html``/``.htm``: HTML; any
        other suffix is refused, as is one that does not match ``format``). The PDF has
        document metadata and a bookmark outline; the HTML is self-contained (figures as
        embedded SVG).

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    FreqscootError
        No configuration, an invalid one, invalid settings, ``out_path`` without the
        format's suffix, a directory or one of the input TOML files, or any error of the analyses.
    """
    t0 = time.perf_counter()
    say = progress or (lambda _msg: None)
    if isinstance(configs, (str, os.PathLike, Config)):
        configs = [configs]
    configs = list(configs)
    if not configs:
        raise FreqscootError("configs", configs, "must name at least one case or TOML file")
    # Check everything cheap before the first expensive step, so a typo fails at once.
    duration_s = check_positive("duration_s", duration_s)
    fs = check_positive("fs", fs)
    linearity_duration_s = check_positive("linearity_duration_s", linearity_duration_s)
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise FreqscootError("seed", seed, "must be a non-negative integer")
    linearity_speed_factors = tuple(check_positive("linearity_speed_factors", x) for x in linearity_speed_factors)
    linearity_classes = tuple(str(c).upper() for c in linearity_classes)
    if not linearity_classes:
        raise FreqscootError("linearity_classes", linearity_classes, "must name at least one ISO 8608 class")
    for c in linearity_classes:
        class_gd_n0(c)
    cfgs = [load_config(c) for c in configs]
    out = Path(out_path)
    fmt = output_format(out, format)
    if any(_same_file(out, p) for p in _input_tomls(configs, cfgs)):
        raise FreqscootError("out_path", str(out), "is one of the input TOML files; choose another output name")
    settings = {"seed": seed, "duration_s": duration_s, "fs": fs, "linearity_classes": linearity_classes,
                "linearity_duration_s": linearity_duration_s, "linearity_speed_factors": linearity_speed_factors,
                "date": _dt.date.today().isoformat()}
    n = write_document(report_pages(cfgs, settings, say), out, report_metadata(cfgs), fmt,
                       footer=lambda k: f"freqscoot {_version()} · {settings['date']} · page {k}")
    say(f"report: wrote {out} ({n} {'pages' if fmt == 'pdf' else 'sections'}, {time.perf_counter() - t0:.1f} s)")
    return out
