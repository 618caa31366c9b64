"""PDF report of a diagnosis: measured vs model before/after, residuals, findings in words.

A findings table, one A4 page per channel (PSD measured / model before / model after on
log axes, and the residual 10·log10(Ŝ/S) before and after), then one page of evidence per
finding (:func:`finding_figure`: residual with the finding band shaded; the line
statistic against its threshold; the calibrated parameter with its 95 % interval; any other
detector's statistics against their thresholds). Bookmarked, written atomically
(:func:`freqscoot.report.document.write_pdf`), never over an input.
"""

from __future__ import annotations

import textwrap
from itertools import chain

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

from .causes.calibration import profiled_value  # noqa: E402
from .causes.road import cutoff_above_band  # noqa: E402
from .spectra import CLIP_DB  # noqa: E402

_A4 = (8.27, 11.69)
_DB = 10.0 / np.log(10.0)


def channel_colour(channel: str) -> str:
    """One colour per location on every page (front hub C0, rear hub C1, deck C2, handlebar C3),
    whichever channels a run has (coloured by position among the channels present, a run without a
    deck had its handlebar drawn in the deck's green)."""
    from ..measured import LOCATIONS

    return f"C{LOCATIONS.index(channel)}" if channel in LOCATIONS else "C7"


def log_axis_125(ax) -> None:
    """Label a log x axis at 1, 2 and 5 per decade, as plain numbers (1, 2, 5, 10, 20, 50, 100 Hz):
    with the default labels at 10¹ and 10² alone a peak at 21 Hz cannot be read off, nor a
    calibration factor of 2 written "2×10⁰"."""
    ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:g}"))
    ax.xaxis.set_minor_locator(LogLocator(base=10.0, subs=(3.0, 4.0, 6.0, 7.0, 8.0, 9.0)))
    ax.xaxis.set_minor_formatter(NullFormatter())


def _titled(run: str | None, title: str) -> str:
    return title if not run else f"{run}: {title}"


#: The PSD axis's reach beyond the measured spectrum, as a ratio: the error figure's (and the
#: residual panel's) clip, ``CLIP_DB`` = 30 dB.
_CLIP_RATIO = 10.0 ** (CLIP_DB / 10.0)


def channel_figure(diagnosis, channel: str, run: str | None = None):
    """Figure for one channel: PSDs (top) and residuals (bottom); ``run`` (the run's file
    name, optional) heads the title."""
    ctx = diagnosis.context
    i = ctx.channels.index(channel)
    f = ctx.f
    S = ctx.spectra.psd[i]
    Mb, Ma = ctx.evaluate(diagnosis.state_before)[i], ctx.evaluate(diagnosis.state_after)[i]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=_A4, gridspec_kw={"height_ratios": [2, 1]})
    ax.loglog(f, S, "k-", lw=1.0, label="measured (Welch)")
    ax.loglog(f, np.where(Mb > 0, Mb, np.nan), "C0--", lw=1.0, label="model before")
    ax.loglog(f, np.where(Ma > 0, Ma, np.nan), "C3-", lw=1.0, alpha=0.8, label="model after extensions")
    # At most 30 dB beyond the measured spectrum, where the residual panel below clips: a model
    # with no road above its cut-off (1e-14 (m/s²)²/Hz) stretched the axis over twelve decades.
    lo, hi = ax.get_ylim()
    ax.set_ylim(max(lo, _CLIP_RATIO ** -1 * np.min(S)), min(hi, _CLIP_RATIO * np.max(S)))
    ax.set_ylabel("acceleration PSD [(m/s²)²/Hz]")
    eb, ea = diagnosis.error_before[channel], diagnosis.error_after[channel]
    ax.set_title(_titled(run, f"{channel}: error {eb:.2f} dB before, {ea:.2f} dB after"))
    ax.legend(loc="lower center")
    ax.grid(True, which="both", alpha=0.3)
    for M, style, label in ((Mb, "C0-", "before"), (Ma, "C3-", "after")):
        r = _DB * np.log(S / np.maximum(M, 1e-300))
        clipped = np.abs(r) >= CLIP_DB
        # The error figure clips at ±30 dB too; say so where it does (a model with no road above its cut-off).
        ax2.semilogx(f, np.clip(r, -CLIP_DB, CLIP_DB), style, lw=0.8,
                     label=label + (f" ({int(clipped.sum())} bins beyond ±30 dB, clipped)" if clipped.any() else ""))
    ax2.axhline(0, color="k", lw=0.5)
    ax2.set_xlabel("frequency [Hz]")
    ax2.set_ylabel("residual 10·log10(Ŝ/S) [dB]")
    ax2.legend()
    ax2.grid(True, which="both", alpha=0.3)
    log_axis_125(ax)
    log_axis_125(ax2)
    fig.tight_layout()
    return fig


