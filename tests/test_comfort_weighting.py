"""Frequency weightings Wk, Wd (ISO 2631-1) and Wh (ISO 5349-1) against tabulated values.

Tolerance for the tables
------------------------
The tables print each factor to 3 significant digits, d.dd × 10^k. Rounding then leaves
an absolute error of at most 0.5 × 10^(k-2), which relative to the value is at most
0.5 % (reached for a leading digit 1, e.g. 0.100–0.199). ``RTOL_TABLE = 0.5 %`` is that
bound (0.043 dB): the tables cannot resolve anything finer, and it is well inside the
0.1 dB-class tolerances one might otherwise pick. Each entry must in addition lie within
one unit of its last printed digit (half a unit of rounding plus half a unit of slack for
the standard's own arithmetic), which is the tighter check for entries starting 5–9.
Observed: every entry within 0.7 of a last-digit unit (max |Δ| 0.39 %, 0.034 dB).

Frequencies: ISO 2631-1 Table 3 values are consistent with evaluation at the *nominal*
one-third-octave frequencies (0.5, 0.63, ..., 80 Hz); ISO 5349-1 Table A.2 with the
*exact* centres 10^(x/10) Hz (band number x). Evaluating at the other convention moves
the steep-slope entries by up to 1.5 %, beyond the rounding bound, so each table is
checked at the frequencies it was computed at.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

import freqscoot.comfort as comfort
from freqscoot.comfort import WEIGHTING_PARAMETERS, weighting, weighting_filter, weighting_tf
from freqscoot.errors import FreqscootError

RTOL_TABLE = 0.005
NAMES = ("Wk", "Wd", "Wh")

# ISO 2631-1:1997 Table 3, weighting factors (×1000 in the standard), one-third-octave
# bands 0.5–80 Hz at nominal frequencies. Transcribed as reproduced in several
# independent public sources; the printed standard itself was not available.
NOMINAL_05_80 = np.array([0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3,
                          8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0])
ISO2631_TABLE3_WK = np.array([0.418, 0.459, 0.477, 0.482, 0.484, 0.494, 0.531, 0.631,
                              0.804, 0.967, 1.039, 1.054, 1.036, 0.988, 0.902, 0.768,
                              0.636, 0.513, 0.405, 0.314, 0.246, 0.186, 0.132])
# Wd at 10 Hz is left out (NaN): the commonly reproduced Table 3 entry, 0.212, is 5 %
# off the Annex A definition (0.2017) while every other entry agrees to < 0.1 %, and
# another reproduction gives 0.201; it looks like a transcription/print error. 10 Hz is
# checked against the exact-centre tabulation below (10 Hz is nominal = exact).
ISO2631_TABLE3_WD = np.array([0.853, 0.944, 0.992, 1.011, 1.008, 0.968, 0.890, 0.776,
                              0.642, 0.512, 0.409, 0.323, 0.253, np.nan, 0.161, 0.125,
                              0.100, 0.0800, 0.0632, 0.0494, 0.0388, 0.0295, 0.0211])

# Exact-centre tabulation (f = 10^(x/10) Hz, x = -10 ... 26, i.e. 0.1–400 Hz) as
# published for VDI 2057-1:2002 and reproduced in public code; not checked against the
# printed guideline. It covers the band-limited tails (0.1–0.4 Hz, 100–400 Hz) too.
EXACT_X_2631 = np.arange(-10, 27)
EXACT_WK = np.array([0.0312, 0.0493, 0.0776, 0.121, 0.183, 0.264, 0.350, 0.419, 0.459,
                     0.477, 0.482, 0.485, 0.493, 0.531, 0.633, 0.807, 0.965, 1.039, 1.054,
                     1.037, 0.988, 0.899, 0.774, 0.637, 0.510, 0.403, 0.316, 0.245, 0.186,
                     0.134, 0.0887, 0.0531, 0.0292, 0.0153, 0.00779, 0.00393, 0.00198])
EXACT_WD = np.array([0.0624, 0.0987, 0.155, 0.242, 0.368, 0.533, 0.710, 0.854, 0.944,
                     0.991, 1.011, 1.007, 0.971, 0.891, 0.773, 0.640, 0.514, 0.408, 0.323,
                     0.255, 0.202, 0.160, 0.127, 0.100, 0.0796, 0.0630, 0.0496, 0.0387,
                     0.0295, 0.0213, 0.0141, 0.00848, 0.00467, 0.00244, 0.00125, 0.000629,
                     0.000316])

# ISO 5349-1:2001 Table A.2, Wh, bands x = 8 ... 31 (6.3–1250 Hz; the 8–1000 Hz octave
# range plus its outer third-octaves) at exact centres 10^(x/10) Hz.
EXACT_X_5349 = np.arange(8, 32)
ISO5349_TABLEA2_WH = np.array([0.727, 0.873, 0.951, 0.958, 0.896, 0.782, 0.647, 0.519,
                               0.411, 0.324, 0.256, 0.202, 0.160, 0.127, 0.101, 0.0799,
                               0.0634, 0.0503, 0.0398, 0.0314, 0.0245, 0.0186, 0.0135,
                               0.00894])


def _assert_table(name, f, table):
    keep = np.isfinite(table)
    got = np.abs(weighting(name, f[keep]))
    rel = got / table[keep] - 1.0
    worst = int(np.argmax(np.abs(rel)))
    assert np.all(np.abs(rel) <= RTOL_TABLE), (
        f"{name}: {100 * rel[worst]:+.3f} % at {f[keep][worst]:.4g} Hz "
        f"(got {got[worst]:.5g}, table {table[keep][worst]:.5g})")
    last_digit = 10.0 ** (np.floor(np.log10(table[keep])) - 2)
    units = np.abs(got - table[keep]) / last_digit
    assert np.all(units <= 1.0), f"{name}: {units.max():.2f} last-digit units off"


def test_wk_iso2631_table3():
    _assert_table("Wk", NOMINAL_05_80, ISO2631_TABLE3_WK)


def test_wd_iso2631_table3():
    _assert_table("Wd", NOMINAL_05_80, ISO2631_TABLE3_WD)


@pytest.mark.parametrize("name, table", [("Wk", EXACT_WK), ("Wd", EXACT_WD)])
def test_wk_wd_exact_centre_tabulation_0p1_to_400hz(name, table):
    _assert_table(name, 10.0 ** (EXACT_X_2631 / 10.0), table)


def test_wh_iso5349_table_a2():
    _assert_table("Wh", 10.0 ** (EXACT_X_5349 / 10.0), ISO5349_TABLEA2_WH)


@pytest.mark.parametrize("name, omega, value", [("Wd", 100.0, 0.1261), ("Wh", 500.0, 0.2020)])
def test_reference_frequency_values_to_four_digits(name, omega, value):
    # Values at the ISO 8041 reference frequencies (100 rad/s whole-body, 500 rad/s
    # hand-arm) as listed by an instrument vendor, 4 significant digits: half a unit
    # of the last digit is the bound.
    assert abs(abs(weighting(name, omega / (2 * math.pi))) - value) <= 0.5e-4


def test_wh_parameters_round_to_iso5349_table_a1():
    # ISO 5349-1 prints f1..f4 to 5 significant figures and Q1 to 2 decimals.
    p = WEIGHTING_PARAMETERS["Wh"]
    assert [float(f"{v:.5g}") for v in (p.f1, p.f2, p.f3, p.f4)] == [6.3096, 1258.9, 15.915, 15.915]
    assert round(p.q1, 2) == 0.71 and p.q4 == 0.64
    assert 6.310 == pytest.approx(p.f1, rel=1e-4)


@pytest.mark.parametrize("name", NAMES)
def test_vanishes_outside_band_with_filter_slopes(name):
    # Two-pole high-pass: |W| ∝ f² below f1. Above f2 the low-pass (-2) and the a-v
    # transition (-1, its zero at f3 cancels one of its two poles) give |W| ∝ f⁻³;
    # the upward step tends to a constant.
    p = WEIGHTING_PARAMETERS[name]
    assert weighting(name, 0.0) == 0
    lo = np.abs(weighting(name, [p.f1 * 1e-4, p.f1 * 2e-4]))
    hi = np.abs(weighting(name, [p.f2 * 1e3, p.f2 * 2e3]))
    assert lo[0] < 1e-7 and hi[0] < 1e-8
    assert lo[1] / lo[0] == pytest.approx(4.0, rel=1e-3)
    assert hi[0] / hi[1] == pytest.approx(8.0, rel=1e-3)


@pytest.mark.parametrize("name", NAMES)
def test_transfer_function_matches_weighting(name):
    f = np.geomspace(1e-3, 1e5, 400)
    tf = weighting_tf(name)
    np.testing.assert_allclose(tf(2j * np.pi * f), weighting(name, f), rtol=1e-9, atol=0)
    assert tf.ninputs == 1 and tf.noutputs == 1


def test_shape_is_preserved_and_scalar_works():
    f = np.array([[1.0, 2.0, 4.0], [8.0, 16.0, 0.0]])
    w = weighting("Wk", f)
    assert w.shape == f.shape and np.iscomplexobj(w)
    assert np.asarray(weighting("Wk", 4.0)).shape == ()
    np.testing.assert_array_equal(weighting("Wk", f.tolist()), w)


@pytest.mark.parametrize("bad", ["wk", "Wb", "", None, 3, ("Wk",)])
def test_unknown_name_error(bad):
    with pytest.raises(FreqscootError) as e:
        weighting(bad, 1.0)
    assert e.value.field == "name" and e.value.value == bad
    assert str(e.value) == f"name = {bad!r}: must be one of 'Wk', 'Wd', 'Wh'"
    with pytest.raises(FreqscootError, match="^name = "):
        weighting_tf(bad)


@pytest.mark.parametrize("bad", [-1.0, [1.0, -0.1], np.nan, [2.0, np.inf], "abc"])
def test_bad_frequency_error(bad):
    with pytest.raises(FreqscootError) as e:
        weighting("Wd", bad)
    assert e.value.field == "f" and "\n" not in str(e.value)


@given(st.lists(st.floats(min_value=0.0, max_value=1e6, allow_nan=False), min_size=1, max_size=20),
       st.sampled_from(NAMES))
@settings(max_examples=60, deadline=None)
def test_weighting_finite_and_bounded(freqs, name):
    # Peak gains: Wk ≈ 1.05 (6 Hz), Wd ≈ 1.01 (1 Hz), Wh ≈ 0.96 (12 Hz).
    w = np.abs(weighting(name, freqs))
    assert np.all(np.isfinite(w)) and np.all(w >= 0) and np.all(w < 1.07)


# Accuracy of the bilinear (per-stage prewarped) digital filters, as documented in
# weighting_filter: max in-band magnitude error ≈ 2.2 (f_top/fs)².
@pytest.mark.parametrize("name, fs, band, bound", [
    ("Wk", 1000.0, (0.5, 80.0), 0.015), ("Wk", 2000.0, (0.5, 80.0), 0.004),
    ("Wd", 2000.0, (0.5, 80.0), 0.004), ("Wk", 5000.0, (0.5, 80.0), 0.0007),
    ("Wh", 10000.0, (8.0, 1000.0), 0.025), ("Wh", 20000.0, (8.0, 1000.0), 0.006),
])
def test_digital_filter_matches_analog_in_band(name, fs, band, bound):
    f = np.geomspace(*band, 300)
    _, h = signal.sosfreqz(weighting_filter(name, fs), worN=f, fs=fs)
    err = np.abs(h) / np.abs(weighting(name, f)) - 1.0
    assert np.max(np.abs(err)) < bound
    # Prewarping makes the band-limiting corners exact (the other stages add their
    # own small error there, hence not bit-exact).
    p = WEIGHTING_PARAMETERS[name]
    _, h1 = signal.sosfreqz(weighting_filter(name, fs), worN=[p.f1], fs=fs)
    assert abs(h1[0]) == pytest.approx(abs(weighting(name, p.f1)), rel=1e-4)


@pytest.mark.parametrize("name, fs", [("Wk", 200.0), ("Wd", 150.0), ("Wh", 2500.0)])
def test_digital_filter_rejects_too_low_sampling_rate(name, fs):
    with pytest.raises(FreqscootError, match=r"^fs = .*must be > 2·f2"):
        weighting_filter(name, fs)


def test_filter_rate_limit_and_settling_time_constant():
    # 2·f2 from the parameter table; the slowest pole is the 2-pole Butterworth high-pass
    # at f1, real part −ω1/√2 (Q1 = 1/√2).
    assert comfort.min_filter_rate_hz("Wk") == comfort.min_filter_rate_hz("Wd") == 200.0
    assert comfort.min_filter_rate_hz("Wh") == pytest.approx(2 * 10 ** 3.1)
    for name in ("Wk", "Wd", "Wh"):
        f1 = WEIGHTING_PARAMETERS[name].f1
        assert comfort.settling_time_constant_s(name) == pytest.approx(math.sqrt(2) / (2 * math.pi * f1), rel=1e-9)
    with pytest.raises(FreqscootError, match="^name = "):
        comfort.min_filter_rate_hz("Wz")


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, "fast"])
def test_digital_filter_rejects_bad_fs(bad):
    with pytest.raises(FreqscootError) as e:
        weighting_filter("Wk", bad)
    assert e.value.field == "fs"


def test_public_names_exported():
    for name in ("weighting", "weighting_tf", "weighting_filter", "min_filter_rate_hz",
                 "settling_time_constant_s", "weighted_rms",
                 "weight_signal", "vdv", "crest_factor", "comfort_reaction",
                 "daily_exposure_a8", "exposure_assessment"):
        assert callable(getattr(comfort, name)) and name in comfort.__all__


@pytest.mark.parametrize("call", [
    lambda: weighting(np.zeros((3, 3)), 1.0),
    lambda: weighting("Wk", [["a", "b"], ["c", "d"]]),
    lambda: weighting("W" * 200, 1.0),
    lambda: comfort.weighted_rms([1.0, 2.0], [[object()] * 2], "Wk"),
    lambda: comfort.exposure_assessment(1.0, "x" * 100),
    lambda: comfort.comfort_reaction(["loud"] * 50),
])
def test_error_messages_stay_on_one_short_line(call):
    with pytest.raises(FreqscootError) as e:
        call()
    assert "\n" not in str(e.value) and len(str(e.value)) < 160
