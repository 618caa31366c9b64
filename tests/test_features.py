"""The features of the paper's Figures 4 and 5, found numerically in the direct PSDs.

What is a check of what (issue #11): the wheelbase (0.80 m) was chosen from the 2.5 bar
case's v/p ≈ 8 Hz, so that test is a *consistency check* of the calibration, not a
validation. Validation is what no calibration used: the 1.5 bar case's ripple at v/p ≈ 6 Hz
(a prediction from the wheelbase and its speed), the road cut-off at v/λ_min, the ripple's
group-delay offset, the pitch peak at all four points, the wheel peaks in the PSDs.
"""

import numpy as np
import pytest

import freqscoot as fs
from freqscoot.analysis import POINTS
from freqscoot.paper import PAPER_CUTOFF_HZ, PAPER_WHEELBASE_FILTER_HZ, road_cutoff_hz, wheelbase_filter_hz
from freqscoot.spectra.features import cutoff_frequency_hz, peak_frequencies_hz, ripple_spacing_hz

F = np.arange(0.5, 120.0, 0.01)


@pytest.fixture(scope="module", params=fs.CASES)
def case(request):
    cfg = fs.load_config(request.param)
    return request.param, cfg, fs.psd(cfg, F, outputs=POINTS)


def test_consistency_wheelbase_from_v_over_p_at_23_kmh():
    """Calibration input: p = 0.80 m was read off the paper's 8 Hz at ≈23 km/h (Eq. 3)."""
    name = "paper-2.5bar-23kmh"
    assert wheelbase_filter_hz(fs.load_config(name)) == pytest.approx(PAPER_WHEELBASE_FILTER_HZ[name], rel=0.05)


def test_validation_wheelbase_filter_at_17_kmh():
    """Prediction: the same wheelbase at the 1.5 bar case's speed gives the paper's "about 6 Hz"."""
    name = "paper-1.5bar-17kmh"
    assert wheelbase_filter_hz(fs.load_config(name)) == pytest.approx(PAPER_WHEELBASE_FILTER_HZ[name], rel=0.05)


@pytest.mark.parametrize("point", ["front_hub", "handlebar"])
def test_ripple_spacing_is_v_over_p(case, point):
    # The apparent spacing is 1/(τ + τ_g), τ = p/v: the mean group delay τ_g of H_r/H_f
    # over the band adds a few milliseconds to the wheelbase delay (see ripple_spacing_hz).
    _, cfg, r = case
    tau = 1.0 / wheelbase_filter_hz(cfg)
    s = ripple_spacing_hz(F, r[point], band=(2, 40), expected_hz=1 / tau)
    assert 0.0 <= 1.0 / s - tau < 0.01


@pytest.mark.parametrize("factor", [0.6, 0.8, 1.3, 1.6])
def test_ripple_follows_speed(factor):
    # Speed changes τ = p/v; the measured ripple delay 1/s tracks it, the vehicle's own
    # group delay τ_g staying a few milliseconds (a missing or doubled delay would be off
    # by ≥ 75 ms at these speeds).
    cfg = fs.load_config("paper-2.5bar-23kmh").replace(speed_kmh=23.0 * factor)
    tau = 1 / wheelbase_filter_hz(cfg)
    s = ripple_spacing_hz(F, fs.psd(cfg, F)["front_hub"], expected_hz=1 / tau)
    assert 0.0 <= 1.0 / s - tau < 0.012


def test_road_cutoff_at_v_over_lambda_min(case):
    name, cfg, r = case
    fc = road_cutoff_hz(cfg)
    # The paper: deviation "above 60 Hz" at 23 km/h, a cut-off "about 50 Hz" at 17 km/h; the
    # model's v/λ_min is 63.9 and 47.2 Hz (+6.5 %, −5.6 %).
    assert fc == pytest.approx(PAPER_CUTOFF_HZ[name], rel=0.10)
    if name == "paper-2.5bar-23kmh":
        assert fc >= PAPER_CUTOFF_HZ[name]
    for p in POINTS:
        assert cutoff_frequency_hz(F, r[p]) == pytest.approx(fc, abs=0.02)


def test_modal_peaks_appear_in_the_psds(case):
    _, cfg, r = case
    modes = {m.character: m.frequency_hz for m in fs.modes(cfg)}
    # Front wheel peak at the front hub, pitch/rider peak near 4.5 Hz at every point (paper
    # Section 4: "a resonance peak at about 4.5 Hz for all the inspected points").
    peaks = peak_frequencies_hz(F, r["front_hub"], prominence_db=1.0)
    assert np.min(np.abs(peaks - modes["front_wheel"])) < 0.1 * modes["front_wheel"]
    for p in POINTS:
        pk = peak_frequencies_hz(F, r[p], band=(2, 8), prominence_db=1.0)
        assert np.min(np.abs(pk - modes["pitch"])) < 0.5, p


def test_rear_wheel_peak_below_cutoff_at_23_kmh():
    cfg = fs.load_config("paper-2.5bar-23kmh")
    r = fs.psd(cfg, F)
    rear = {m.character: m.frequency_hz for m in fs.modes(cfg)}["rear_wheel"]
    peaks = peak_frequencies_hz(F, r["rear_hub"], band=(30, 62), prominence_db=1.0)
    assert np.min(np.abs(peaks - rear)) < 0.08 * rear