def frequency_phrase(fd: dict) -> str:
    """`` at 16.87 Hz`` for a finding's frequency, "" without one; for a road cut-off the data do not
    show inside the band (``data_cutoff_hz`` None) the frequency is the model's own ``v/λ_min``, above
    which the data hold road content: said as such, not as the data's cut-off."""
    if fd["frequency_hz"] is None:
        return ""
    if cutoff_above_band(fd):
        return f" above the band (road content above the model's cut-off at {fd['frequency_hz']:.2f} Hz)"
    corners = (fd.get("evidence", {}).get("corner_interval_95_hz") or {}).values()
    if corners and all(_fills_search_range(iv) for iv in corners):
        return f" at {fd['frequency_hz']:.2f} Hz (a corner the data do not fix)"
    return f" at {fd['frequency_hz']:.2f} Hz"


def _fills_search_range(iv) -> bool:
    from .causes.rider import CUTOFF_RANGE

    return iv[0] <= CUTOFF_RANGE[0] * (1 + 1e-6) and iv[1] >= CUTOFF_RANGE[1] * (1 - 1e-6)


def accepted_rider_force_n(evidence: dict) -> float:
    """The largest rms rider force [N] a low-band term may need to be accepted: the bound
    (``rider_force_bound_N``, 0.35·m·g) with the 3 dB power margin (``causes.rider.LEAK_MARGIN``)."""
    from .causes.rider import LEAK_MARGIN

    return evidence["rider_force_bound_N"] * LEAK_MARGIN ** 0.5


def corner_interval_text(iv) -> str:
    """A low-band corner's 95 % interval [Hz], said to fill the search range where it does
    (``causes.rider.CUTOFF_RANGE``): the data then do not fix the corner."""
    return f"{iv[0]:.2f}-{iv[1]:.2f} Hz" + (" (the whole search range: the data do not fix the corner)"
                                          if _fills_search_range(iv) else "")


def _value(v) -> str:
    """A parameter value for a sentence: a number, or per channel ``a (ch1), b (ch2)``."""
    if isinstance(v, dict):
        return ", ".join(f"{_value(x)} ({c})" for c, x in v.items())
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def finding_summary(fd: dict, ex: dict, speed_kmh: float | None = None) -> str:
    """One finding in a sentence: what was fitted (the plain statement of a calibration, with its
    interval; a low-band term's corner interval and the rider force it needs; the rolling
    diameter the lines give at ``speed_kmh``), whether it meets the gain criterion (issue #8
    item 5), and whether it is marginal (``split_robust`` False:
    :func:`~freqscoot.diagnosis.acceptance.split_robustness`)."""
    ev = fd["evidence"]
    if ev.get("statement"):
        what = ev["statement"]
        iv = ev.get("interval_95")
        if iv:
            what += f" (95 % interval {iv[0]:.4g}-{iv[1]:.4g})"
            model = ex["parameters"].get("model_value")
            if model is not None and iv[0] <= model <= iv[1]:
                # The statement gives the best value; the interval says the data do not exclude the model's.
                what += ", which holds the model's value: consistent with the model"
        if ev.get("interval_note"):
            what += f"; {ev['interval_note']}"
    else:
        what = "; ".join(f"{p} = {_value(v)}" for p, v in ex["parameters"].items()
                         if not p.startswith("model_") and not isinstance(v, bool) and v is not None)
        for c, iv in (ev.get("corner_interval_95_hz") or {}).items():
            what += f"; corner 95 % interval {corner_interval_text(iv)} ({c})"
        for c, rf in (ev.get("rider_force") or {}).items():
            what += (f"; the {c} term needs a rider force of {rf['rms_N']:.0f} N rms at the {rf['at']} (at most "
                     f"{accepted_rider_force_n(ev):.0f} N accepted)")
        if fd["cause"] == "periodic_excitation" and speed_kmh:
            what += f"; at {speed_kmh:.3g} km/h a rolling diameter v/(π f_w) = " \
                    f"{speed_kmh / 3.6 / (np.pi * ex['parameters']['fundamental_hz']):.3f} m"
    gain = ev.get("gain_db_finding_band")
    crit = ev.get("gain_criterion_met")
    # No gain where the finding band is empty (the extension changes the model nowhere by more than
    # the Welch half-width, docs/measured-data.md): said, not left without a number.
    band = (" (no bin where it changes the model by more than the measured spectrum's 95 % half-width)"
            if gain is None and ev.get("finding_band_fraction") == 0 else "" if gain is None
            else f" ({gain:.2f} dB over its band)")
    judged = "" if crit is None else ("; meets the gain criterion" if crit else "; does not meet the gain criterion") + band
    if ev.get("split_robust") is False:
        splits = " or ".join(f"{float(k):.0%}" for k in ev.get("holdout_delta_chi2_other_splits", {}))
        judged += f"; marginal: not confirmed when the record is split at {splits} instead of halves"
    return (what or fd["description"]) + judged


