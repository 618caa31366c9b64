"""The PDF report: one A4 portrait document per run, written atomically.

Sections (each holds one page or more per case, cases in the order given, so the
cases of one section can be compared page by page):

1. title page: version, date, cases, run settings, model summary;
2. configuration: every parameter with unit and source;
3. modes vs the paper, with the note on the 1.5 bar rear-wheel mode;
4. direct acceleration PSDs (paper Figs. 4-5);
5. time-domain run vs direct PSD;
6. linearity check: contact loss and nonlinear-vs-linear PSD deviation by road class.

Text pages are set in a monospaced font so tables need no layout engine: columns are
padded to fixed widths and long cells wrap onto continuation lines.
"""

from __future__ import annotations

import datetime as _dt
import numbers
import os
import textwrap
import time
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_pdf import PdfPages

from ..analysis import POINTS, modes
from ..config import CASES, Config, load_config, parameter_table
from ..model.delay import pade_error
from ..errors import FreqscootError, check_positive
from ..files import atomic_open
from ..linearity import linearity_check
from ..paper import (PAPER_CUTOFF_HZ, PAPER_MODES, PAPER_WHEELBASE_FILTER_HZ, rear_wheel_gap, road_cutoff_hz,
                     wheelbase_filter_hz)
from ..road import class_gd_n0
from ..simulation import simulate
from .figures import (A4_PORTRAIT_IN, STYLE, case_name, case_title, linearity_figure, new_figure, overlay_figure,
                      psd_figure)

#: Monospaced font of text pages: ships with matplotlib, so it is always there, and has
#: the glyphs the parameter sources use (², λ, ≈, ·, —).
MONO = "DejaVu Sans Mono"
#: Body font size of text pages [pt]: above the 8 pt floor, and a parameter table still
#: fits one page.
TEXT_PT = 9
#: Text block of a page: left edge and width as figure fractions, top and bottom too.
_TEXT_X, _TEXT_W, _TEXT_TOP, _TEXT_BOTTOM = 0.07, 0.86, 0.905, 0.04
#: Characters per line and lines per page: DejaVu Sans Mono advances 0.602 em per
#: character; lines are 1.2 em apart.
TEXT_COLUMNS = int(_TEXT_W * A4_PORTRAIT_IN[0] * 72 / (0.602 * TEXT_PT))
TEXT_LINES = int((_TEXT_TOP - _TEXT_BOTTOM) * A4_PORTRAIT_IN[1] * 72 / (1.2 * TEXT_PT))
#: Characters per line of 10 pt proportional prose (title page): DejaVu Sans averages
#: about 0.55 em per character of English text.
PROSE_COLUMNS = 92
#: A rear-wheel mode further than this from the paper's value gets the explanatory note.
REAR_WHEEL_NOTE_TOLERANCE = 0.05
#: A rider standing on the deck, near the rear axle, puts well over a quarter of the
#: total weight on the rear wheel; a fitted rear load below this share (or above the
#: total) is declared implausible.
PLAUSIBLE_REAR_LOAD_SHARE = (0.25, 1.0)
#: Integrator of the nonlinear tire force is explicit and tuned for 2 kHz (see
#: :mod:`freqscoot.simulation`), so the linearity runs keep that rate whatever ``fs`` is.
LINEARITY_FS = 2000.0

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


# ----------------------------------------------------------------------------- text pages

def table_lines(header, rows, widths, *, align=None) -> list[str]:
    """A fixed-width text table; cells longer than their column wrap onto extra lines.

    Parameters
    ----------
    header : sequence of str
    rows : sequence of sequences
        Cells are converted with ``str``.
    widths : sequence of int
        Column widths [characters].
    align : sequence of {"<", ">"}, optional
        Per-column alignment; default left.

    Returns
    -------
    list of str
        Header, a rule, then the rows.
    """
    align = align or ["<"] * len(widths)

    def fmt(cells):
        wrapped = [textwrap.wrap(str(c), w) or [""] for c, w in zip(cells, widths)]
        height = max(len(c) for c in wrapped)
        return ["  ".join(f"{(c[i] if i < len(c) else ''):{a}{w}}" for c, w, a in zip(wrapped, widths, align)).rstrip()
                for i in range(height)]

    lines = fmt(header)
    lines.append("  ".join("-" * w for w in widths))
    for row in rows:
        lines.extend(fmt(row))
    return lines


