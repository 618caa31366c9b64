"""The diagnosis report's evidence pages (issue #8 item 9): each detector's statistic against its threshold."""

import numpy as np
import pytest

from freqscoot.diagnosis.diagnose import diagnose
from freqscoot.diagnosis.generator import hidden_effect_run
from freqscoot.diagnosis.report import detector_statistics, finding_figure
from freqscoot.report.document import texts_outside


def test_statistics_read_from_each_detectors_evidence():
    mode = {"peak_statistic": {"deck": 6.0, "handlebar": 2.0}, "peak_threshold": 4.77}
    assert detector_statistics(mode) == [("matched-filter z", {"deck": 6.0, "handlebar": 2.0}, 4.77)]
    speed = {"likelihood_ratio": 40.0, "likelihood_ratio_threshold": 12.5}
    assert detector_statistics(speed) == [("likelihood ratio", {"all channels": 40.0}, 12.5)]
    leak = {"likelihood_ratio": {"handlebar": 4.0}, "likelihood_ratio_threshold": 11.0,
            "rigid_frame_residual": {"handlebar": {"ratio": 0.69, "threshold": 0.649}}, "axis_coherence": {}}
    names = [s[0] for s in detector_statistics(leak)]
    assert names == ["likelihood ratio", "non-rigid share R̂ of the low band"]
    assert detector_statistics(leak)[1][1:] == ({"handlebar": 0.69}, 0.649)
    # A calibration or a road-shape finding has no detector statistic of its own.
    assert detector_statistics({"parameter": "tires.damping_front_Ns_m", "interval_95": [1, 2]}) == []


@pytest.fixture(scope="module")
def mode_diagnosis():
    sr = hidden_effect_run(0, "unmodelled_mode")
    return diagnose(sr.run, sr.config, intervals=False)


def test_mode_page_shows_the_matched_filter_against_its_threshold(mode_diagnosis):
    d = mode_diagnosis
    k = next(i for i, f in enumerate(d.findings) if f["cause"] == "unmodelled_mode")
    ev = d.findings[k]["evidence"]
    fig = finding_figure(d, k)
    assert len(fig.axes) == 2 and texts_outside(fig) == []
    ax = fig.axes[1]
    assert any(np.allclose(line.get_ydata(), 1.0) and line.get_linestyle() == "--" for line in ax.get_lines())
    points = np.concatenate([line.get_ydata() for line in ax.get_lines() if line.get_marker() == "o"])
    z = np.array(list(ev["peak_statistic"].values()))
    assert np.allclose(np.sort(points), np.sort(z / ev["peak_threshold"]))
    assert np.max(points) > 1.0          # the accepted mode is significant on its channels


def _frequency_labels(ax):
    """The labelled ticks within the axis, and the 1-2-5 series a reader needs there."""
    ax.figure.canvas.draw()
    lo, hi = ax.get_xlim()
    shown = [t.get_text() for t, x in zip(ax.get_xticklabels(), ax.get_xticks()) if lo <= x <= hi]
    return shown, [f"{m * 10 ** e:g}" for e in range(-1, 4) for m in (1, 2, 5) if lo <= m * 10 ** e <= hi]


def test_pages_label_the_frequency_axis_readably_and_name_the_run(mode_diagnosis):
    from freqscoot.diagnosis.report import channel_figure
    d = mode_diagnosis
    c = d.context.channels[0]
    figs = [channel_figure(d, c, run="RUN.csv"), finding_figure(d, 0, run="RUN.csv")]
    # 1, 2, 5 per decade, as plain numbers (not only 10¹, 10²), so 21 Hz can be read off.
    for ax in (figs[0].axes[0], figs[0].axes[1], figs[1].axes[0]):
        shown, want = _frequency_labels(ax)
        assert shown == want and {"2", "5", "10", "20", "50"} <= set(want)
    for fig in figs:
        assert fig.axes[0].get_title().startswith("RUN.csv: ") and texts_outside(fig) == []
    assert not channel_figure(d, c).axes[0].get_title().startswith("RUN")   # no name given: none shown


def test_psd_page_keeps_the_measured_spectrum_readable_when_the_model_falls_away():
    """Above the model's road cut-off the model before falls to ~1e-14 (m/s²)²/Hz: the PSD axis ran
    down to it, twelve decades, the measured spectrum squeezed into the top two. The axis now ends
    30 dB beyond the measured spectrum, where the residual panel clips too."""
    from freqscoot.diagnosis.report import channel_figure

    sr = hidden_effect_run(0, "road_cutoff")
    d = diagnose(sr.run, sr.config, intervals=False)
    for i, c in enumerate(d.context.channels):
        S, Mb = d.context.spectra.psd[i], d.context.evaluate(d.state_before)[i]
        assert Mb.min() < 1e-6 * S.min()             # the case: a model far below the data
        lo, hi = channel_figure(d, c).axes[0].get_ylim()
        assert lo >= 0.99e-3 * S.min() and hi <= 1.01e3 * S.max()
        assert lo <= S.min() and hi >= S.max()       # the measured spectrum is all on the axis


def test_a_finding_with_an_empty_finding_band_says_why_it_has_no_band_gain():
    """Where the extension changes the model nowhere by more than the Welch half-width, its finding
    band is empty and its gain None: the line read "does not meet the gain criterion" with no number,
    beside lines that give "(0.11 dB over its band)"."""
    from freqscoot.diagnosis.report import finding_summary

    fd = {"cause": "road_waviness", "description": "road shape", "evidence": {
        "gain_criterion_met": False, "gain_db_finding_band": None, "finding_band_fraction": 0.0}}
    ex = {"parameters": {"waviness": 2.114}}
    text = finding_summary(fd, ex)
    assert text.endswith("does not meet the gain criterion (no bin where it changes the model by more than "
                         "the measured spectrum's 95 % half-width)"), text
    fd["evidence"].update(gain_db_finding_band=0.25, finding_band_fraction=0.2)
    assert finding_summary(fd, ex).endswith("does not meet the gain criterion (0.25 dB over its band)")
