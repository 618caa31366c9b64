"""Report figures as plain matplotlib :class:`~matplotlib.figure.Figure` objects.

No pyplot: every function builds its own ``Figure`` with an Agg canvas attached, so
importing this module or calling its functions leaves matplotlib's global state alone
(backend, pyplot's figure registry, ``rcParams``). The figures display in Jupyter, save
with ``fig.savefig(...)`` and go straight into a ``PdfPages``.

Sizes default to an A4 portrait page with fonts of at least 8 pt, so that a page of
the PDF report stays legible when printed.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.text import Text
from matplotlib.transforms import Bbox, blended_transform_factory

from ..analysis import POINTS, modes, psd
from ..config import load_config
from ..errors import FreqscootError, check_positive
from ..linearity import psd_deviation_db
from ..paper import PAPER_CUTOFF_HZ, PAPER_WHEELBASE_FILTER_HZ, paper_case, road_cutoff_hz, wheelbase_filter_hz
from ..spectra.welch import welch_psd

#: A4 portrait [in].
A4_PORTRAIT_IN = (8.27, 11.69)
#: Band of the paper's Figures 4 and 5 [Hz].
PSD_BAND_HZ = (1.0, 100.0)
#: Welch bin spacing [Hz]: resolves the ≈6-8 Hz wheelbase ripple with ≥ 12 bins per period.
WELCH_RESOLUTION_HZ = 0.5
#: Decades shown below a panel's maximum: the wheelbase-filter notches reach 1e-8 of
#: the peak, and showing them all would flatten the part of the curve that matters.
_Y_DECADES = 7.0

POINT_TITLES = {"front_hub": "Front hub", "rear_hub": "Rear hub", "deck": "Deck centre",
                "handlebar": "Handlebar"}

#: Font sizes (pt) used while a figure is built; every size is ≥ 8 pt for print.
STYLE = {"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "xtick.labelsize": 8,
         "ytick.labelsize": 8, "legend.fontsize": 8, "figure.titlesize": 12}

#: Colours: model (direct) PSD, Welch estimate, cut-off, wheelbase-filter lines.
_C_DIRECT, _C_WELCH, _C_CUTOFF, _C_WHEELBASE = "black", "C0", "C3", "0.75"


def case_name(cfg) -> str | None:
    """The configuration's ``case`` key, or None (user TOMLs may leave it out)."""
    name = cfg.get("case")
    return str(name) if name else None


def case_title(cfg, *, short: bool = False) -> str:
    """A short display name: the case key where the configuration is that shipped case (or the key
    names none); a changed copy of a shipped case by its file name and the case it came from
    (``"mine (from paper-2.5bar-23kmh)"``, or with ``short`` (a memo's columns) ``"mine"``;
    ``"paper-2.5bar-23kmh (modified)"`` where it is not a file of another name); else the file
    name, else the source."""
    from ..config import differences_from_case
    from ..files import config_input

    # A file's name without its suffix; a case name or "<dict>" as it is ("paper-1.5bar-17kmh" has none).
    f = config_input(cfg)
    name, stem = case_name(cfg), f.stem if f is not None else str(cfg.source)
    if not name:
        return stem
    if not differences_from_case(cfg):
        return name
    if stem == name:
        return f"{name} (modified)"
    return stem if short else f"{stem} (from {name})"


def new_figure(figsize=A4_PORTRAIT_IN) -> Figure:
    """A pyplot-free Figure with an Agg canvas (renders in Jupyter and to files)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _positive(S) -> np.ndarray:
    """S with non-positive values as NaN: on log axes the curve then ends cleanly
    where the road has no content (above v/λ_min the direct PSD is exactly 0)."""
    S = np.asarray(S, dtype=float)
    return np.where(S > 0, S, np.nan)


def _set_ylim(ax, *curves, headroom: float = 30.0) -> None:
    """Log y-range from ``headroom`` × the panel's largest value down ``_Y_DECADES`` (or the smallest value)."""
    vals = np.concatenate([np.ravel(c)[np.isfinite(c) & (np.asarray(c) > 0)] for c in curves])
    if vals.size:
        # Headroom above the maximum (1.5 decades by default) keeps labels inside the panel.
        top = headroom * vals.max()
        ax.set_ylim(max(vals.min() / 3.0, 30.0 * vals.max() * 10 ** -_Y_DECADES), top)