def paragraph(text: str, width: int = TEXT_COLUMNS) -> list[str]:
    """``text`` wrapped to ``width`` characters (a blank line where the text has one)."""
    return [line for p in text.split("\n") for line in (textwrap.wrap(p, width) or [""])]


def _text_figure(title: str, subtitle: str, lines: list[str]):
    """An A4 page with a bold title, a grey subtitle and ``lines`` in monospace below."""
    with mpl.rc_context(STYLE):
        fig = new_figure(A4_PORTRAIT_IN)
        fig.text(_TEXT_X, 0.955, title, fontsize=13, weight="bold", va="top")
        if subtitle:
            fig.text(_TEXT_X, 0.93, subtitle, fontsize=9, va="top", color="0.3")
        fig.text(_TEXT_X, _TEXT_TOP, "\n".join(lines), family=MONO, fontsize=TEXT_PT, va="top",
                 linespacing=1.2)
    return fig


def text_pages(title: str, lines: list[str], *, subtitle: str = "") -> list:
    """As many text pages as ``lines`` need, the title marked "(continued)" after the first."""
    chunks = [lines[i:i + TEXT_LINES] for i in range(0, max(len(lines), 1), TEXT_LINES)]
    return [_text_figure(title + (" (continued)" if k else ""), subtitle, chunk) for k, chunk in enumerate(chunks)]


def _last_width(*widths: int) -> int:
    """Width left for a table's last column after ``widths`` and the 2-character gaps."""
    return TEXT_COLUMNS - sum(widths) - 2 * len(widths)