def operating_point_text(result: dict) -> str:
    """The model case and the operating point it was run at, as ``CASE at 12 km/h, 2.5 bar, 75 kg``.

    The case's own name carries its design speed (``paper-2.5bar-23kmh``): said alone it reads as the
    speed assumed. A speed trace's mean is no steady speed, so its 10-90 % range is given [km/h]. A
    ``speed_tolerance`` other than the default (a speedometer's) is said with the speed.
    """
    from .causes.calibration import SPEED_TOLERANCE, speed_tolerance_of

    op = result.get("operating_point", {})
    dist = op.get("speed_distribution")
    at = (f"a mean {op['speed_kmh']:.3g} km/h (speed trace, 10-90 % {dist['p10_kmh']:.3g}-{dist['p90_kmh']:.3g} km/h)"
          if dist else f"{op['speed_kmh']:g} km/h")
    tol = op.get("speed_tolerance")
    if tol is not None and tol != speed_tolerance_of(None):
        at += (f" known to ±{100 * tol:.3g} %" + ("; no speed error sought" if tol < SPEED_TOLERANCE else ""))
    return f"{result.get('config', '?')} at {at}, {op['tire_pressure_bar']:g} bar, {op['rider_mass_kg']:g} kg"


def findings_text(result: dict) -> str:
    """The findings table and the causes in words, as monospaced text."""
    road = result["road"]
    err = result["error_db"]
    out = [f"Road: class {road['class']} (w = 2 level {road['class_gd_n0']:.3g} m³ over the band), "
           f"G_d(n0) = {road['gd_n0']:.3g} m³, waviness w = {road['waviness']:.2f}",
           *(textwrap.wrap(f"Road: {road['class_note']}", 95, subsequent_indent="      ") if road.get("class_note") else []),
           f"Error: {err['before']:.2f} dB before, {err['after']:.2f} dB after (gain {result['gain_db']:.2f} dB)",
           *textwrap.wrap(f"Model: {operating_point_text(result)} (speed, pressure and rider mass as the sidecar "
                          f"or speed trace gave them); band {result['band_hz'][0]:.4g}-{result['band_hz'][1]:.4g} Hz",
                          95, subsequent_indent="       "),
           f"Channels: {', '.join(result['error_db']['per_channel'])} (the locations the sensors were mapped to)"]
    for n in result.get("data_notes", []):
        out += textwrap.wrap(f"Data: {n}", 95, subsequent_indent="      ")
    out.append("")
    # The gain over the finding's band and the issue-#8 criterion (the full-band gain dilutes a narrow finding).
    # "split": the held-out check repeated at 40 % and 60 % (acceptance.split_robustness): "marginal" fails there.
    out.append(f"{'#':<3}{'cause':<22}{'frequency [Hz]':>15}  {'band gain [dB]':>14}  {'criterion':<9}  "
               f"{'split':<8}  channels")
    for k, (fd, ex) in enumerate(zip(result["findings"], result["extensions"]), 1):
        ev = fd["evidence"]
        fr = "–" if fd["frequency_hz"] is None else "above band" if cutoff_above_band(fd) else f"{fd['frequency_hz']:.2f}"
        g = ev.get("gain_db_finding_band")
        crit = {True: "met", False: "not met", None: "–"}[ev.get("gain_criterion_met")]
        split = {True: "robust", False: "marginal", None: "–"}[ev.get("split_robust")]
        out.append(f"{k:<3}{fd['cause']:<22}{fr:>15}  {'–' if g is None else f'{g:.2f}':>14}  {crit:<9}  "
                   f"{split:<8}  {', '.join(fd['channels'])}")
    if not result["findings"]:
        out.append("   no finding: the model explains the data within the Welch estimator's statistics")
    out.append("")
    for c in result.get("consistent_with_model", []):
        out += textwrap.wrap(f"Consistent with the model ({c['cause']}, not a finding): {c['statement']}.", 95,
                             subsequent_indent="   ")
    if result.get("consistent_with_model"):
        out.append("")
    if result["findings"]:
        out += textwrap.wrap("Terms: Δχ² is the drop of the misfit (the chi-square of the log Welch spectra) the "
                             "extension brings; BIC gain is that drop less the information criterion's price of its "
                             "parameters (positive: worth them); the band gain is the drop of the mean |dB| error "
                             "where the extension changes the model; the criterion is issue #8's (a 3 dB gain, or "
                             "the error brought to the estimator's floor); split: whether the finding also holds "
                             "when the record is split at 40 % and 60 %.", 95) + [""]
    for k, (fd, ex) in enumerate(zip(result["findings"], result["extensions"]), 1):
        params = ", ".join(f"{p} = {v:.4g}" for p, v in ex["parameters"].items() if isinstance(v, (int, float)))
        ev = fd["evidence"]
        band = "" if ev.get("finding_band_error_before_db") is None else (
            f" Where it changes the model ({ev['finding_band_fraction']:.0%} of the channel-bins) the error went"
            f" from {ev['finding_band_error_before_db']:.2f} to {ev['finding_band_error_after_db']:.2f} dB.")
        text = f"{k}. {fd['cause']}: {fd['description']}. Extension {ex['name']}" + (f" ({params})" if params else "") + \
            (" (the road level G_d(n0) as fitted with it; the Road line gives the final model's)"
             if "gd_n0_m3" in ex["parameters"] else "") + \
            f"; Δχ² = {ev['delta_chi2']:.0f}, BIC gain {ev['bic_gain']:.0f}." + band + \
            f" In short: {finding_summary(fd, ex, result.get('operating_point', {}).get('speed_kmh'))}."
        out += textwrap.wrap(text, 95) + [""]
    return "\n".join(out)