def psd_panels(fig, units: dict, *, band=PSD_BAND_HZ, top=0.895, bottom=0.30) -> dict:
    """The 2×2 grid of log-log acceleration-PSD axes, one per point of :data:`POINTS`.

    Shared by :func:`psd_figure` and :func:`overlay_figure` so both read alike.

    Parameters
    ----------
    fig : Figure or SubFigure
    units : dict
        Point name -> unit of the signal (e.g. ``"m/s²"``); the y label is (unit)²/Hz.
    band : (float, float)
        Frequency range [Hz].
    top, bottom : float
        Figure fractions the grid occupies; the space below is for the legend and caption.

    Returns
    -------
    dict
        Point name -> Axes, in the order of :data:`POINTS`.
    """
    grid = fig.subplots(2, 2, sharex=True, gridspec_kw=dict(left=0.10, right=0.97, top=top, bottom=bottom,
                                                            hspace=0.18, wspace=0.30))
    axes = {}
    for ax, name in zip(grid.flat, POINTS):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(*band)
        ax.set_title(POINT_TITLES.get(name, name))
        ax.set_ylabel(f"PSD [({units[name]})²/Hz]")
        ax.grid(True, which="major", alpha=0.4, lw=0.6)
        ax.grid(True, which="minor", alpha=0.15, lw=0.4)
        # Ticks are created lazily at draw time, possibly outside STYLE: fix their size here.
        ax.tick_params(labelsize=8)
        axes[name] = ax
    for ax in grid[1]:
        ax.set_xlabel("Frequency [Hz]")
    return axes


def _mark_cutoff(ax, fc: float):
    """Dashed line at the road cut-off v/λ_min, labelled on the panel; returns the label, or
    None when the cut-off lies outside the panel's band (e.g. the numerical λ_min of the
    enveloping road model), where a label would land in the next panel."""
    lo, hi = ax.get_xlim()
    if not lo <= fc <= hi:
        return None
    ax.axvline(fc, color=_C_CUTOFF, ls="--", lw=1.0, label=f"road cut-off v/λ_min = {fc:.1f} Hz")
    # Top right of the line: mode labels sit in rows along the top or, above the cut-off, at the bottom.
    return ax.text(fc, 0.98, "v/λ_min ", transform=blended_transform_factory(ax.transData, ax.transAxes),
                   rotation=90, va="top", ha="left", color=_C_CUTOFF, fontsize=8)