def _fmt_value(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _fmt_paper(table: dict, key) -> str:
    return f"{table[key]:g}" if key in table else "—"


def _pct(model: float, ref: float | None) -> str:
    return "—" if ref is None else f"{100 * (model - ref) / ref:+.1f}"


# ----------------------------------------------------------------------------- sections

def title_page(cfgs, settings: dict):
    """Title page: version, date, cases, settings, model summary and contents."""
    with mpl.rc_context(STYLE):
        fig = new_figure(A4_PORTRAIT_IN)
        fig.text(0.5, 0.90, "freqscoot report", ha="center", fontsize=24, weight="bold")
        fig.text(0.5, 0.865, "Vertical dynamics of a kick e-scooter on distributed road irregularity",
                 ha="center", fontsize=13)
        fig.text(0.5, 0.842, "after Asperti, Vignati, Braghin, Modeling of the Vertical Dynamics of a Kick "
                             "e-Scooter on Distributed Road Irregularity", ha="center", fontsize=9, style="italic")
        fig.text(0.5, 0.81, f"freqscoot {_version()}  ·  {settings['date']}", ha="center", fontsize=11)
        cases = table_lines(
            ("case", "description", "source", "v [km/h]", "p [bar]", "road"),
            [(case_title(c), c.get("description", "—"), "built-in" if c.source in CASES else c.source,
              f"{c['speed_kmh']:g}", f"{c['tire_pressure_bar']:g}", c["road_class"]) for c in cfgs],
            (19, _last_width(19, 16, 8, 7, 4), 16, 8, 7, 4), align=("<", "<", "<", ">", ">", "<"))
        run = paragraph(
            f"Time-domain check: {settings['duration_s']:g} s at {settings['fs']:g} Hz, road seed "
            f"{settings['seed']}. Linearity check: road classes {', '.join(settings['linearity_classes'])}, "
            f"{settings['linearity_duration_s']:g} s at {LINEARITY_FS:g} Hz, same seed, at the case speed × "
            f"{', '.join(f'{k:g}' for k in settings['linearity_speed_factors'])}.", PROSE_COLUMNS)
        contents = ["1  Title page", "2  Configuration and parameters", "3  Vibration modes vs the paper",
                    "4  Acceleration PSDs (paper Figs. 4-5)", "5  Time-domain run vs direct PSD",
                    "6  Linearity check", "7  Comfort and road holding"]
        y = 0.76
        for heading, body, family in (("Cases", cases, MONO), ("Run settings", run, None),
                                      ("Model", paragraph(MODEL_SUMMARY, PROSE_COLUMNS), None),
                                      ("Contents", contents, None)):
            fig.text(_TEXT_X, y, heading, fontsize=12, weight="bold", va="top")
            fig.text(_TEXT_X, y - 0.025, "\n".join(body), va="top", linespacing=1.35,
                     fontsize=TEXT_PT if family else 10, family=family or "sans-serif")
            # Advance by the block height: line pitch over the page height, plus a gap.
            pt = TEXT_PT if family else 10
            y -= 0.025 + len(body) * 1.35 * pt / 72 / A4_PORTRAIT_IN[1] + 0.035
    return fig


def parameter_pages(cfg: Config) -> list:
    """Every parameter of ``cfg`` with value, unit and source (long sources wrapped)."""
    rows = [(path, _fmt_value(value), unit, source) for path, value, unit, source in parameter_table(cfg)]
    lines = paragraph(f"Source: {cfg.source}" + (f" — {cfg['description']}" if cfg.get("description") else ""))
    lines += [""] + table_lines(("parameter", "value", "unit", "source"), rows, (29, 7, 9, _last_width(29, 7, 9)),
                                align=("<", ">", "<", "<"))
    return text_pages(f"2  Configuration — {case_title(cfg)}", lines,
                      subtitle="SI units as named; 'calibrated' parameters were fitted to the paper's modes")


def rear_wheel_note(cfg: Config, model_hz: dict) -> str | None:
    """Why the rear-wheel mode misses the paper, or None when it does not (within 5 %).

    The numbers come from :func:`freqscoot.paper.rear_wheel_gap` at the paper's value.
    """
    paper_hz = PAPER_MODES.get(case_name(cfg) or "", {}).get("rear_wheel")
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


def modes_page(cfg: Config):
    """Mode table against the paper's Section 4 values, and the rear-wheel note."""
    name = case_name(cfg)
    paper = PAPER_MODES.get(name or "", {})
    ms = modes(cfg)
    rows = [(m.label, f"{m.frequency_hz:.2f}", f"{m.damping_ratio:.3f}", _fmt_paper(paper, m.character),
             _pct(m.frequency_hz, paper.get(m.character))) for m in ms]
    lines = table_lines(("mode", "model [Hz]", "damping ratio [-]", "paper [Hz]", "difference [%]"), rows,
                        (14, 11, 17, 10, 14), align=("<", ">", ">", ">", ">"))
    fw, fc = wheelbase_filter_hz(cfg), road_cutoff_hz(cfg)
    lines += ["", *table_lines(("paper Eq. 3 / Section 4", "model [Hz]", "paper [Hz]", "difference [%]"),
                               [("wheelbase filter v/p", f"{fw:.2f}", _fmt_paper(PAPER_WHEELBASE_FILTER_HZ, name),
                                 _pct(fw, PAPER_WHEELBASE_FILTER_HZ.get(name))),
                                ("road cut-off v/λ_min", f"{fc:.2f}", _fmt_paper(PAPER_CUTOFF_HZ, name),
                                 _pct(fc, PAPER_CUTOFF_HZ.get(name)))],
                               (24, 11, 10, 14), align=("<", ">", ">", ">"))]
    tau = cfg["wheelbase_m"] / (cfg["speed_kmh"] / 3.6)
    band = np.linspace(0.5, 100.0, 800)
    pade_rows = []
    for order in (4, 8, 12, 16):
        e = pade_error(tau, order, band)
        pade_rows.append((f"{order}", f"{e['valid_up_to_hz']:.1f}", f"{e['max_abs_error']:.3f}"))
    lines += ["", f"Wheelbase delay τ = p/v = {1e3 * tau:.1f} ms: exact e^(-j2πfτ) in all PSDs; Padé "
              "approximants for rational (time-domain) use:",
              *table_lines(("Padé order", "error < 1 % up to [Hz]", "max |error| 0.5-100 Hz [-]"), pade_rows,
                           (10, 22, 26), align=(">", ">", ">"))]
    lines += [""] + paragraph(
        "Labels follow each mode's energy (frame-dominated modes are wheel hops, named after the tire that "
        "stores more strain energy), not its frequency. The paper names three modes in its Section 4: the "
        "pitch mode (seen in its Fig. 5 only), the front-wheel and the rear-wheel mode."
        + ("" if paper else " This configuration has no paper case, so there is nothing to compare with."))
    note = rear_wheel_note(cfg, {m.character: m.frequency_hz for m in ms})
    if note:
        lines += ["", "Rear-wheel mode:"] + paragraph(note)
    return text_pages(f"3  Modes vs the paper — {case_title(cfg)}", lines,
                      subtitle="Undamped natural frequencies |λ|/2π and damping ratios of the linearised model")


def linearity_page(cfg: Config, rows: list[dict]):
    """Linearity table with :func:`linearity_figure` beneath, on one page."""
    table = table_lines(
        ("class", "v [km/h]", "loss F [%]", "loss R [%]", *POINTS, "max [dB]"),
        [(r["road_class"], f"{r['speed_kmh']:g}", f"{100 * r['contact_loss_front']:.2f}",
          f"{100 * r['contact_loss_rear']:.2f}", *(f"{r['psd_deviation_db'][p]:.2f}" for p in POINTS),
          f"{r['max_psd_deviation_db']:.2f}") for r in rows],
        (5, 8, 10, 10, 9, 9, 6, 9, 8), align=("<",) + (">",) * 8)
    lines = table + [""] + paragraph(
        "Same road (same seed) through the linear model and the nonlinear one (Table 1 tire law about the "
        "static deflection, no force once a tire unloads). Loss F/R: share of time the front/rear tire is "
        "off the road. Point columns: mean |10·log10(S_nonlinear/S_linear)| of Welch PSDs from 1 Hz to "
        "min(100 Hz, v/λ_min) "
        "[dB], df/f weighted. The linearised PSDs of sections 4-5 hold where both stay small.")
    fig = _text_figure(f"6  Linearity check — {case_title(cfg)}",
                       "Nonlinear vs linearised tires on ISO 8608 roads", lines)
    # The plot takes the lower 60 %: the table above holds one line per road class.
    linearity_figure(rows, fig=fig.subfigures(2, 1, height_ratios=[0.4, 0.6])[1], title="")
    return fig


def metrics_page(cfg: Config, riding_time_h: float = 1.0):
    """Comfort (ISO 2631-1, ISO 5349-1, 2002/44/EC) and road-holding metrics of one case."""
    from ..metrics import describe_operating_point, metrics_json

    m = metrics_json(cfg, riding_time_h=riding_time_h)
    d, h = m["deck"], m["handlebar"]
    rows = [("feet (deck)", "Wk", f"{d['wk_rms']:.3f}", f"{d['rms']:.3f}", f"{d['a8']:.3f}", d["exposure"]),
            ("hands (handlebar)", "Wh", f"{h['wh_rms']:.3f}", f"{h['rms']:.3f}", f"{h['a8']:.3f}", h["exposure"])]
    lines = table_lines(("interface", "weighting", "a_w [m/s²]", "rms [m/s²]", "A(8) [m/s²]", "2002/44/EC"), rows,
                        (18, 9, 10, 10, 11, 20), align=("<", "<", ">", ">", ">", "<"))
    lines += ["", f"ISO 2631-1 Annex C comfort reaction at the feet: {d['comfort']}.", ""]
    lines += table_lines(("tire", "DLC [-]", "P(contact loss) [-]", "deflection rms [mm]", "hub rms [m/s²]"),
                         [(end, f"{m[end]['dlc']:.3f}", f"{m[end]['contact_loss_probability']:.2e}",
                           f"{1e3 * m[end]['deflection_rms_m']:.3f}", f"{m[end]['hub_rms']:.3f}")
                          for end in ("front", "rear")], (6, 9, 20, 20, 15), align=("<", ">", ">", ">", ">"))
    lines += [""] + paragraph(
        f"Weighted RMS a_w = sqrt(∫|W|²S df) from the direct PSDs at the rider's interfaces (deck, or the "
        f"isolation plate when fitted; handlebar, or the grip sleeve). A(8) for {riding_time_h:g} h of riding "
        "a day against the Directive's action/limit values (whole body 0.5/1.15, hand-arm 2.5/5 m/s²). "
        "DLC = σ(dynamic tire load)/static load; contact-loss probability under the Gaussian assumption, "
        "½·erfc(1/(√2·DLC)).")
    return text_pages(f"7  Comfort and road holding — {case_title(cfg)}", lines,
                      subtitle=f"Operating point: {describe_operating_point(m['operating_point'])}")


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


def build_report(configs, out_path, *, seed: int = 1, duration_s: float = 120.0, fs: float = 2000.0,
                 progress=None, linearity_classes=("A", "B", "C", "D", "E"),
                 linearity_duration_s: float = 30.0, linearity_speed_factors=(1.0, 1.5)) -> Path:
    """Write the PDF report of one or more configurations.

    Parameters
    ----------
    configs : list of (str, Path or Config)
        Case names, TOML paths or configurations (a single one is accepted too).
    out_path : str or Path
        The PDF to write. Its directory is created if missing. The file is written to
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

    Returns
    -------
    Path
        ``out_path``.

    Raises
    ------
    FreqscootError
        No configuration, an invalid one, invalid settings, ``out_path`` a directory or
        one of the input TOML files, or any error of the analyses.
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
    if any(_same_file(out, p) for p in _input_tomls(configs, cfgs)):
        raise FreqscootError("out_path", str(out), "is one of the input TOML files; choose another output name")
    settings = {"seed": seed, "duration_s": duration_s, "fs": fs, "linearity_classes": linearity_classes,
                "linearity_duration_s": linearity_duration_s, "linearity_speed_factors": linearity_speed_factors,
                "date": _dt.date.today().isoformat()}
    n_pages = 0
    with atomic_open(out, "wb", field="out_path") as fh:
        with PdfPages(fh, metadata={"Title": "freqscoot report", "Creator": f"freqscoot {_version()}"}) as pdf:
            def emit(figs):
                nonlocal n_pages
                for fig in figs if isinstance(figs, list) else [figs]:
                    n_pages += 1
                    fig.text(0.5, 0.012, f"freqscoot {_version()} · {settings['date']} · page {n_pages}",
                             ha="center", fontsize=8, color="0.4")
                    pdf.savefig(fig)

            say(f"report: {len(cfgs)} case(s): {', '.join(case_title(c) for c in cfgs)}")
            emit(title_page(cfgs, settings))
            for c in cfgs:
                say(f"report: parameters ({case_title(c)})")
                emit(parameter_pages(c))
            for c in cfgs:
                say(f"report: modes vs the paper ({case_title(c)})")
                emit(modes_page(c))
            for c in cfgs:
                say(f"report: direct PSDs ({case_title(c)})")
                emit(psd_figure(c, title=f"4  Acceleration PSDs — {case_title(c)}"))
            for c in cfgs:
                say(f"report: time-domain run, {duration_s:g} s at {fs:g} Hz ({case_title(c)})")
                sim = simulate(c, duration_s, fs, seed)
                emit(overlay_figure(c, sim, title=f"5  Time-domain run vs direct PSD — {case_title(c)}"))
                del sim          # 120 s at 2 kHz is ~25 MB per case; do not keep it for section 6
            for c in cfgs:
                say(f"report: linearity check, classes {','.join(linearity_classes)}, "
                    f"{linearity_duration_s:g} s each ({case_title(c)})")
                rows = linearity_check(c, road_classes=linearity_classes, duration_s=linearity_duration_s,
                                       speeds_kmh=[round(k * c["speed_kmh"], 1) for k in linearity_speed_factors],
                                       fs=LINEARITY_FS, seed=seed)
                emit(linearity_page(c, rows))
            for c in cfgs:
                say(f"report: comfort and road holding ({case_title(c)})")
                emit(metrics_page(c))
    say(f"report: wrote {out} ({n_pages} pages, {time.perf_counter() - t0:.1f} s)")
    return out
