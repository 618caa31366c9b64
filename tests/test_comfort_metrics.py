"""Comfort metrics: PSD-based weighted r.m.s., time-domain weighting, VDV, crest factor,
ISO 2631-1 Annex C labels, A(8) and the Directive 2002/44/EC assessment."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy import integrate

from freqscoot.comfort import (
    COMFORT_THRESHOLDS,
    ExposureAssessment,
    comfort_reaction,
    crest_factor,
    daily_exposure_a8,
    exposure_assessment,
    vdv,
    weight_signal,
    weighted_rms,
    weighting,
)
from freqscoot.errors import FreqscootError

F_GRID = np.linspace(0.0, 200.0, 2001)


# --------------------------------------------------------------------------------------
# weighted_rms: value, batch, validation, properties
# --------------------------------------------------------------------------------------

def test_weighted_rms_of_a_single_tone_is_weight_times_amplitude():
    # A narrow PSD line of area a²/2 at f0 is a sine of amplitude a: a_w = |W(f0)| a/√2.
    f0, a, df = 6.3, 2.0, 1e-3
    f = np.array([f0 - df, f0, f0 + df])
    S = np.array([0.0, a ** 2 / 2 / df, 0.0])
    expected = abs(weighting("Wk", f0)) * a / math.sqrt(2)
    assert weighted_rms(f, S, "Wk") == pytest.approx(expected, rel=1e-6)


def test_weighted_rms_is_the_trapezoid_sum():
    f = np.geomspace(0.1, 200.0, 500)   # non-uniform grid
    S = 1e-3 * (1 + f / 10.0)
    g = np.abs(weighting("Wd", f)) ** 2 * S
    expected = math.sqrt(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(f)))
    assert weighted_rms(f, S, "Wd") == pytest.approx(expected, rel=1e-12)


def test_weighted_rms_batch_matches_loop_and_returns_float_for_1d():
    rng = np.random.default_rng(7)
    S = rng.uniform(0.0, 1e-2, size=(3, 4, F_GRID.size))
    batch = weighted_rms(F_GRID, S, "Wk")
    assert batch.shape == (3, 4)
    loop = np.array([[weighted_rms(F_GRID, S[i, j], "Wk") for j in range(4)] for i in range(3)])
    np.testing.assert_allclose(batch, loop, rtol=1e-13)
    assert isinstance(weighted_rms(F_GRID, S[0, 0], "Wk"), float)


@pytest.mark.parametrize("f, S, field", [
    ([], [], "f"),
    ([1.0], [1.0], "f"),
    ([[1.0, 2.0]], [1.0, 1.0], "f"),
    ([1.0, 1.0, 2.0], [1.0, 1.0, 1.0], "f"),
    ([1.0, 3.0, 2.0], [1.0, 1.0, 1.0], "f"),
    ([-1.0, 2.0], [1.0, 1.0], "f"),
    ([1.0, np.nan], [1.0, 1.0], "f"),
    ([1.0, 2.0], [1.0, 1.0, 1.0], "S"),
    ([1.0, 2.0], 1.0, "S"),
    ([1.0, 2.0], [1.0, -1e-30], "S"),
    ([1.0, 2.0], [1.0, np.inf], "S"),
    ([1.0, 2.0], [[1.0, 1.0], [1.0, np.nan]], "S"),
])
def test_weighted_rms_validation(f, S, field):
    with pytest.raises(FreqscootError) as e:
        weighted_rms(f, S, "Wk")
    assert e.value.field == field
    assert "\n" not in str(e.value) and str(e.value).startswith(f"{field} = ")


def test_weighted_rms_unknown_name():
    with pytest.raises(FreqscootError, match=r"^name = 'Wz': must be one of 'Wk', 'Wd', 'Wh'$"):
        weighted_rms(F_GRID, np.ones_like(F_GRID), "Wz")


# Zeros or values >= 1e-30: scaling denormal PSDs would test float underflow, not a_w.
_psd = hnp.arrays(np.float64, F_GRID.size,
                  elements=st.one_of(st.just(0.0), st.floats(1e-30, 1e3)))
_scale = st.one_of(st.just(0.0), st.floats(1e-30, 1e6))


@given(_psd, _scale, st.sampled_from(["Wk", "Wd", "Wh"]))
@settings(max_examples=40, deadline=None)
def test_weighted_rms_scales_as_sqrt_of_psd_scaling(S, c, name):
    base = weighted_rms(F_GRID, S, name)
    assert base >= 0.0
    assert weighted_rms(F_GRID, c * S, name) == pytest.approx(math.sqrt(c) * base, rel=1e-12,
                                                              abs=1e-300)


@given(_psd, _psd)
@settings(max_examples=40, deadline=None)
def test_weighted_rms_is_monotone_and_subadditive_in_psd(S1, S2):
    # More PSD everywhere never lowers a_w; a_w of a sum of uncorrelated contributions is
    # the root-sum-square, i.e. a_w(S1+S2)² = a_w(S1)² + a_w(S2)².
    a1, a2 = weighted_rms(F_GRID, S1, "Wk"), weighted_rms(F_GRID, S2, "Wk")
    a12 = weighted_rms(F_GRID, S1 + S2, "Wk")
    assert a12 >= max(a1, a2) * (1 - 1e-12)
    assert a12 ** 2 == pytest.approx(a1 ** 2 + a2 ** 2, rel=1e-10, abs=1e-300)


# --------------------------------------------------------------------------------------
# Time domain vs frequency domain on seeded Gaussian random signals
# --------------------------------------------------------------------------------------

# Independent records filtered as one batch: exercises the batched path and halves the
# statistical scatter for the same record length.
CHANNELS = 4


def _white(rng, fs, n):
    """Unit-variance white Gaussian noise: one-sided PSD 2/fs on [0, fs/2]."""
    return rng.standard_normal((CHANNELS, n)), (lambda f: np.full_like(f, 2.0 / fs))


def _resonant(rng, fs, n):
    """FFT synthesis of a Gaussian signal with a rider-like resonance (5 Hz, ζ = 0.15)
    on a white floor: complex-normal bins with E|X_k|² = S(f_k)·n·fs/2 give a one-sided
    PSD S(f) [(m/s²)²/Hz]."""
    def psd(f):
        r = f / 5.0
        return 0.5 / np.abs(1 - r ** 2 + 2j * 0.15 * r) ** 2 + 2e-3
    fk = np.fft.rfftfreq(n, 1.0 / fs)
    amp = np.sqrt(psd(fk) * n * fs / 2.0 / 2.0)
    shape = (CHANNELS, fk.size)
    X = amp * (rng.standard_normal(shape) + 1j * rng.standard_normal(shape))
    X[:, [0, -1]] = 0.0   # DC and Nyquist bins: 2 of 120 001, their power is negligible
    return np.fft.irfft(X, n, axis=-1), psd


@pytest.mark.parametrize("name, fs, duration, make, seed", [
    ("Wk", 2000.0, 120.0, _white, 20240601),
    ("Wd", 2000.0, 120.0, _white, 20240602),
    ("Wk", 2000.0, 120.0, _resonant, 20240603),
    ("Wh", 10000.0, 60.0, _white, 20240604),
])
def test_time_domain_rms_agrees_with_psd_weighted_rms(name, fs, duration, make, seed):
    rng = np.random.default_rng(seed)
    n = int(duration * fs)
    x, psd = make(rng, fs, n)
    # Drop the start-up transient: the slowest pole pair (the 0.4 Hz high-pass of Wk/Wd,
    # decay rate ω1/(2·Q1) = 1.78 1/s) is down to e⁻⁹ after 5 s.
    skip = int(5.0 * fs)
    y = weight_signal(x, fs, name)[:, skip:]
    rms_time = math.sqrt(np.mean(y ** 2))

    f = np.linspace(0.0, fs / 2.0, 200_001)
    S = psd(f)
    a_w = weighted_rms(f, S, name)

    # (1) weight_signal applies the analog weighting itself (frequency domain): no method bias
    # beyond the rounding-level errors benchmarks/bench_weighting_low_rate.py measures.
    G = np.abs(weighting(name, f)) ** 2 * S

    # (2) Statistical scatter of the estimate. For a Gaussian process with one-sided
    # PSD G observed for T, Var(mean square) = (1/T)∫G² df (Bendat & Piersol), so the
    # r.m.s. has relative std ½·sqrt(∫G² df / T)/∫G df = 1/(2 sqrt(B_e T)), B_e being
    # the statistical bandwidth (∫G)²/∫G². 4 σ: a seeded run, but a fair bound for any seed.
    T = y.size / fs   # total over all channels
    sigma = 0.5 * math.sqrt(integrate.trapezoid(G ** 2, f) / T) / integrate.trapezoid(G, f)
    tol = 4.0 * sigma
    assert sigma < 0.03
    assert rms_time / a_w - 1.0 == pytest.approx(0.0, abs=tol), (
        f"{name}: time {rms_time:.5g}, PSD {a_w:.5g}, sigma {sigma:.2e}")


def test_weight_signal_batch_and_validation():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((2, 4000))
    y = weight_signal(x, 1000.0, "Wk")
    assert y.shape == x.shape
    np.testing.assert_allclose(y[1], weight_signal(x[1], 1000.0, "Wk"))
    with pytest.raises(FreqscootError, match="^x = "):
        weight_signal([1.0, np.nan], 1000.0, "Wk")
    for bad in (0.0, -100.0, np.nan):
        with pytest.raises(FreqscootError, match="^fs = "):
            weight_signal(x, bad, "Wk")
    with pytest.raises(FreqscootError, match="^name = "):
        weight_signal(x, 1000.0, "Wx")


# weight_signal applies the analog weighting in the frequency domain at every rate. Bounds: the
# in-band errors benchmarks/bench_weighting_low_rate.py measures (documented in weight_signal: ≤ 8e-7
# in magnitude, phase alike, at these rates and 60 s), with a factor ~10 of margin. Below 2·f2 (Wk/Wd:
# 200 Hz, Wh: 2517.85 Hz) the bilinear filter cannot be made at all; above it (250 Hz, 2.6 and 5 kHz)
# it is off by 9-46 % in band, which the bound separates from by 10⁴.
@pytest.mark.parametrize("name, fs", [("Wk", 100.0), ("Wk", 197.8), ("Wk", 200.0), ("Wd", 197.8),
                                      ("Wh", 197.8), ("Wh", 2000.0), ("Wh", 2517.0),
                                      ("Wk", 250.0), ("Wh", 2600.0), ("Wh", 5000.0)])
def test_weight_signal_follows_the_analog_weighting(name, fs):
    from benchmark_scripts import load

    a = load("bench_weighting_low_rate").accuracy(name, fs, duration_s=60.0)
    assert a["band_mag"] < 1e-5 and a["band_phase"] < 1e-5, a
    # Up to 0.999·fs/2 the jump of the analog phase at Nyquist rings through the record:
    # documented ≤ 6.1e-3 (Wk at 100 Hz, 60 s).
    assert a["all_mag"] < 0.01 and a["all_phase"] < 0.01, a
    if a["filter_band_mag"] is not None:
        assert a["filter_band_mag"] > 1e3 * a["band_mag"], a      # the digital filter it replaces


def test_weight_signal_below_twice_f2_keeps_the_low_pass_shaping_below_nyquist():
    # Wh at 2 kHz: a 990 Hz tone keeps |Wh(990 Hz)|, which includes the band-limiting
    # low-pass at 1258.9 Hz (|H_l(990 Hz)| = 0.853, −1.38 dB): a method that dropped the stage
    # (its corner is above Nyquist) would be 17 % high, one that kept the bilinear compression
    # far lower still.
    fs, f0 = 2000.0, 990.0
    t = np.arange(int(20 * fs)) / fs
    y = weight_signal(np.sin(2 * np.pi * f0 * t), fs, "Wh")[int(5 * fs):int(15 * fs)]
    amp = math.sqrt(2.0 * np.mean(y ** 2))
    assert amp == pytest.approx(abs(weighting("Wh", f0)), rel=1e-4)


def test_weight_signal_frequency_domain_batch_start_from_rest_and_input_kept():
    rng = np.random.default_rng(7)
    x = rng.standard_normal((3, 5000))
    given = x.copy()
    y = weight_signal(x, 197.8, "Wk")
    np.testing.assert_array_equal(x, given)
    assert y.shape == x.shape and y.dtype == np.float64
    np.testing.assert_allclose(y[2], weight_signal(x[2], 197.8, "Wk"), rtol=1e-12, atol=1e-15)
    # Starts from rest like the causal filter: a signal that begins at sample 1000 gives no
    # output before it beyond the tiny non-causal ripple of the Nyquist jump.
    z = np.zeros(5000)
    z[1000:] = x[0, :4000]
    w = weight_signal(z, 197.8, "Wk")
    assert np.max(np.abs(w[:900])) < 1e-3 * np.max(np.abs(w[1000:]))
    # Time-invariant: the delayed signal's output is the delayed output, up to the same ripple
    # (white noise reaches Nyquist, where |Wk| ≈ 0.1 and the analog phase jumps).
    d = w[1000:4000] - weight_signal(x[0, :4000], 197.8, "Wk")[:3000]
    assert np.max(np.abs(d)) < 1e-4 * np.max(np.abs(w))


# --------------------------------------------------------------------------------------
# VDV and crest factor
# --------------------------------------------------------------------------------------

def test_vdv_and_crest_factor_of_a_sine():
    # Whole periods of a·sin: ∫a⁴sin⁴ dt = 3a⁴T/8, so VDV = a (3T/8)^¼; CF = √2.
    # 5 Hz at 1 kHz puts a sample on every crest, so the sampled peak is a.
    fs, T, a = 1000.0, 10.0, 1.5
    t = np.arange(int(T * fs)) / fs
    x = a * np.sin(2 * np.pi * 5.0 * t)
    assert vdv(x, fs) == pytest.approx(a * (3 * T / 8) ** 0.25, rel=1e-9)
    assert crest_factor(x) == pytest.approx(math.sqrt(2), rel=1e-6)


def test_vdv_of_constant_and_crest_factor_of_square_wave():
    assert vdv(np.full(500, 2.0), 100.0) == pytest.approx(2.0 * 5.0 ** 0.25)
    assert crest_factor(np.tile([1.0, -1.0], 50)) == pytest.approx(1.0)


def test_vdv_of_gaussian_noise_follows_fourth_moment():
    # E[a⁴] = 3σ⁴ for a Gaussian, so VDV ≈ σ (3T)^¼. Var(a⁴) = (105 - 9)σ⁸, so the mean
    # of n iid a⁴ has relative std sqrt(96/9/n), and the fourth root divides it by 4.
    rng = np.random.default_rng(11)
    fs, n, sigma = 100.0, 200_000, 0.7
    x = sigma * rng.standard_normal(n)
    rel_std = 0.25 * math.sqrt((105 - 9) / 9 / n)
    expected = sigma * (3 * n / fs) ** 0.25
    assert vdv(x, fs) == pytest.approx(expected, rel=4 * rel_std)


@given(hnp.arrays(np.float64, st.integers(1, 200), elements=st.floats(-50, 50, allow_subnormal=False)),
       st.floats(1e-3, 1e3), st.floats(1.0, 1e4))
@settings(max_examples=50, deadline=None)
def test_vdv_and_crest_factor_scaling(x, c, fs):
    assert vdv(c * x, fs) == pytest.approx(c * vdv(x, fs), rel=1e-12, abs=1e-300)
    assume(np.any(np.abs(x) > 1e-150))  # c·x must not underflow to an all-zero signal
    cf = crest_factor(x)
    # Peak >= r.m.s. >= peak/√n.
    assert 1.0 - 1e-12 <= cf <= math.sqrt(x.size) * (1 + 1e-12)
    assert crest_factor(c * x) == pytest.approx(cf, rel=1e-12)


def test_vdv_crest_factor_batch_and_validation():
    x = np.array([[1.0, -1.0, 1.0, -1.0], [0.0, 0.0, 0.0, 2.0]])
    np.testing.assert_allclose(vdv(x, 2.0), [2.0 ** 0.25, (16 / 2) ** 0.25])
    np.testing.assert_allclose(crest_factor(x), [1.0, 2.0])
    with pytest.raises(FreqscootError, match="^x_weighted = "):
        crest_factor(np.zeros(10))
    with pytest.raises(FreqscootError, match="^x_weighted = "):
        vdv([], 10.0)
    with pytest.raises(FreqscootError, match="^fs = "):
        vdv([1.0], 0.0)


# --------------------------------------------------------------------------------------
# ISO 2631-1 Annex C comfort reactions
# --------------------------------------------------------------------------------------

LABELS = ["not uncomfortable", "a little uncomfortable", "fairly uncomfortable",
          "uncomfortable", "very uncomfortable", "extremely uncomfortable"]


def test_comfort_thresholds_are_geometric_means_of_the_overlaps():
    expected = (0.315, math.sqrt(0.5 * 0.63), math.sqrt(0.8 * 1.0), math.sqrt(1.25 * 1.6),
                math.sqrt(2.0 * 2.5))
    assert COMFORT_THRESHOLDS == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("a_w, label", [
    (0.0, LABELS[0]), (0.3149, LABELS[0]), (0.315, LABELS[1]), (0.5, LABELS[1]),
    (0.56, LABELS[1]), (0.5613, LABELS[2]), (0.63, LABELS[2]), (0.8, LABELS[2]),
    (0.894, LABELS[2]), (0.895, LABELS[3]), (1.0, LABELS[3]), (1.25, LABELS[3]),
    (1.414, LABELS[3]), (1.415, LABELS[4]), (1.6, LABELS[4]), (2.0, LABELS[4]),
    (2.236, LABELS[4]), (2.237, LABELS[5]), (2.5, LABELS[5]), (40.0, LABELS[5]),
])
def test_comfort_reaction_rule(a_w, label):
    assert comfort_reaction(a_w) == label


def test_comfort_reaction_labels_stay_inside_the_printed_bands():
    # Whatever the rule does in an overlap, the label it returns must be one the
    # standard allows for that value.
    bands = {LABELS[0]: (0, 0.315), LABELS[1]: (0.315, 0.63), LABELS[2]: (0.5, 1.0),
             LABELS[3]: (0.8, 1.6), LABELS[4]: (1.25, 2.5), LABELS[5]: (2.0, math.inf)}
    a = np.linspace(0.0, 4.0, 4001)
    for value, label in zip(a, comfort_reaction(a)):
        lo, hi = bands[label]
        assert lo <= value <= hi


def test_comfort_reaction_array_and_validation():
    out = comfort_reaction([[0.1, 0.7], [1.2, 3.0]])
    assert out.shape == (2, 2)
    assert out.tolist() == [[LABELS[0], LABELS[2]], [LABELS[3], LABELS[5]]]
    for bad in (-0.1, np.nan, [0.2, np.inf], "loud"):
        with pytest.raises(FreqscootError, match="^a_w = "):
            comfort_reaction(bad)


@given(st.floats(0, 10), st.floats(0, 10))
@settings(deadline=None)
def test_comfort_reaction_is_monotone(a, b):
    lo, hi = sorted((a, b))
    assert LABELS.index(comfort_reaction(lo)) <= LABELS.index(comfort_reaction(hi))


# --------------------------------------------------------------------------------------
# A(8) and the Directive 2002/44/EC assessment
# --------------------------------------------------------------------------------------

def test_daily_exposure_a8_values():
    assert daily_exposure_a8(0.8, 8.0) == pytest.approx(0.8)
    assert daily_exposure_a8(0.8, 2.0) == pytest.approx(0.4)
    assert daily_exposure_a8(1.0, 0.0) == 0.0
    assert isinstance(daily_exposure_a8(1.0, 1.0), float)
    np.testing.assert_allclose(daily_exposure_a8([0.5, 1.0], [[2.0], [8.0]]),
                               [[0.25, 0.5], [0.5, 1.0]])


@given(st.floats(0, 20), st.floats(0, 24), st.floats(0, 24))
@settings(deadline=None)
def test_daily_exposure_a8_monotone_in_time_and_linear_in_a_w(a_w, t1, t2):
    lo, hi = sorted((t1, t2))
    assert daily_exposure_a8(a_w, lo) <= daily_exposure_a8(a_w, hi)
    assert daily_exposure_a8(2 * a_w, hi) == pytest.approx(2 * daily_exposure_a8(a_w, hi))


@pytest.mark.parametrize("a_w, t, field", [(-1.0, 1.0, "a_w"), (np.nan, 1.0, "a_w"),
                                           (1.0, -0.5, "riding_time_h"),
                                           (1.0, 25.0, "riding_time_h"),
                                           (1.0, np.inf, "riding_time_h")])
def test_daily_exposure_a8_validation(a_w, t, field):
    with pytest.raises(FreqscootError) as e:
        daily_exposure_a8(a_w, t)
    assert e.value.field == field


@pytest.mark.parametrize("a8, kind, status", [
    (0.0, "whole_body", "below action value"), (0.5, "whole_body", "below action value"),
    (0.5001, "whole_body", "above action value"), (1.15, "whole_body", "above action value"),
    (1.16, "whole_body", "above limit value"), (2.5, "hand_arm", "below action value"),
    (3.0, "hand_arm", "above action value"), (5.0, "hand_arm", "above action value"),
    (5.1, "hand_arm", "above limit value"),
])
def test_exposure_assessment(a8, kind, status):
    r = exposure_assessment(a8, kind)
    assert isinstance(r, ExposureAssessment)
    assert r.status == status and r.value == a8 and r.kind == kind
    assert (r.action_value, r.limit_value) == {"whole_body": (0.5, 1.15),
                                               "hand_arm": (2.5, 5.0)}[kind]


def test_exposure_assessment_validation():
    with pytest.raises(FreqscootError) as e:
        exposure_assessment(1.0, "body")
    assert str(e.value) == "kind = 'body': must be one of 'whole_body', 'hand_arm'"
    with pytest.raises(FreqscootError, match="^a8 = "):
        exposure_assessment(-1.0, "hand_arm")