def _mark_wheelbase(ax, fw: float, fmax: float) -> None:
    """Light lines at the wheelbase-filter frequency v/p and its multiples up to ``fmax``."""
    for k in range(1, int(fmax // fw) + 1):
        ax.axvline(k * fw, color=_C_WHEELBASE, lw=0.7, zorder=0,
                   label=f"wheelbase filter v/p = {fw:.2f} Hz and multiples" if k == 1 else None)


#: Rows of mode labels along the top of a PSD panel, and the label gap [pt].
_LABEL_ROWS, _LABEL_GAP_PT = 4, 4.0


def _mark_modes(ax, f, S, mode_hz: dict, obstacles=()) -> None:
    """Markers at the model's mode frequencies: on the curve where it has road input,
    else on the bottom edge (a mode above v/λ_min is not excited by the road).

    Labels of excited modes sit in rows along the panel's top (the y range leaves 1.5
    decades of headroom), each joined to its marker by a thin leader, and are placed by
    their measured extents so that no two overlap, nor the ``obstacles`` (e.g. the cut-off
    label): close modes, like the suspension case's wheel hop and two rear-bounce modes,
    stay readable. Labels of modes above the cut-off stand upright at the bottom, moved
    right past each other when they would touch."""
    logS = np.log(np.where(S > 0, S, np.nan))
    edge = blended_transform_factory(ax.transData, ax.transAxes)
    renderer = ax.figure.canvas.get_renderer()
    placed = [o.get_window_extent(renderer) for o in obstacles if o is not None]
    frame = ax.get_window_extent(renderer)
    pt = ax.figure.dpi / 72.0                           # display pixels per point
    for label, fm in sorted(mode_hz.items(), key=lambda kv: kv[1]):
        y = np.exp(np.interp(np.log(fm), np.log(f), logS)) if f[0] <= fm <= f[-1] else np.nan
        if np.isfinite(y):
            ax.plot([fm], [y], marker="v", ms=6, color="C1", mec="k", mew=0.5, ls="none", zorder=5)
            x_axes = ax.transAxes.inverted().transform(ax.transData.transform((fm, y)))[0]
            ann = ax.annotate(f"{label}\n{fm:.1f} Hz", (fm, y), xytext=(x_axes, 0.985), textcoords="axes fraction",
                              ha="center", va="top", fontsize=8, color="C1", zorder=6,
                              bbox=dict(boxstyle="square,pad=0.05", fc="white", ec="none", alpha=0.85),
                              arrowprops=dict(arrowstyle="-", color="C1", lw=0.5, alpha=0.7, shrinkA=1, shrinkB=4))
            _place(ann, renderer, placed, frame, pt, rows=_LABEL_ROWS)
        else:
            ax.plot([fm], [0.0], marker="^", ms=6, color="C1", mec="k", mew=0.5, ls="none",
                    transform=edge, clip_on=False, zorder=5)
            ann = ax.annotate(f"{label} {fm:.1f} Hz\n(above v/λ_min)", (fm, 0.04), xycoords=edge, xytext=(0, 0),
                              textcoords="offset points", rotation=90, ha="left", va="bottom", fontsize=8,
                              color="C1")
            for _ in range(12):
                bb = _text_extent(ann, renderer, _LABEL_GAP_PT * pt / 2)
                hit = [p for p in placed if bb.overlaps(p)]
                if not hit:
                    break
                ann.xyann = (ann.xyann[0] + (max(p.x1 for p in hit) - bb.x0) / pt + _LABEL_GAP_PT, 0)
            placed.append(_text_extent(ann, renderer, _LABEL_GAP_PT * pt / 2))


#: Sideways shifts tried for a label, nearest first [pt].
_SHIFTS_PT = tuple(sorted((k * 3.0 for k in range(-24, 25)), key=abs))


def _text_extent(ann, renderer, pad_px: float = 0.0):
    """Window extent of an annotation's text alone (its own extent includes the leader line)."""
    ann.update_positions(renderer)
    bb = Text.get_window_extent(ann, renderer)
    return Bbox.from_extents(bb.x0 - pad_px, bb.y0 - pad_px, bb.x1 + pad_px, bb.y1 + pad_px)


def _place(ann, renderer, placed: list, frame, pt: float, rows: int) -> None:
    """Put a top-row label where it overlaps nothing placed: its own x first, then shifted
    sideways (up to 15 pt) row by row downwards, then up to 72 pt; the last resort is its own x
    in the last row."""
    x0, y0 = ann.xyann
    w_ax, h_ax = frame.width, frame.height
    # A small shift in a row beats a lower row; a lower row beats a large shift (a label far
    # from its mode, with crossing leaders, reads worse than one a row down).
    passes = [(row, [d for d in _SHIFTS_PT if abs(d) <= 15]) for row in range(rows)]
    passes += [(row, _SHIFTS_PT) for row in range(rows)]
    for row, shifts in passes:
        for shift_pt in shifts:
            ann.xyann = (x0 + shift_pt * pt / w_ax, y0 - row * 24 * pt / h_ax)
            bb = _text_extent(ann, renderer, _LABEL_GAP_PT * pt / 2)
            if bb.x0 >= frame.x0 and bb.x1 <= frame.x1 and not any(bb.overlaps(p) for p in placed):
                placed.append(bb)
                return
    ann.xyann = (x0, y0 - (rows - 1) * 24 * pt / h_ax)
    placed.append(_text_extent(ann, renderer, _LABEL_GAP_PT * pt / 2))


#: Mode characters marked on the PSD plots: the rigid pitch mode, wheel hops and (with a
#: suspension) frame bounce; rider and hand-arm modes stay unmarked.
MARKED_MODE_WORDS = ("pitch", "wheel", "bounce")


def marked_modes(cfg) -> dict:
    """label -> frequency [Hz] of the modes the PSD plots mark: those whose character
    (:class:`~freqscoot.model.modes.Mode`) is a pitch, wheel or bounce mode. The label is
    shown, so a mode mixed near a veering reads as mixed (``pitch+rider_upper``)."""
    return {m.label: m.frequency_hz for m in modes(cfg) if any(w in m.character for w in MARKED_MODE_WORDS)}


def _legend_and_caption(fig, ax, caption: str, y: float = 0.255) -> None:
    """Figure-level legend under the panels (it would hide curves inside one), then the caption."""
    handles, labels = ax.get_legend_handles_labels()
    leg = fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, y), ncol=2, frameon=False)
    leg.set_in_layout(False)
    if caption:
        fig.text(0.08, y - 0.05, caption, va="top", ha="left", fontsize=9, linespacing=1.35)


def _wrap(text: str, width: int = 100) -> str:
    return "\n".join(textwrap.fill(p, width) for p in text.split("\n"))