def text_pages(text: str, heading_lines: int, fontsize: float) -> list[str]:
    """``text`` cut into A4 pages at line ends: as many lines as fit below a heading of
    ``heading_lines`` lines on the first page (:func:`write_pages`' layout) and below the top margin
    on the others, at ``fontsize`` [pt] and matplotlib's line spacing of 1.2. A long summary (many
    data notes and findings) ran off the page's foot."""
    line = 1.2 * fontsize / 72.0 / _A4[1]                  # one line as a fraction of the page height
    first = int((0.95 - 0.025 * heading_lines - 0.03) / line)
    rest = int((0.96 - 0.03) / line)
    lines, out = text.split("\n"), []
    while lines:
        n = first if not out else rest
        out.append("\n".join(lines[:n]))
        lines = lines[n:]
    return out or [""]


def write_pages(path, title: str, heading: str, text: str, figures, fontsize: float = 7.5) -> None:
    """A PDF written atomically to ``path`` with a bookmark outline: a text page (``heading``, then
    ``text`` monospaced, bookmarked "Summary"), then one page per ``(figure, (section, item))`` of
    the iterable ``figures`` (each closed once saved), through the report's PDF writer
    (:func:`freqscoot.report.document.write_pdf`)."""
    from ..report.document import FigurePage, Metadata, write_pdf
    from ..report.pdf import _version

    def pages():
        # A long run name would run off the page: the heading wraps (and the text moves down).
        head = textwrap.wrap(heading, 70)
        for i, chunk in enumerate(text_pages(text, len(head), fontsize)):
            fig = plt.figure(figsize=_A4)
            top = 0.96
            if i == 0:
                fig.text(0.06, top, "\n".join(head), fontsize=14, va="top")
                top = 0.95 - 0.025 * len(head)
            fig.text(0.06, top, chunk, family="monospace", fontsize=fontsize, va="top")
            yield FigurePage(fig, ("Summary", "") if i == 0 else ("Summary", f"continued ({i + 1})"))
            plt.close(fig)                 # resumed once the page is saved
        for fig, mark in figures:
            yield FigurePage(fig, mark)
            plt.close(fig)

    write_pdf(pages(), path, Metadata(title=title, subject="measured run against the model: findings and evidence",
                                      creator=f"freqscoot {_version()}"), field="--report")


