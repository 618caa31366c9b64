"""The rigid-frame residual of the orientation-leak detector (freqscoot.diagnosis.causes.rider.rigid_residual).

A frame point at x along the wheelbase p of a rigid frame moves as (1 − x/p)·rear + (x/p)·front;
whatever a sensor there adds beyond that is the residual. Closed-form checks: an exact rigid
point has no residual; an added independent signal of known power share is recovered; at the
null's boundary (added part = rigid part) the estimate scatters about 1/2 with the variance
1/(2ν_b) the threshold is built on (delta method, rider.rigid_residual).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from freqscoot.config import load_config
from freqscoot.diagnosis.causes.rider import rigid_residual
from freqscoot.diagnosis.spectra import measured_spectra

FS = 128.0
CFG = load_config("paper-2.5bar-23kmh")


def _smooth_noise(rng, n):
    """Stationary broadband motion: white noise through a 2nd-order 5 Hz low-pass (unit white input)."""
    from scipy.signal import butter, lfilter
    b, a = butter(2, 5.0, fs=FS)
    return lfilter(b, a, rng.standard_normal(n))


def _ctx(channels):
    rec = SimpleNamespace(channels=channels, sample_rate_hz=FS, segment_ranges=())
    spectra = measured_spectra(channels, FS, band=(1.0, 0.4 * FS))
    return SimpleNamespace(record=rec, df=spectra.df_hz, memo={}, channels=spectra.channels, spectra=spectra)


def _run(rng, share, duration_s=60.0):
    """Hubs, a deck, and a handlebar whose added independent part has ``share`` of its low-band power."""
    n = int(duration_s * FS)
    front, rear = _smooth_noise(rng, n), _smooth_noise(rng, n)
    k = CFG.flat()["frame.handlebar_x_m"] / CFG.flat()["wheelbase_m"]
    rigid = (1 - k) * rear + k * front
    extra = _smooth_noise(rng, n)
    # All three signals share one spectral shape; independent hubs give the rigid part the
    # power factor (1 − k)² + k², so this scale sets the added part's share in every bin.
    scale = np.sqrt(share / (1 - share) * ((1 - k) ** 2 + k ** 2))
    kd = CFG.flat()["frame.deck_x_m"] / CFG.flat()["wheelbase_m"]
    return {"front_hub": front, "rear_hub": rear, "deck": (1 - kd) * rear + kd * front,
            "handlebar": rigid + scale * extra}


def test_rigid_point_has_no_residual():
    rr = rigid_residual(_ctx(_run(np.random.default_rng(1), 0.0)), SimpleNamespace(config=CFG), "handlebar")
    assert rr["ratio"] < 1e-20 and rr["ratio"] < rr["threshold"]
    assert rr["position_fraction"] == pytest.approx(0.72 / 0.8)


@pytest.mark.parametrize("share", [0.2, 0.8])
def test_added_part_share_recovered(share):
    rr = rigid_residual(_ctx(_run(np.random.default_rng(2), share)), SimpleNamespace(config=CFG), "handlebar")
    # Sampling scatter of the ratio over a few bins of ν ≈ 118: a few hundredths.
    assert rr["ratio"] == pytest.approx(share, abs=0.08)
    assert (rr["ratio"] > rr["threshold"]) == (share > 0.5)


def test_null_boundary_scatter_matches_the_delta_method_variance():
    rng = np.random.default_rng(3)
    out = [rigid_residual(_ctx(_run(rng, 0.5, 30.0)), SimpleNamespace(config=CFG), "handlebar") for _ in range(60)]
    r = np.array([o["ratio"] for o in out])
    # The threshold's z·σ over z gives σ = 1/√(2ν_b).
    from freqscoot.diagnosis.significance import normal_threshold, per_test_alpha
    z = normal_threshold(per_test_alpha("orientation_leak", 2))
    sigma = (out[0]["threshold"] - 0.5) / z
    assert abs(r.mean() - 0.5) < 3 * sigma / np.sqrt(r.size)
    # 60 replicates: the sample standard deviation within ±30 % of σ (its own scatter ≈ 9 %).
    assert r.std(ddof=1) == pytest.approx(sigma, rel=0.3)


def test_needs_both_hubs_and_a_frame_point():
    ch = _run(np.random.default_rng(4), 0.5)
    state = SimpleNamespace(config=CFG)
    assert rigid_residual(_ctx({k: v for k, v in ch.items() if k != "rear_hub"}), state, "handlebar") is None
    assert rigid_residual(_ctx(ch), state, "front_hub") is None


@pytest.mark.parametrize("fc", [3.0, 5.5])
def test_term_corner_recovered_up_to_the_low_band_top(fc):
    # A non-rigid part of exactly the extension's shape (2nd-order Butterworth: |H|² = 1/(1 + (f/f_c)⁴))
    # gets its corner back, also above the rider band's 4 Hz top: a frame sensor turns with the
    # frame's pitch (4.6 Hz here), so the leak's corner may reach LOW_BAND_TOP × the pitch mode.
    from scipy.signal import butter, lfilter

    from freqscoot.diagnosis.causes.rider import LOW_BAND_TOP, _FC_FINE, _pitch_hz

    assert fc < LOW_BAND_TOP * _pitch_hz(CFG)
    b, a = butter(2, fc, fs=FS)
    k = CFG.flat()["frame.handlebar_x_m"] / CFG.flat()["wheelbase_m"]
    kd = CFG.flat()["frame.deck_x_m"] / CFG.flat()["wheelbase_m"]
    est = []
    for seed in range(8):
        rng = np.random.default_rng(40 + seed)
        n = int(60 * FS)
        front, rear = _smooth_noise(rng, n), _smooth_noise(rng, n)
        ch = {"front_hub": front, "rear_hub": rear, "deck": (1 - kd) * rear + kd * front,
              "handlebar": (1 - k) * rear + k * front + 3.0 * lfilter(b, a, rng.standard_normal(n))}
        est.append(rigid_residual(_ctx(ch), SimpleNamespace(config=CFG), "handlebar")["term"]["fc"])
    ln = np.log(est)
    # The median's standard error (1.25 σ/√n of a normal sample) from the seeds' own scatter, and
    # half a step of the corner grid.
    tol = 3 * 1.25 * ln.std(ddof=1) / np.sqrt(ln.size) + 0.5 * np.log(_FC_FINE[1] / _FC_FINE[0])
    assert abs(np.median(ln) - np.log(fc)) < tol, (est, tol)