def _paper_hint(table: dict, cfg, fmt: str = "≈{:g} Hz") -> str:
    name = paper_case(cfg)
    return f" (paper: {fmt.format(table[name])})" if name in table else ""


def _ride_description(cfg, road_class=None) -> str:
    return (f"{cfg['speed_kmh']:g} km/h, {cfg['tire_pressure_bar']:g} bar, rider {cfg['rider_mass_kg']:g} kg, "
            f"ISO 8608 class {(road_class or cfg['road_class']).upper()} road")


@mpl.rc_context(STYLE)
def psd_figure(config, f=None, *, figsize=A4_PORTRAIT_IN, title: str | None = None) -> Figure:
    """Direct acceleration PSDs at the four points, in the style of the paper's Figs. 4-5.

    Parameters
    ----------
    config : str, Path or Config
        Case name, TOML path or configuration.
    f : array_like, optional
        Frequencies [Hz], strictly increasing, > 0; default ``logspace(0, 2, 2048)``
        (1-100 Hz, even on the log axis).
    figsize : (float, float)
        Inches; default A4 portrait.
    title : str, optional
        Figure title; default names the case.

    Returns
    -------
    Figure
        2×2 log-log panels (front hub, rear hub, deck, handlebar) in (m/s²)²/Hz with the
        wheelbase-filter frequency v/p and its multiples (light lines), the road cut-off
        v/λ_min (dashed) and the pitch, wheel-hop and bounce modes (markers, labels
        kept apart; :func:`marked_modes`).
    """
    cfg = load_config(config)
    f = np.logspace(0, 2, 2048) if f is None else np.asarray(f, dtype=float)
    out = psd(cfg, f, outputs=POINTS)
    fw, fc = wheelbase_filter_hz(cfg), road_cutoff_hz(cfg)
    mode_hz = marked_modes(cfg)
    fig = new_figure(figsize)
    axes = psd_panels(fig, out.units, band=(f[0], f[-1]))
    for name, ax in axes.items():
        S = out.psd[name]
        ax.plot(f, _positive(S), color=_C_DIRECT, lw=1.1, label="model PSD (direct)")
        _mark_wheelbase(ax, fw, f[-1])
        cut = _mark_cutoff(ax, fc)
        # Before the labels (placed in axes coordinates); 3 decades above the maximum
        # hold about three rows of mode labels clear of the curve.
        _set_ylim(ax, S, headroom=1000.0)
        _mark_modes(ax, f, S, mode_hz, obstacles=[cut])
    fig.suptitle(title or f"Vertical acceleration PSDs — {case_title(cfg)}", y=0.975)
    fig.text(0.5, 0.935, _ride_description(cfg), ha="center", fontsize=9)
    modes_txt = ", ".join(f"{k} {v:.1f} Hz" for k, v in mode_hz.items())
    caption = _wrap(
        "Computed directly in frequency, S(f) = |H_f + H_r·exp(−j2πf·p/v)|²·G_d(f/v)/v, on the "
        "linearised model (no time-domain simulation).\n"
        f"Wheelbase filter v/p = {fw:.2f} Hz{_paper_hint(PAPER_WHEELBASE_FILTER_HZ, cfg)}: front and rear wheels "
        "see the same profile p/v apart, which ripples the spectrum with this period.\n"
        f"Road cut-off v/λ_min = {fc:.1f} Hz{_paper_hint(PAPER_CUTOFF_HZ, cfg)}: the road holds no wavelength "
        f"below λ_min = {cfg['lambda_min_m']:g} m, so there is no input above it.\n"
        f"Markers: model modes ({modes_txt}).")
    _legend_and_caption(fig, axes[POINTS[0]], caption)
    return fig


@dataclass(frozen=True)
class WelchComparison:
    """Welch PSDs of a simulated record beside the direct PSDs on the same bins.

    All arrays are restricted to the comparison band; dicts are keyed by point name.
    """

    frequency_hz: np.ndarray   #: Welch bin frequencies in the band [Hz]
    welch: dict                #: Welch PSD [(unit)²/Hz]
    lower: dict                #: lower bound of the Welch confidence interval [(unit)²/Hz]
    upper: dict                #: upper bound [(unit)²/Hz]
    direct: dict               #: direct (model) PSD on the same bins [(unit)²/Hz]
    units: dict                #: point -> signal unit
    deviation_db: dict         #: mean |10·log10(Welch/direct)|, df/f weighted [dB]
    ci_fraction: dict          #: fraction of bins with road input whose CI holds the direct PSD [-]
    confidence: float          #: level of the interval (0.95)
    dof: float                 #: Welch degrees of freedom per bin
    n_segments: int            #: averaged segments
    band_hz: tuple             #: comparison band [Hz]


