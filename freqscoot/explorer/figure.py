"""The explorer's PSD figure: the report's 2×2 panels, redrawn by blitting.

The panels, the curve style and the marks (road cut-off v/λ_min, wheelbase ripple v/p and
its multiples, the named modes) are the report's own (:mod:`freqscoot.report.figures`).
What this module adds is speed: a full Agg render of four log-log panels costs 0.2-0.6 s
here, most of it the axes (log ticks, labels, grid), which do not change when a slider
moves. So the axes are rendered once per set of y ranges and kept as a background;
an update restores the background and draws only the curves, the marks and the caption
on it (``Axes.draw_artist``), then encodes the canvas as PNG for an ``ipywidgets.Image``.

The y ranges are whole decades with hysteresis: a panel keeps its range while its peak
stays 1-3 decades below the top, so moving a slider rarely changes a range (a change
costs one full render, then that background is cached too).
"""

from __future__ import annotations

import io
import math
from collections import OrderedDict

import matplotlib as mpl
import numpy as np
from PIL import Image

from ..report.figures import (
    PAPER_MODE_LABELS, PSD_BAND_HZ, STYLE, _Y_DECADES, _mark_cutoff, _mark_modes, _mark_wheelbase, _positive,
    new_figure, psd_panels,
)

#: Figure size [in] and resolution [dpi]: 720 × 480 px. Render time grows with the pixel count.
FIGSIZE_IN, DPI = (9.0, 6.0), 80
#: Backgrounds kept (one per set of four y ranges; 1.4 MB each at 720 × 480).
CACHE_SIZE = 16
#: Hysteresis of the y range: a panel's top stays while its peak is between
#: ``top/10**_PEAK_DECADES[1]`` and ``top/10**_PEAK_DECADES[0]``.
_PEAK_DECADES = (1.0, 3.0)
#: zlib level of the PNG: 1 encodes ≈ 3× faster than the default 6 for ≈ 20 % more bytes,
#: which do not matter on a local connection.
PNG_COMPRESS_LEVEL = 1


def decade_top(peak: float, previous: float | None = None) -> float:
    """Top of a log y range [same unit as ``peak``]: a power of ten 1-3 decades above the
    peak — ``previous`` if it still is, else the one 1.5 decades up, rounded up."""
    if not (peak > 0 and math.isfinite(peak)):
        return previous or 1.0
    if previous is not None and _PEAK_DECADES[0] <= math.log10(previous / peak) <= _PEAK_DECADES[1]:
        return previous
    return 10.0 ** math.ceil(math.log10(peak) + 1.5)


class PsdFigure:
    """Four log-log PSD panels with the report's marks.

    Parameters
    ----------
    units : dict
        Point -> unit of the signal (``"m/s²"``).

    Attributes
    ----------
    full_renders : int
        How many updates needed a full render (a new set of y ranges).
    """

    def __init__(self, units: dict, *, figsize=FIGSIZE_IN, dpi: int = DPI):
        with mpl.rc_context(STYLE):
            self.fig = new_figure(figsize)
            self.fig.set_dpi(dpi)
            self.axes = psd_panels(self.fig, units, band=PSD_BAND_HZ, top=0.93, bottom=0.13)
            self.fig.subplots_adjust(left=0.09, right=0.95)
            self.caption = self.fig.text(0.5, 0.015, "", ha="center", va="bottom", fontsize=9, animated=True)
        self.lines = {name: ax.plot([], [], color="black", lw=1.1, animated=True)[0]
                      for name, ax in self.axes.items()}
        self.tops = {name: None for name in self.axes}
        self._marks: list = []
        self._backgrounds: OrderedDict = OrderedDict()
        self.full_renders = 0

    def update(self, snap) -> None:
        """Show a :class:`~freqscoot.explorer.state.Snapshot`: curves, marks, y ranges, caption."""
        for artist in self._marks:
            artist.remove()
        f = snap.frequency_hz
        band = (f >= PSD_BAND_HZ[0]) & (f <= PSD_BAND_HZ[1])
        mode_hz = {m.label: m.frequency_hz for m in snap.modes if m.label in PAPER_MODE_LABELS}
        marks = []
        with mpl.rc_context(STYLE):
            for name, ax in self.axes.items():
                S = snap.psd[name][band]
                self.lines[name].set_data(f[band], _positive(S))
                before = set(ax.lines) | set(ax.texts)
                _mark_wheelbase(ax, snap.wheelbase_hz, PSD_BAND_HZ[1])
                _mark_cutoff(ax, snap.cutoff_hz)
                _mark_modes(ax, f[band], S, mode_hz)
                marks += [a for a in (*ax.lines, *ax.texts) if a not in before]
                peak = float(np.nanmax(S)) if np.any(S > 0) else math.nan
                self.tops[name] = decade_top(peak, self.tops[name])
        for artist in marks:
            artist.set_animated(True)
        self._marks = marks
        self.caption.set_text(f"dashed: road cut-off v/λ_min = {snap.cutoff_hz:.1f} Hz;  grey: wheelbase ripple "
                              f"v/p = {snap.wheelbase_hz:.2f} Hz and multiples;  ▼ modes")

    def _background(self):
        key = tuple(self.tops.values())
        if key in self._backgrounds:
            self._backgrounds.move_to_end(key)
            return self._backgrounds[key]
        for name, ax in self.axes.items():
            ax.set_ylim(self.tops[name] * 10.0 ** -_Y_DECADES, self.tops[name])
        with mpl.rc_context(STYLE):
            self.fig.canvas.draw()                    # animated artists are left out
        self.full_renders += 1
        bg = self.fig.canvas.copy_from_bbox(self.fig.bbox)
        self._backgrounds[key] = bg
        if len(self._backgrounds) > CACHE_SIZE:
            self._backgrounds.popitem(last=False)
        return bg

    def render(self) -> np.ndarray:
        """Draw the figure on its canvas; returns the RGBA pixels (H, W, 4) uint8."""
        canvas = self.fig.canvas
        bg = self._background()
        for name, ax in self.axes.items():       # the y ranges of the background in use
            ax.set_ylim(self.tops[name] * 10.0 ** -_Y_DECADES, self.tops[name])
        canvas.restore_region(bg)
        with mpl.rc_context(STYLE):
            for name, ax in self.axes.items():
                ax.draw_artist(self.lines[name])
            for artist in self._marks:
                artist.axes.draw_artist(artist)
            self.fig.draw_artist(self.caption)
        return np.asarray(canvas.buffer_rgba())

    def png(self) -> bytes:
        """The figure as PNG bytes."""
        buf = io.BytesIO()
        Image.fromarray(self.render()).save(buf, format="png", compress_level=PNG_COMPRESS_LEVEL)
        return buf.getvalue()

    def full_png(self) -> bytes:
        """The same figure by a plain full render (``savefig``), for checking the blitted one."""
        for a in (*self.lines.values(), *self._marks, self.caption):
            a.set_animated(False)
        try:
            for name, ax in self.axes.items():
                ax.set_ylim(self.tops[name] * 10.0 ** -_Y_DECADES, self.tops[name])
            buf = io.BytesIO()
            with mpl.rc_context(STYLE):
                self.fig.canvas.draw()
            Image.fromarray(np.asarray(self.fig.canvas.buffer_rgba())).save(buf, format="png",
                                                                              compress_level=PNG_COMPRESS_LEVEL)
            return buf.getvalue()
        finally:
            for a in (*self.lines.values(), *self._marks, self.caption):
                a.set_animated(True)
