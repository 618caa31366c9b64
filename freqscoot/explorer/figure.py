"""The explorer's PSD figure: the report's 2×2 panels, redrawn by blitting.

The panels, the curve style and the marks (road cut-off v/λ_min, wheelbase ripple v/p and
its multiples) are the report's own (:mod:`freqscoot.report.figures`); the modes are in
the explorer's mode table rather than on the curves (their labels are a third of a full
redraw's cost). What this module adds is speed: a full Agg render of four log-log panels
costs 0.2-0.6 s here, most of it the axes (log ticks, labels, grid), which do not change
when a slider moves. So each panel's axes are rendered once per y range and kept as a
background; an update restores the four backgrounds and draws only the curves, the marks
and the caption on them (``Axes.draw_artist``), then encodes the canvas as PNG for an
``ipywidgets.Image``.

The y ranges are whole decades with hysteresis: a panel keeps its range while its peak
stays 0.3-2 decades below the top, so a slider move rarely changes one, and a change
renders that one panel alone (its background is then cached too).
"""

from __future__ import annotations

import io
import math
from collections import OrderedDict

import matplotlib as mpl
import numpy as np
from matplotlib.transforms import Bbox
from PIL import Image

from ..report.figures import (
    PSD_BAND_HZ, STYLE, _Y_DECADES, _mark_cutoff, _mark_wheelbase, _positive, new_figure, psd_panels,
)

#: Figure size [in] and resolution [dpi]: 720 × 480 px. Render time grows with the pixel count.
FIGSIZE_IN, DPI = (9.0, 6.0), 80
#: Panel backgrounds kept (one per panel and y range; 0.35 MB each at 720 × 480).
CACHE_SIZE = 64
#: Hysteresis of the y range [decades]: a new top is the power of ten at least
#: ``_PEAK_DECADES[0]`` above the peak (so 0.3-1.3 decades above it); it stays while the
#: peak is ``_PEAK_DECADES[0]``-``_PEAK_DECADES[1]`` decades below it.
_PEAK_DECADES = (0.3, 2.0)
#: Height of the caption strip under the panels [figure fraction].
_STRIP = 0.05
#: zlib level of the PNG: 1 encodes ≈ 3× faster than the default 6 for ≈ 20 % more bytes,
#: which do not matter on a local connection.
PNG_COMPRESS_LEVEL = 1


def decade_top(peak: float, previous: float | None = None) -> float:
    """Top of a log y range [unit of ``peak``]: a power of ten 0.3-2 decades above the peak —
    ``previous`` if it still is, else the first one at least 0.3 decades above the peak."""
    if not (peak > 0 and math.isfinite(peak)):
        return previous or 1.0
    if previous is not None and _PEAK_DECADES[0] <= math.log10(previous / peak) <= _PEAK_DECADES[1]:
        return previous
    return 10.0 ** math.ceil(math.log10(peak) + _PEAK_DECADES[0])