def write_report(diagnosis, path, run: str | None = None) -> None:
    """Write the PDF report of ``diagnosis`` to ``path`` atomically (bookmarked: summary, channels,
    findings).

    ``run`` (optional, e.g. the data file's name) is named in the heading and in every page
    title; the diagnosis itself does not keep the run's file.
    """
    causes = [fd["cause"] for fd in diagnosis.findings]
    figures = chain(((channel_figure(diagnosis, c, run), ("Channels", c)) for c in diagnosis.context.channels),
                    ((finding_figure(diagnosis, k, run), ("Findings", f"{k + 1}. {causes[k]}"))
                     for k in range(len(diagnosis.steps))))
    of = f" of {run}" if run else ""
    write_pages(path, f"freqscoot diagnosis{of}", f"freqscoot diagnosis{of}: what the model gets wrong",
                findings_text(diagnosis.to_dict()), figures)


def detector_statistics(evidence: dict) -> list:
    """The detector statistics of a finding's evidence, each against its threshold:
    ``[(name, {channel or "all channels": value}, threshold)]`` (empty where the cause has no
    detector of its own: road shape, calibrations, lines — lines have their own panel).

    Read from the evidence keys the causes write: ``peak_statistic``/``peak_threshold``
    (resonance matched filter, z [-]), ``likelihood_ratio``/``likelihood_ratio_threshold``
    (low band, floor, speed: over the dispersion, χ² points), ``rigid_frame_residual``
    (non-rigid share R̂ [-] of the low band) and ``axis_coherence`` (max γ² [-])."""
    out = []
    if isinstance(evidence.get("peak_statistic"), dict) and evidence.get("peak_threshold") is not None:
        out.append(("matched-filter z", evidence["peak_statistic"], evidence["peak_threshold"]))
    lr = evidence.get("likelihood_ratio")
    if lr is not None and evidence.get("likelihood_ratio_threshold") is not None:
        out.append(("likelihood ratio", lr if isinstance(lr, dict) else {"all channels": lr},
                    evidence["likelihood_ratio_threshold"]))
    for key, value, name in (("rigid_frame_residual", "ratio", "non-rigid share R̂ of the low band"),
                             ("axis_coherence", "max_coherence", "max coherence γ² with the other axes")):
        d = evidence.get(key) or {}
        if d:
            out.append((name, {c: v[value] for c, v in d.items()}, max(v["threshold"] for v in d.values())))
    return out


def bound_lines(evidence: dict) -> list:
    """The physical bounds a low-band finding was held to, in words (for its evidence page): the
    gyro's bound on gravity leakage, the rider force the term needs against the rider's bound, and
    the corner's 95 % interval."""
    out = []
    for c, g in (evidence.get("gyro_leak_bound") or {}).items():
        if g.get("term_over_gyro_bound") is not None:
            out.append(f"{c}: the fitted term is {g['term_over_gyro_bound']:.3g}× the most gravity could leak at the "
                       f"rotation the gyro measured (a leak is accepted up to {g['margin']:g}× it)")
    bound = evidence.get("rider_force_bound_N")
    for c, f in (evidence.get("rider_force") or {}).items():
        out.append(f"{c}: needs a rider force of {f['rms_N']:.0f} N rms at the {f['at']} (accepted up to "
                   f"{accepted_rider_force_n(evidence):.0f} N: the bound {bound:.0f} N, 0.35·m·g, with its 3 dB margin)")
    for c, iv in (evidence.get("corner_interval_95_hz") or {}).items():
        out.append(f"{c}: corner 95 % profile interval {corner_interval_text(iv)}")
    return out