def welch_vs_direct(config, sim, *, resolution_hz: float = WELCH_RESOLUTION_HZ,
                    band=PSD_BAND_HZ) -> WelchComparison:
    """Compare a time-domain run with the direct PSDs of the same configuration.

    Parameters
    ----------
    config : str, Path or Config
        The configuration ``sim`` was run with.
    sim : SimulationResult
        From :func:`freqscoot.simulation.simulate`; its road class and λ_min (in
        ``sim.meta``) are used for the direct PSD too, so overrides stay consistent.
    resolution_hz : float
        Largest Welch bin spacing [Hz].
    band : (float, float)
        Comparison band [Hz], ``0 < band[0] < band[1]``.

    Returns
    -------
    WelchComparison
        ``deviation_db`` from :func:`freqscoot.linearity.psd_deviation_db`; ``ci_fraction``
        over the bins where the direct PSD is > 0 (below v/λ_min): above the cut-off the
        model has no input at all and the record only numerical leakage, so those bins
        say nothing about agreement.
    """
    cfg = load_config(config)
    lo, hi = check_positive("band[0]", band[0]), check_positive("band[1]", band[1])
    if hi <= lo:
        raise FreqscootError("band", band, "must be (low, high) with 0 < low < high [Hz]")
    missing = [p for p in POINTS if p not in sim.outputs]
    if missing:
        raise FreqscootError("sim.outputs", missing[0], f"is missing; the comparison needs {', '.join(POINTS)}")
    w = welch_psd(np.stack([sim.outputs[p] for p in POINTS]), sim.sample_rate_hz, resolution_hz=resolution_hz)
    sel = (w.frequency_hz >= lo) & (w.frequency_hz <= hi)
    if sel.sum() < 2:
        raise FreqscootError("band", band, "holds fewer than two Welch bins; widen it or refine resolution_hz")
    f = w.frequency_hz[sel]
    meta = getattr(sim, "meta", {}) or {}
    d = psd(cfg, f, outputs=POINTS, road_class=meta.get("road_class"), lambda_min_m=meta.get("lambda_min_m"))
    welch, lower, upper = ({p: arr[i, sel] for i, p in enumerate(POINTS)} for arr in (w.psd, w.lower, w.upper))
    dev, frac = {}, {}
    for p in POINTS:
        dev[p] = psd_deviation_db(f, welch[p], d.psd[p], band=(lo, hi))
        has_input = d.psd[p] > 0
        inside = (lower[p] <= d.psd[p]) & (d.psd[p] <= upper[p])
        frac[p] = float(inside[has_input].mean()) if has_input.any() else float("nan")
    return WelchComparison(f, welch, lower, upper, dict(d.psd), dict(d.units), dev, frac, w.confidence,
                           float(w.dof), int(w.n_segments), (lo, hi))


