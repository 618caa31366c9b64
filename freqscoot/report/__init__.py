"""The PDF report and its figures.

:func:`build_report` writes one A4 PDF (bookmarked; or one self-contained HTML file) for
one or more configurations, typeset by :mod:`freqscoot.report.document`; the figure
functions return plain matplotlib Figures for use on their own (e.g. in Jupyter):

* :func:`psd_figure` -- direct acceleration PSDs at the four points (paper Figs. 4-5);
* :func:`overlay_figure` -- Welch PSD of a time-domain run, with its 95 % band, over
  the direct PSD (numbers from :func:`welch_vs_direct`);
* :func:`linearity_figure` -- contact loss and nonlinear-vs-linear PSD deviation by
  road class, from :func:`freqscoot.linearity.linearity_check` rows;
* :func:`comfort_psd_figure` -- Wk/Wh-weighted PSDs at the rider's feet and grip;
* :func:`speed_figure` -- Wk/Wh RMS and DLC against speed, one line per case.

Nothing here touches matplotlib's global state (no pyplot, no backend switch).
"""

from .figures import (WelchComparison, comfort_psd_figure, linearity_figure, overlay_figure, psd_figure,
                      speed_figure, welch_vs_direct)
from .pdf import build_report

__all__ = ["WelchComparison", "build_report", "comfort_psd_figure", "linearity_figure", "overlay_figure",
           "psd_figure", "speed_figure", "welch_vs_direct"]