def _statistics_panel(ax, stats) -> None:
    """Each statistic per channel (markers) against its threshold (dashed), one group per statistic."""
    ticks, labels = [], []
    for g, (name, values, thr) in enumerate(stats):
        chans = list(values)
        x = g + np.linspace(-0.3, 0.3, len(chans)) if len(chans) > 1 else np.array([float(g)])
        v = np.array([values[c] for c in chans], dtype=float)
        ax.plot(x, v / thr, "o", color=f"C{g}", ms=5)
        for xi, c, vi in zip(x, chans, v):
            ax.annotate(f"{c}\n{vi:.3g}", (xi, vi / thr), fontsize=6, ha="center", va="bottom",
                        xytext=(0, 3), textcoords="offset points")
        ticks.append(g)
        labels.append(f"{name}\n(threshold {thr:.3g})")
    ax.axhline(1.0, color="k", ls="--", lw=1, label="threshold")
    ax.set_xticks(ticks)
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_xlim(-0.6, len(stats) - 0.4)
    lo, hi = ax.get_ylim()
    ax.set_ylim(min(0.0, lo), hi + 0.15 * (hi - min(0.0, lo)))     # room for the markers' labels under the title
    ax.set_ylabel("statistic / its threshold [-]")
    ax.set_title("detector statistics (above 1: significant at the cause's false-alarm share)", fontsize=8)
    ax.legend(fontsize=7)


