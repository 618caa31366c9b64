"""Pages and figures of the design memo (:meth:`freqscoot.design.compare.Comparison.write`)."""

from __future__ import annotations

import matplotlib as mpl
import numpy as np

from ..analysis import POINTS
from ..report.document import FigurePage, Heading, Page, Paragraph, Plot, Table
from ..report.figures import (A4_PORTRAIT_IN, STYLE, _legend_and_caption, _mark_cutoff, _positive, _set_ylim, _wrap,
                              new_figure, psd_panels, speed_figure)
from .compare import _options

L, R = "left", "right"

MAC_NOTE = ("Modes are paired by shape, not by rank or label: the modal assurance criterion "
            "MAC = |ψ_aᴴψ_b|²/((ψ_aᴴψ_a)(ψ_bᴴψ_b)) on mass-weighted shapes ψ = √m·φ over the DOFs both designs "
            "have (1: same shape, 0: unrelated), assigned one-to-one to maximise the total MAC (Hungarian "
            "algorithm). Pairs with MAC < 0.5 are not called the same mode. Variant modes no base mode claims are "
            "new (e.g. the wheel of a suspension, an isolation plate).")


@mpl.rc_context(STYLE)
def overlay_psd_figure(cmp, *, figsize=A4_PORTRAIT_IN, title: str | None = None):
    """The designs' direct PSDs at the four points, overlaid (one colour per design)."""
    from ..paper import road_cutoff_hz

    fig = new_figure(figsize)
    axes = psd_panels(fig, dict.fromkeys(POINTS, "m/s²"), band=(cmp.frequency_hz[0], cmp.frequency_hz[-1]))
    fc = road_cutoff_hz(cmp.designs[0])
    for name, ax in axes.items():
        curves = []
        for k, (label, spectra) in enumerate(zip(cmp.names, cmp.psd)):
            S = spectra[name]
            curves.append(S)
            ax.plot(cmp.frequency_hz, _positive(S), color=f"C{k}" if k else "black", lw=1.1 if k else 1.3,
                    label=label + (" (base)" if k == 0 else ""))
        _mark_cutoff(ax, fc)
        _set_ylim(ax, *curves)
    fig.suptitle(title or "Acceleration PSDs, base and variants", y=0.975)
    fig.text(0.5, 0.935, cmp.operating_point_text(), ha="center", fontsize=9)
    rms = "; ".join(f"{n}: deck {np.sqrt(np.trapezoid(p['deck'], cmp.frequency_hz)):.2f}, handlebar "
                    f"{np.sqrt(np.trapezoid(p['handlebar'], cmp.frequency_hz)):.2f} m/s²"
                    for n, p in zip(cmp.names, cmp.psd))
    caption = _wrap("Direct PSDs of each design at the same operating point. The deck and handlebar are points of "
                    "the frame; with an isolation layer the rider stands on the plate (feet) and holds the sleeve "
                    "(grip), whose weighted RMS values the comfort metrics give. RMS over 1-100 Hz: " + rms + ".")
    _legend_and_caption(fig, axes[POINTS[0]], caption)
    return fig


def memo_pages(cmp) -> list:
    """Summary with the metrics table of each variant, the modes side by side, the PSD overlay,
    and (over a speed range) the metrics against speed."""
    designs = Table(("design", "source", "description", "design options"),
                    [(n, str(c.source), c.get("description", "—"), _options(c)) for n, c in zip(cmp.names, cmp.designs)],
                    (20, 22, 38, 20))
    blocks = [Paragraph(f"Operating point of every design: {cmp.operating_point_text()}.", weight="bold")]
    blocks += [Paragraph("Note: " + "; ".join(cmp.road_notes) + ".", size=9)] if cmp.road_notes else []
    blocks.append(designs)
    for i in range(1, len(cmp.designs)):
        blocks += [Heading(f"{cmp.names[i]} vs {cmp.names[0]} (base)"),
                   Table(("metric", "unit", "base", "variant", "change", "ISO label (base → variant)"),
                         cmp.metric_rows(i), (34, 7, 13, 13, 11, 22), (L, L, R, R, R, L))]
    blocks.append(Paragraph(
        "Comfort at the rider's interfaces (feet: deck or isolation plate; grip: handlebar or sleeve): "
        "a_w = sqrt(∫|W|²S df) with ISO 2631-1 Wk / ISO 5349-1 Wh; ISO 2631-1 Annex C comfort label; A(8) "
        "against Directive 2002/44/EC (whole body action 0.5, limit 1.15 m/s²; hand-arm 2.5 / 5 m/s²). Road "
        "holding: DLC = σ_F/F_static, Gaussian contact-loss probability ½·erfc(1/(√2·DLC)). Change: "
        "(variant − base)/base.", size=8.5))
    pages = [Page(f"Design memo — {', '.join(cmp.names[1:])} vs {cmp.names[0]}", blocks,
                  subtitle=cmp.operating_point_text(), bookmark=("Summary and metrics", ""))]
    mode_blocks = []
    for i in range(1, len(cmp.designs)):
        mode_blocks += [Heading(f"{cmp.names[i]} vs {cmp.names[0]}"),
                        Table((f"{cmp.names[0]} mode", "[Hz]", f"{cmp.names[i]} mode", "[Hz]", "change", "MAC"),
                              cmp.mode_rows(i), (24, 10, 24, 10, 12, 8), (L, R, L, R, R, R))]
    mode_blocks.append(Paragraph(MAC_NOTE, size=8.5))
    pages.append(Page("Modes side by side, matched by shape", mode_blocks,
                      subtitle="Undamped natural frequencies of the linearised models", bookmark=("Modes", "")))
    pages.append(FigurePage(overlay_psd_figure(cmp), ("PSDs at the four points", "")))
    if cmp.speeds_kmh is not None:
        v = cmp.speeds_kmh
        labelled = [d.replace(case=n) for d, n in zip(cmp.designs, cmp.names)]   # the figure names designs by case
        road = cmp.operating_point_text().split(", ", 1)[1].split(";")[0]
        blocks = [Paragraph(f"Each design on the same road ({road}) at {v.size} speeds, "
                            f"{v[0]:g}-{v[-1]:g} km/h; dots: the operating point of the summary."),
                  Plot(lambda fig: speed_figure(labelled, v, fig=fig, riding_time_h=cmp.riding_time_h), 5.6)]
        every = max(1, int(np.ceil(v.size / 12)))
        for i in range(1, len(cmp.designs)):
            head = ["v [km/h]"]
            for k in ("Wk [m/s²]", "Wh [m/s²]", "DLC front", "DLC rear"):
                head += [f"{k} base", "variant", "Δ"]
            blocks += [Heading(f"{cmp.names[i]} vs {cmp.names[0]}"),
                       Table(head, cmp.speed_rows(i, every), (7,) + (7, 7, 8) * 4, (R,) * 13, size=8)]
        pages.append(Page("Comfort and road holding against speed", blocks, bookmark=("Against speed", "")))
    return pages
