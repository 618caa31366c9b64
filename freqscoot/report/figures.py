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
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory

from ..analysis import POINTS, modes, psd
from ..config import load_config
from ..errors import FreqscootError, check_positive
from ..linearity import psd_deviation_db
from ..paper import PAPER_CUTOFF_HZ, PAPER_WHEELBASE_FILTER_HZ, road_cutoff_hz, wheelbase_filter_hz
from ..spectra.welch import welch_psd

#: A4 portrait [in].
A4_PORTRAIT_IN = (8.27, 11.69)
#: Band of the paper's Figures 4 and 5 [Hz].
PSD_BAND_HZ = (1.0, 100.0)
#: Modes the paper names (Section 4); the others (rider, hand-arm) are left unmarked.
PAPER_MODE_LABELS = ("pitch", "front_wheel", "rear_wheel")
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


def case_title(cfg) -> str:
    """A short display name: the case key, else the file name, else the source."""
    return case_name(cfg) or Path(str(cfg.source)).stem or str(cfg.source)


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


def _set_ylim(ax, *curves) -> None:
    """Log y-range from the panel's largest value down ``_Y_DECADES`` (or the smallest value)."""
    vals = np.concatenate([np.ravel(c)[np.isfinite(c) & (np.asarray(c) > 0)] for c in curves])
    if vals.size:
        # Headroom of 1.5 decades above the maximum keeps the mode labels inside the panel.
        top = 30.0 * vals.max()
        ax.set_ylim(max(vals.min() / 3.0, top * 10 ** -_Y_DECADES), top)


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


def _mark_cutoff(ax, fc: float) -> None:
    """Dashed line at the road cut-off v/λ_min, labelled on the panel."""
    ax.axvline(fc, color=_C_CUTOFF, ls="--", lw=1.0, label=f"road cut-off v/λ_min = {fc:.1f} Hz")
    # Top right of the line: mode labels sit on the curve or, above the cut-off, at the bottom.
    ax.text(fc, 0.98, "v/λ_min ", transform=blended_transform_factory(ax.transData, ax.transAxes),
            rotation=90, va="top", ha="left", color=_C_CUTOFF, fontsize=8)


def _mark_wheelbase(ax, fw: float, fmax: float) -> None:
    """Light lines at the wheelbase-filter frequency v/p and its multiples up to ``fmax``."""
    for k in range(1, int(fmax // fw) + 1):
        ax.axvline(k * fw, color=_C_WHEELBASE, lw=0.7, zorder=0,
                   label=f"wheelbase filter v/p = {fw:.2f} Hz and multiples" if k == 1 else None)


def _mark_modes(ax, f, S, mode_hz: dict) -> None:
    """Markers at the model's mode frequencies: on the curve where it has road input,
    else on the bottom edge (a mode above v/λ_min is not excited by the road)."""
    logS = np.log(np.where(S > 0, S, np.nan))
    edge = blended_transform_factory(ax.transData, ax.transAxes)
    for label, fm in mode_hz.items():
        y = np.exp(np.interp(np.log(fm), np.log(f), logS)) if f[0] <= fm <= f[-1] else np.nan
        text = f"{label}\n{fm:.1f} Hz"
        if np.isfinite(y):
            ax.plot([fm], [y], marker="v", ms=6, color="C1", mec="k", mew=0.5, ls="none", zorder=5)
            ax.annotate(text, (fm, y), xytext=(0, 7), textcoords="offset points", ha="center",
                        va="bottom", fontsize=8, color="C1")
        else:
            ax.plot([fm], [0.0], marker="^", ms=6, color="C1", mec="k", mew=0.5, ls="none",
                    transform=edge, clip_on=False, zorder=5)
            # Upright, right of the marker: the band above the cut-off is empty but narrow
            # on a log axis, and the cut-off label holds its top.
            ax.text(fm, 0.04, f"{label} {fm:.1f} Hz\n(above v/λ_min)", transform=edge, rotation=90,
                    ha="left", va="bottom", fontsize=8, color="C1")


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
    name = case_name(cfg)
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
        v/λ_min (dashed) and the modes ``pitch``, ``front_wheel``, ``rear_wheel``
        (markers).
    """
    cfg = load_config(config)
    f = np.logspace(0, 2, 2048) if f is None else np.asarray(f, dtype=float)
    out = psd(cfg, f, outputs=POINTS)
    fw, fc = wheelbase_filter_hz(cfg), road_cutoff_hz(cfg)
    mode_hz = {m.character: m.frequency_hz for m in modes(cfg) if m.character in PAPER_MODE_LABELS}
    fig = new_figure(figsize)
    axes = psd_panels(fig, out.units, band=(f[0], f[-1]))
    for name, ax in axes.items():
        S = out.psd[name]
        ax.plot(f, _positive(S), color=_C_DIRECT, lw=1.1, label="model PSD (direct)")
        _mark_wheelbase(ax, fw, f[-1])
        _mark_cutoff(ax, fc)
        _mark_modes(ax, f, S, mode_hz)
        _set_ylim(ax, S)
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