def finding_figure(diagnosis, k: int, run: str | None = None):
    """Evidence of finding ``k`` (0-based): the residual before/after on its channels with the
    finding band shaded; for lines the harmonic F-statistic against its threshold; for a
    calibration the fitted parameter with its 95 % interval and plausible range; for other
    detectors their statistics against their thresholds (:func:`detector_statistics`).
    ``run`` (the run's file name, optional) heads the title."""
    from .gain import finding_band_mask

    ctx = diagnosis.context
    states = [diagnosis.state_before] + [c.state for c, _ in diagnosis.steps]
    cand = diagnosis.steps[k][0]
    before, after = states[k], states[k + 1]
    fd = diagnosis.findings[k]
    ev = fd["evidence"]
    mask, _ = finding_band_mask(ctx, before, after)
    stats = detector_statistics(ev)
    extra = "line_statistic" in ev or ev.get("interval_method") is not None or "plausible_range" in ev or bool(stats)
    fig, axes = plt.subplots(2 if extra else 1, 1, figsize=_A4, squeeze=False,
                             gridspec_kw={"height_ratios": [2, 1] if extra else [1]})
    ax = axes[0, 0]
    rb = _DB * ctx.residual(before)
    ra = _DB * ctx.residual(after)
    shown = []
    for c in cand.channels:
        i = ctx.channels.index(c)
        col = channel_colour(c)
        for r, lw, alpha, when in ((rb, 0.6, 0.5, "before"), (ra, 1.0, 1.0, "after")):
            # Clipped at ±30 dB as the error figure is, and said where it is (a model with no road above its cut-off).
            out = int(np.sum(np.abs(r[i]) > CLIP_DB))
            ax.semilogx(ctx.f, np.clip(r[i], -CLIP_DB, CLIP_DB), color=col, lw=lw, alpha=alpha,
                        label=f"{c}: {when}" + (f" ({out} bins beyond ±30 dB, clipped)" if out else ""))
            shown.append(np.clip(r[i], -CLIP_DB, CLIP_DB))
        ax.fill_between(ctx.f, -CLIP_DB, CLIP_DB, where=mask[i], color=col, alpha=0.08, step="mid", lw=0,
                        label=f"{c}: finding band")
    ax.axhline(0, color="k", lw=0.5)
    lo, hi = float(np.nanmin(shown)), float(np.nanmax(shown))
    ax.set_ylim(max(-CLIP_DB - 1, lo - 3), min(CLIP_DB + 1, hi + 3))
    ax.set_xlabel("frequency [Hz]\nbefore / after: the model just before and just after this finding was accepted;\n"
                  "the channel pages' final model also holds the later findings and the calibrations set apart",
                  fontsize=8)
    ax.set_ylabel("residual 10·log10(Ŝ/S) [dB]")
    ax.set_title("\n".join(textwrap.wrap(_titled(run, f"{k + 1}. {fd['cause']}{frequency_phrase(fd)}: residual, "
                                                       "finding band shaded"), 95)), fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    log_axis_125(ax)
    if extra:
        ax2 = axes[1, 0]
        if "line_statistic" in ev:
            wm = ev["window_max_statistic"]
            orders = sorted(int(o) for o in wm)
            for j, c in enumerate(ctx.channels):
                ax2.plot(orders, [wm[str(o)][j] for o in orders], "o-", ms=3, lw=0.7, color=channel_colour(c),
                         label=f"{c}: max in the order's window")
            # The accepted detections at their order, in their channel's colour. A window's maximum can be
            # a neighbouring order's line where the windows (± the wheel tolerance) overlap.
            for c in ctx.channels:
                det = [d for d in ev.get("line_statistic") or [] if d["channel"] == c]
                if det:
                    ax2.plot([d["order"] for d in det], [d["statistic"] for d in det], "*", color=channel_colour(c),
                             mec="k", mew=0.5, ms=11, label=f"{c}: lines accepted (order k, at k·f_w)")
            ax2.axhline(ev["line_threshold"], color="k", ls="--", lw=1,
                        label=f"threshold (α = {ev['line_test_alpha']:.1e} per test, {ev.get('line_segment_s', 0):g} s "
                              "segments)")
            ax2.set_yscale("log")
            ax2.set_xlabel("harmonic order k of the wheel frequency (windows about k·v/(πD);\n"
                           "where they overlap, a window's maximum can be its neighbour's line)", fontsize=8)
            ax2.set_ylabel("Fisher-combined F statistic, max in window")
            ax2.legend(fontsize=7)
        elif (profiled := profiled_value(fd, diagnosis.extensions[k])) is None:
            _statistics_panel(ax2, stats)
            bounds = bound_lines(ev)
            if bounds:
                # Below the threshold line, clear of the statistics' markers (they sit at x = 0, 1, ...).
                ax2.text(0.98, 0.03, "\n".join(bounds), transform=ax2.transAxes, va="bottom", ha="right",
                         fontsize=7, bbox={"facecolor": "white", "edgecolor": "0.7", "alpha": 0.9})
        else:
            p, v0, v = profiled                                        # v re-fitted in the final model
            lo, hi = ev.get("plausible_range") or ev["road_parameter_range"]
            ax2.axvspan(lo, hi, color="0.9", label="plausible range")
            ax2.axvline(v0, color="C0", ls="--", label="model value")
            iv = ev.get("interval_95")
            toward = ev.get("misfit_toward_end")
            ax2.plot([v], [0.6], "o", color="C3", label=(
                "held by the final model: not identified, no estimate" if ev.get("identifiable") is False else
                f"value accepted, kept by the final model (its misfit falls on toward the {toward[0]} end)" if toward
                else "fitted by the diagnosis (final model)"))
            if not np.isclose(ev.get("estimate_at_acceptance", v), v, rtol=1e-6):
                ax2.plot([ev["estimate_at_acceptance"]], [0.6], "o", mfc="none", color="C3", label="when accepted")
            if iv is not None:
                ax2.plot(iv, [0.4, 0.4], "-|", color="C2", lw=2, ms=12, label="95 % interval (final model)")
            else:
                ax2.text(0.02, 0.2, "no interval: " + ("unidentifiable" if ev.get("identifiable") is False
                                                       else "not computed"), transform=ax2.transAxes, fontsize=8)
            ax2.set_ylim(0, 1)
            if fd["cause"] != "road_waviness":     # a scale factor or a physical value; an exponent is linear
                ax2.set_xscale("log")
                log_axis_125(ax2)
            ax2.set_yticks([])
            ax2.set_xlabel(p)
            ax2.set_title("\n".join(textwrap.wrap(ev.get("statement", ""), 110)), fontsize=8)
            ax2.legend(fontsize=7)
        ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