class PsdFigure:
    """Four log-log PSD panels with the report's marks.

    Parameters
    ----------
    units : dict
        Point -> unit of the signal (``"m/s²"``).

    Attributes
    ----------
    full_renders : int
        Panel renders so far (one per new panel y range; the first update renders four).
    """

    def __init__(self, units: dict, *, figsize=FIGSIZE_IN, dpi: int = DPI):
        with mpl.rc_context(STYLE):
            self.fig = new_figure(figsize)
            self.fig.set_dpi(dpi)
            self.axes = psd_panels(self.fig, units, band=PSD_BAND_HZ, top=0.93, bottom=0.13)
            self.fig.subplots_adjust(left=0.09, right=0.93)
            for ax in self.axes.values():
                # Fixed title and label positions: the automatic ones are laid out from the tick
                # labels' extents on every render (a third of its cost) and would move with them.
                ax.set_title(ax.get_title(), y=1.0, pad=4)
                ax.yaxis.set_label_coords(-0.13, 0.5)
                ax.xaxis.set_label_coords(0.5, -0.12)
            self.caption = self.fig.text(0.5, 0.015, "", ha="center", va="bottom", fontsize=9, animated=True)
        self.lines = {name: ax.plot([], [], color="black", lw=1.1, animated=True)[0]
                      for name, ax in self.axes.items()}
        self.tops = {name: None for name in self.axes}
        self._marks: list = []
        self._mark_key = None
        self._backgrounds: OrderedDict = OrderedDict()
        self._blank = None
        self.full_renders = 0

    def update(self, snap) -> None:
        """Show a :class:`~freqscoot.explorer.state.Snapshot`: curves, marks, y ranges, caption."""
        f = snap.frequency_hz
        band = (f >= PSD_BAND_HZ[0]) & (f <= PSD_BAND_HZ[1])
        # The marks depend on v/p and v/λ_min only: kept when a slider leaves both alone.
        key = (snap.wheelbase_hz, snap.cutoff_hz)
        renew = key != self._mark_key
        if renew:
            for artist in self._marks:
                artist.remove()
            self._marks, self._mark_key = [], key
        with mpl.rc_context(STYLE):
            for name, ax in self.axes.items():
                S = snap.psd[name][band]
                self.lines[name].set_data(f[band], _positive(S))
                if renew:
                    before = set(ax.lines) | set(ax.texts)
                    _mark_wheelbase(ax, snap.wheelbase_hz, PSD_BAND_HZ[1])
                    _mark_cutoff(ax, snap.cutoff_hz)
                    self._marks += [a for a in (*ax.lines, *ax.texts) if a not in before]
                peak = float(np.nanmax(S)) if np.any(S > 0) else math.nan
                self.tops[name] = decade_top(peak, self.tops[name])
        for artist in self._marks:
            artist.set_animated(True)
        self.caption.set_text(f"dashed: road cut-off v/λ_min = {snap.cutoff_hz:.1f} Hz;  grey: wheelbase ripple "
                              f"v/p = {snap.wheelbase_hz:.2f} Hz and multiples")

    def _regions(self):
        """Canvas rectangles [px] of the panels (title, tick labels and axis labels included):
        the figure's quadrants above the caption strip."""
        W, H = self.fig.bbox.width, self.fig.bbox.height
        names = list(self.axes)
        y_mid = (self.axes[names[0]].get_position().y0 + self.axes[names[2]].get_position().y1) / 2 * H
        y_strip = _STRIP * H
        return {names[0]: Bbox([[0, y_mid], [W / 2, H]]), names[1]: Bbox([[W / 2, y_mid], [W, H]]),
                names[2]: Bbox([[0, y_strip], [W / 2, y_mid]]), names[3]: Bbox([[W / 2, y_strip], [W, y_mid]])}

    def _panel_background(self, name: str):
        key = (name, self.tops[name])
        if key in self._backgrounds:
            self._backgrounds.move_to_end(key)
            return self._backgrounds[key]
        ax = self.axes[name]
        ax.set_ylim(self.tops[name] * 10.0 ** -_Y_DECADES, self.tops[name])
        others = [a for a in self.axes.values() if a is not ax]
        for a in others:
            a.set_visible(False)
        try:
            with mpl.rc_context(STYLE):
                self.fig.canvas.draw()                # this panel only; animated artists left out
        finally:
            for a in others:
                a.set_visible(True)
        self.full_renders += 1
        bg = self.fig.canvas.copy_from_bbox(self._regions()[name])
        self._backgrounds[key] = bg
        if len(self._backgrounds) > CACHE_SIZE:
            self._backgrounds.popitem(last=False)
        return bg

    def background(self) -> np.ndarray:
        """The canvas with the cached backgrounds only (no curves, marks, caption), RGBA (H, W, 4)."""
        self._restore_backgrounds()
        return np.asarray(self.fig.canvas.buffer_rgba()).copy()

    def _restore_backgrounds(self) -> None:
        canvas = self.fig.canvas
        backgrounds = {name: self._panel_background(name) for name in self.axes}
        if self._blank is None:                       # the caption strip, white
            self._blank = canvas.copy_from_bbox(Bbox([[0, 0], [self.fig.bbox.width, _STRIP * self.fig.bbox.height]]))
        canvas.restore_region(self._blank)
        for name, ax in self.axes.items():
            ax.set_ylim(self.tops[name] * 10.0 ** -_Y_DECADES, self.tops[name])
            canvas.restore_region(backgrounds[name])

    def render(self) -> np.ndarray:
        """Draw the figure on its canvas; returns the RGBA pixels (H, W, 4) uint8."""
        self._restore_backgrounds()
        with mpl.rc_context(STYLE):
            for name, ax in self.axes.items():
                ax.draw_artist(self.lines[name])
            for artist in self._marks:
                artist.axes.draw_artist(artist)
            self.fig.draw_artist(self.caption)
        return np.asarray(self.fig.canvas.buffer_rgba())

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
