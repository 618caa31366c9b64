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


def test_accepted_lines_are_marked_at_their_orders_in_their_channel_s_colour():
    """The stars sat at each line's frequency over the logged wheel frequency (orders 1, 2, 4 of a
    ride drawn at 0.88, 1.76, 3.54) and all in one colour, whatever their channel."""
    from matplotlib.colors import to_rgba

    from freqscoot.diagnosis.report import channel_colour

    sr = hidden_effect_run(0, "periodic_excitation")
    d = diagnose(sr.run, sr.config, intervals=False)
    k = next(i for i, f in enumerate(d.findings) if f["cause"] == "periodic_excitation")
    det = d.findings[k]["evidence"]["line_statistic"]
    fig = finding_figure(d, k)
    assert texts_outside(fig) == []
    stars = [ln for ln in fig.axes[1].get_lines() if ln.get_marker() == "*"]
    for c in {x["channel"] for x in det}:
        (star,) = [ln for ln in stars if ln.get_label().startswith(f"{c}: ")]
        assert sorted(star.get_xdata()) == sorted(x["order"] for x in det if x["channel"] == c)
        assert to_rgba(star.get_color()) == to_rgba(channel_colour(c))


def test_a_channel_has_one_colour_on_every_page(mode_diagnosis):
    from matplotlib.colors import to_rgba

    from freqscoot.diagnosis.report import channel_colour

    assert [channel_colour(c) for c in ("front_hub", "rear_hub", "deck", "handlebar")] == ["C0", "C1", "C2", "C3"]
    d = mode_diagnosis
    for k in range(len(d.findings)):
        for ln in finding_figure(d, k).axes[0].get_lines():
            c = ln.get_label().split(":")[0]
            if c in d.context.channels:
                assert to_rgba(ln.get_color(), 1) == to_rgba(channel_colour(c), 1)


def test_the_words_of_a_finding_say_what_its_numbers_are():
    from freqscoot.diagnosis.causes.rider import CUTOFF_RANGE, LEAK_MARGIN
    from freqscoot.diagnosis.report import bound_lines, finding_summary, frequency_phrase

    # A road cut-off the data do not show in the band is reported at the model's own cut-off.
    cut = {"cause": "road_cutoff", "frequency_hz": 59.44, "evidence": {"data_cutoff_hz": None}}
    assert frequency_phrase(cut) == " above the band (road content above the model's cut-off at 59.44 Hz)"
    assert frequency_phrase({**cut, "evidence": {"data_cutoff_hz": 16.87}, "frequency_hz": 16.87}) == " at 16.87 Hz"
    # A low-band term: one accepted force in the summary and on its page; a corner interval that is the
    # whole search range is said to be.
    ev = {"rider_force": {"handlebar": {"rms_N": 108.0, "at": "handlebar"}}, "rider_force_bound_N": 260.0,
          "corner_interval_95_hz": {"handlebar": list(CUTOFF_RANGE)}}
    fd = {"cause": "rider_input", "frequency_hz": 2.01, "evidence": ev, "description": ""}
    text = finding_summary(fd, {"parameters": {"corner_hz": 2.01}})
    accepted = f"{260.0 * LEAK_MARGIN ** 0.5:.0f} N"
    assert f"at most {accepted} accepted" in text and any(f"accepted up to {accepted}" in b for b in bound_lines(ev))
    assert "the data do not fix the corner" in text and "do not fix" in frequency_phrase(fd)


def test_a_calibration_kept_where_its_misfit_falls_on_is_not_said_to_fit():
    """A rear-tire damping kept at 491.3 N·s/m while the final model's misfit fell on toward the
    plausible 1000 was stated as "491.3 fits the data"."""
    from freqscoot.diagnosis.causes.calibration import _estimate_entries, consistent_record

    args = ("damping_mismatch", "tires.damping_rear_Ns_m", "rear_wheel", 0.33, 100.0, 491.3)
    kept = _estimate_entries(*args, toward=["upper", 1000.0])["statement"]
    assert "fits the data" not in kept and "at least 80 % low" in kept and "upper end, 1000" in kept
    assert "491.3 fits the data (×4.91 the model's)" in _estimate_entries(*args)["statement"]
    ev = {"parameter": "tires.damping_rear_Ns_m", "interval_95": [60.0, 1000.0], "mode": "rear_wheel",
          "misfit_toward_end": ["upper", 1000.0]}
    rec = consistent_record({"cause": "damping_mismatch", "channels": ["deck"], "evidence": ev},
                            {"parameters": {"tires.damping_rear_Ns_m": 491.3, "model_value": 100.0}})
    assert "fits best" not in rec["statement"] and "toward the plausible range's upper end" in rec["statement"]


def test_the_calibration_panel_does_not_call_a_kept_value_fitted():
    """The panel's marker read "fitted by the diagnosis (final model)" for a value kept where the
    misfit falls on toward the range's end (the oakwood street session's rear-tire damping)."""
    from types import SimpleNamespace

    from freqscoot.diagnosis.report import finding_figure as figure

    ev = {"parameter": "tires.damping_rear_Ns_m", "plausible_range": [10.0, 1000.0], "interval_95": [109.0, 1000.0],
          "identifiable": True, "misfit_toward_end": ["upper", 1000.0], "estimate_at_acceptance": 491.3,
          "statement": "kept", "interval_method": "profile"}
    sr = hidden_effect_run(0, "damping_mismatch")
    d = diagnose(sr.run, sr.config, intervals=False)
    k = next(i for i, f in enumerate(d.findings) if f["cause"] == "damping_mismatch")
    d.findings[k]["evidence"] = {**d.findings[k]["evidence"], **ev}
    d.extensions[k]["parameters"] = {"tires.damping_rear_Ns_m": 491.3, "model_value": 100.0}
    cand, err = d.steps[k]
    d.steps[k] = (SimpleNamespace(**{**vars(cand), "parameters": {"model_value": 100.0}}), err)
    labels = [ln.get_label() for ln in figure(d, k).axes[1].get_lines()]
    assert any(lb.startswith("value accepted, kept by the final model") for lb in labels)
    assert not any(lb.startswith("fitted by the diagnosis") for lb in labels)


def test_a_long_summary_goes_on_over_pages_instead_of_off_the_page(tmp_path):
    # Many data notes and findings ran the summary text off the page's foot.
    import matplotlib.pyplot as plt
    from pypdf import PdfReader

    from freqscoot.diagnosis.report import text_pages, write_pages

    text = "\n".join(f"line {i}: " + "x" * 80 for i in range(300))
    chunks = text_pages(text, 2, 7.5)
    assert len(chunks) == 4 and "\n".join(chunks) == text
    fig = plt.figure(figsize=(8.27, 11.69))       # the first page as write_pages lays it out
    fig.text(0.06, 0.96, "heading\nsecond line", fontsize=14, va="top")
    fig.text(0.06, 0.95 - 0.025 * 2, chunks[0], family="monospace", fontsize=7.5, va="top")
    assert texts_outside(fig) == []
    plt.close(fig)
    out = tmp_path / "long.pdf"
    write_pages(out, "t", "a heading", text, [])
    assert len(PdfReader(out).pages) == len(text_pages(text, 1, 7.5))