@mpl.rc_context(STYLE)
def overlay_figure(config, sim, *, resolution_hz: float = WELCH_RESOLUTION_HZ, band=PSD_BAND_HZ,
                   figsize=A4_PORTRAIT_IN, title: str | None = None) -> Figure:
    """Welch PSD of a time-domain run, with its 95 % band, over the direct PSD.

    Parameters
    ----------
    config : str, Path or Config
        The configuration ``sim`` was run with.
    sim : SimulationResult
        From :func:`freqscoot.simulation.simulate`.
    resolution_hz, band
        As for :func:`welch_vs_direct`.
    figsize : (float, float)
        Inches; default A4 portrait.
    title : str, optional
        Figure title; default names the case.

    Returns
    -------
    Figure
        The same 2×2 panels as :func:`psd_figure`, each stating the mean |ΔdB| over the
        band and the fraction of bins whose confidence interval holds the direct PSD.
    """
    cfg = load_config(config)
    cmp = welch_vs_direct(cfg, sim, resolution_hz=resolution_hz, band=band)
    meta = getattr(sim, "meta", {}) or {}
    fc = road_cutoff_hz(cfg, meta.get("lambda_min_m"))
    f = cmp.frequency_hz
    level = f"{cmp.confidence:.0%}"
    fig = new_figure(figsize)
    axes = psd_panels(fig, cmp.units, band=cmp.band_hz)
    for name, ax in axes.items():
        ax.fill_between(f, cmp.lower[name], cmp.upper[name], color=_C_WELCH, alpha=0.25, lw=0,
                        label=f"Welch {level} confidence band")
        ax.plot(f, cmp.welch[name], color=_C_WELCH, lw=0.9, label="Welch PSD of the time-domain run")
        ax.plot(f, _positive(cmp.direct[name]), color=_C_DIRECT, ls="--", lw=1.0, label="model PSD (direct)")
        _mark_cutoff(ax, fc)
        ax.text(0.03, 0.97, f"mean |ΔdB| = {cmp.deviation_db[name]:.2f} dB\n"
                            f"direct in {level} CI: {cmp.ci_fraction[name]:.0%} of bins",
                transform=ax.transAxes, va="top", ha="left", fontsize=8,
                bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.7", alpha=0.9))
        _set_ylim(ax, cmp.direct[name], cmp.welch[name])
    fig.suptitle(title or f"Time-domain run vs direct PSD — {case_title(cfg)}", y=0.975)
    kind = "nonlinear tires" if getattr(sim, "nonlinear", False) else "linearised model"
    duration = len(sim.outputs[POINTS[0]]) / sim.sample_rate_hz
    fig.text(0.5, 0.935, f"{_ride_description(cfg, meta.get('road_class'))}; {duration:g} s at "
                         f"{sim.sample_rate_hz:g} Hz, seed {meta.get('seed', '?')}, {kind}",
             ha="center", fontsize=9)
    df = f[1] - f[0]
    worst = max(cmp.deviation_db, key=cmp.deviation_db.get)
    caption = _wrap(
        f"Welch: Hann segments of {df:.3g} Hz spacing, 50 % overlap, {cmp.n_segments} segments, "
        f"ν = {cmp.dof:.0f} degrees of freedom per bin; pointwise chi-square {level} interval.\n"
        f"Mean |ΔdB| = mean of |10·log10(S_Welch/S_direct)| over {cmp.band_hz[0]:g}-{cmp.band_hz[1]:g} Hz, "
        f"each bin weighted by df/f; largest at {POINT_TITLES.get(worst, worst).lower()}: "
        f"{cmp.deviation_db[worst]:.2f} dB. The CI fraction counts only bins with road input "
        f"(below v/λ_min = {fc:.1f} Hz); about {level} of them should fall inside, fewer near deep "
        "notches, where the window leaks power from the neighbouring bins.\n"
        "The time-domain run shares only the model matrices with the direct PSD (own road synthesis, "
        "exact wheelbase delay, exact discretisation), so their agreement checks both.")
    _legend_and_caption(fig, axes[POINTS[0]], caption)
    return fig


@mpl.rc_context(STYLE)
def linearity_figure(rows, *, fig=None, figsize=(8.27, 4.6), title: str | None = None):
    """Contact loss and PSD deviation, nonlinear vs linear run, against road class.

    Parameters
    ----------
    rows : list of dict
        From :func:`freqscoot.linearity.linearity_check`.
    fig : Figure or SubFigure, optional
        Draw into this (the PDF report puts the plot under its table); default a new Figure.
    figsize : (float, float)
        Inches, for a new Figure.
    title : str, optional
        Default "Where the linearisation holds"; ``""`` for none.

    Returns
    -------
    Figure or SubFigure
        Left: fraction of time each tire has lost contact [%]. Right: largest mean
        |ΔdB| over the four points [dB]. One line per speed.
    """
    rows = list(rows)
    if not rows:
        raise FreqscootError("rows", rows, "must hold at least one linearity_check row")
    fig = new_figure(figsize) if fig is None else fig
    classes = list(dict.fromkeys(r["road_class"] for r in rows))    # order of first appearance
    speeds = list(dict.fromkeys(r["speed_kmh"] for r in rows))
    ax_loss, ax_dev = fig.subplots(1, 2, gridspec_kw=dict(left=0.09, right=0.97, bottom=0.14, top=0.80,
                                                          wspace=0.28))
    for j, v in enumerate(speeds):
        sub = {r["road_class"]: r for r in rows if r["speed_kmh"] == v}
        x = [classes.index(c) for c in sub]
        colour = f"C{j}"
        ax_loss.plot(x, [100 * r["contact_loss_front"] for r in sub.values()], marker="o", color=colour,
                     label=f"front, {v:g} km/h")
        ax_loss.plot(x, [100 * r["contact_loss_rear"] for r in sub.values()], marker="s", ls="--",
                     color=colour, label=f"rear, {v:g} km/h")
        ax_dev.plot(x, [r["max_psd_deviation_db"] for r in sub.values()], marker="o", color=colour,
                    label=f"{v:g} km/h")
    for ax in (ax_loss, ax_dev):
        ax.set_xticks(range(len(classes)), classes)
        ax.set_xlim(-0.3, len(classes) - 0.7)
        ax.set_xlabel("ISO 8608 road class")
        ax.grid(True, alpha=0.4, lw=0.6)
        ax.tick_params(labelsize=8)
        ax.set_ylim(bottom=0)
        ax.legend(loc="upper left")
    loss_max = max(100 * max(r["contact_loss_front"], r["contact_loss_rear"]) for r in rows)
    ax_loss.set_ylim(0, max(1.0, 1.15 * loss_max))      # all-zero losses still get a readable axis
    ax_loss.set_ylabel("Time out of contact [%]")
    ax_loss.set_title("Tire contact loss (nonlinear run)")
    ax_dev.set_ylabel("Max over points of mean |ΔdB| [dB]")
    ax_dev.set_title("Nonlinear vs linear PSD deviation")
    title = "Where the linearisation holds" if title is None else title
    if title:
        fig.suptitle(title, y=0.95)
    return fig


#: Band of the comfort figures [Hz]: ISO 2631-1 Wk spans 0.5-80 Hz, ISO 5349-1 Wh 8-1000 Hz;
#: above v/λ_min (≈ 64 Hz for the paper cases) the road gives no input.
COMFORT_BAND_HZ = (0.5, 200.0)
#: ISO 2631-1 Annex C comfort-band edges drawn on the Wk-RMS axis [m/s²] (geometric-mean rule,
#: :data:`freqscoot.comfort.COMFORT_THRESHOLDS`).
_COMFORT_EDGE_STYLE = dict(color="0.6", lw=0.6, ls=":")


def operating_point_text(cfg, riding_time_h: float | None = None) -> str:
    """Where a configuration's metrics hold (:func:`freqscoot.metrics.describe_operating_point`:
    speed, road class, short-wavelength model and λ_min), plus the A(8) riding time if given."""
    from ..metrics import describe_operating_point, operating_point

    txt = describe_operating_point(operating_point(cfg))
    return txt + (f"; A(8) for {riding_time_h:g} h/day" if riding_time_h is not None else "")


@mpl.rc_context(STYLE)
def comfort_psd_figure(config, *, fig=None, figsize=(8.27, 4.0), f=None) -> Figure:
    """Frequency-weighted acceleration PSDs at the rider's feet (Wk) and grip (Wh).

    Parameters
    ----------
    config : str, Path or Config
    fig : Figure or SubFigure, optional
        Draw into this; default a new Figure of ``figsize`` [in].
    f : array_like, optional
        Frequencies [Hz]; default 1024 log-spaced over :data:`COMFORT_BAND_HZ`.

    Returns
    -------
    Figure or SubFigure
        Left: feet (deck, or isolation plate), unweighted PSD and ``|Wk|²·S`` (ISO 2631-1);
        right: grip (handlebar, or sleeve), ``|Wh|²·S`` (ISO 5349-1); both in (m/s²)²/Hz, with
        the weighting's gain ``|W(f)|`` [-] on a right-hand axis. The legend of each panel
        states ``a_w = sqrt(∫|W|²S df)`` [m/s²] over the band.
    """
    from ..comfort import weighting
    from ..metrics import trapezoid_weights

    cfg = load_config(config)
    f = np.geomspace(*COMFORT_BAND_HZ, 1024) if f is None else np.asarray(f, dtype=float)
    out = psd(cfg, f, outputs=("feet", "grip"))
    fig = new_figure(figsize) if fig is None else fig
    axes = fig.subplots(1, 2, gridspec_kw=dict(left=0.09, right=0.91, bottom=0.36, top=0.90, wspace=0.48))
    tw = trapezoid_weights(f)
    for ax, point, name, where in ((axes[0], "feet", "Wk", "Feet (ISO 2631-1 Wk)"),
                                   (axes[1], "grip", "Wh", "Grip (ISO 5349-1 Wh)")):
        S = out.psd[point]
        W = np.abs(weighting(name, f))
        a_w = float(np.sqrt(np.sum(tw * W ** 2 * S)))
        ax.loglog(f, _positive(S), color="0.55", lw=0.9, label="unweighted PSD")
        ax.loglog(f, _positive(W ** 2 * S), color="C0", lw=1.2, label=f"|{name}|²·PSD, a_w = {a_w:.3f} m/s²")
        _set_ylim(ax, S, W ** 2 * S)
        ax.set_xlim(f[0], f[-1])
        ax.set_title(where)
        ax.set_xlabel("Frequency [Hz]")
        ax.set_ylabel("PSD [(m/s²)²/Hz]")
        ax.grid(True, which="major", alpha=0.4, lw=0.6)
        ax.tick_params(labelsize=8)
        axw = ax.twinx()
        axw.loglog(f, W, color="C3", ls="--", lw=1.0, label=f"|{name}(f)| (right axis)")
        axw.set_ylim(1e-3, 3.0)
        axw.set_ylabel(f"|{name}| [-]", color="C3")
        axw.tick_params(labelsize=8, colors="C3")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = axw.get_legend_handles_labels()
        leg = ax.legend(h1 + h2, l1 + l2, loc="upper center", bbox_to_anchor=(0.5, -0.17), frameon=False, fontsize=8)
        leg.set_in_layout(False)
    return fig


@mpl.rc_context(STYLE)
def speed_figure(configs, speeds_kmh=None, *, fig=None, figsize=(8.27, 6.0), riding_time_h: float = 1.0) -> Figure:
    """Wk RMS at the feet, Wh RMS at the grip and the DLC of each tire against speed, per case.

    Parameters
    ----------
    configs : sequence of (str, Path or Config)
    speeds_kmh : array_like, optional
        Speeds [km/h]; default 5 to 1.6 × the fastest case's speed in 32 steps.
    fig : Figure or SubFigure, optional
    riding_time_h : float
        Daily riding time for A(8) [h] (does not change a_w or DLC).

    Returns
    -------
    Figure or SubFigure
        Three panels sharing the speed axis, one line per case (each on its own road: state
        it with :func:`operating_point_text`), the case's own speed marked; the ISO 2631-1 Annex C comfort-band edges
        on the Wk panel. From one batched :func:`freqscoot.metrics.evaluate` per case.
    """
    from ..comfort import COMFORT_THRESHOLDS
    from ..metrics import evaluate

    cfgs = [load_config(c) for c in configs]
    if speeds_kmh is None:
        speeds_kmh = np.linspace(5.0, 1.6 * max(c["speed_kmh"] for c in cfgs), 32)
    v = np.asarray(speeds_kmh, dtype=float)
    fig = new_figure(figsize) if fig is None else fig
    axes = fig.subplots(1, 3, gridspec_kw=dict(left=0.08, right=0.98, bottom=0.30, top=0.90, wspace=0.42))
    for k, cfg in enumerate(cfgs):
        r = evaluate(cfg, {"speed_kmh": v}, riding_time_h=riding_time_h)
        own = evaluate(cfg, riding_time_h=riding_time_h)
        colour, name = f"C{k}", case_title(cfg)
        label = name            # each case's road is stated beside the figure (it can be long)
        for ax, key in ((axes[0], "deck.wk_rms"), (axes[1], "handlebar.wh_rms")):
            ax.plot(v, r[key], color=colour, lw=1.2, label=label)
            ax.plot([cfg["speed_kmh"]], own[key], "o", color=colour, ms=4)
        axes[2].plot(v, r["front.dlc"], color=colour, lw=1.2, label=f"{name}, front")
        axes[2].plot(v, r["rear.dlc"], color=colour, lw=1.2, ls="--", label=f"{name}, rear")
        axes[2].plot([cfg["speed_kmh"]] * 2, [own["front.dlc"][0], own["rear.dlc"][0]], "o", color=colour, ms=4)
    top = axes[0].get_ylim()[1]
    for edge in COMFORT_THRESHOLDS:
        if edge < top:
            axes[0].axhline(edge, **_COMFORT_EDGE_STYLE)
    for ax, title, ylabel in ((axes[0], "Feet: Wk-weighted RMS", "a_w,k [m/s²]"),
                              (axes[1], "Grip: Wh-weighted RMS", "a_w,h [m/s²]"),
                              (axes[2], "Dynamic load coefficient", "DLC = σ_F / F_static [-]")):
        ax.set_title(title)
        ax.set_xlabel("Speed [km/h]")
        ax.set_ylabel(ylabel)
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.4, lw=0.6)
        ax.tick_params(labelsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    handles += [Line2D([], [], color="k", lw=1.2), Line2D([], [], color="k", lw=1.2, ls="--"),
                Line2D([], [], color="k", marker="o", ls="none", ms=4),
                Line2D([], [], **_COMFORT_EDGE_STYLE)]
    labels += ["DLC: front tire", "DLC: rear tire", "the case's own speed", "ISO 2631-1 Annex C comfort-band edges"]
    leg = fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.17), ncol=2, frameon=False,
                     fontsize=8)
    leg.set_in_layout(False)
    return fig
