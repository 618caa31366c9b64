"""ISO 8608 road: class values, synthesis (paper Eqs. 2-4), FFT == direct sum, estimation."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from freqscoot import FreqscootError
from freqscoot import road


def test_class_values_follow_iso_8608_table():
    assert road.class_gd_n0("A") == pytest.approx(16e-6)
    assert road.class_gd_n0("b") == pytest.approx(64e-6)
    assert road.class_gd_n0("H") == pytest.approx(16e-6 * 4 ** 7)
    for c in road.ROAD_CLASSES:
        assert road.classify(road.class_gd_n0(c)) == c


@pytest.mark.parametrize("bad", ["I", "", "AB", 3, None])
def test_unknown_class_is_a_clear_error(bad):
    with pytest.raises(FreqscootError, match="road_class"):
        road.class_gd_n0(bad)


def test_temporal_psd_is_spatial_psd_over_speed_with_cutoff():
    v, f = 6.0, np.array([1.0, 10.0, 59.0, 61.0])
    g = road.temporal_psd(f, v, 16e-6, 2.0, lambda_min_m=0.1)
    assert g[:3] == pytest.approx(road.displacement_psd(f[:3] / v, 16e-6) / v)
    assert g[3] == 0.0  # above v/λ_min = 60 Hz


def test_fft_profile_equals_direct_sum():
    kw = dict(waviness=2.0, lambda_min_m=0.1, lambda_max_m=20.0)
    x, y_fft = road.synthesize_profile(50.0, 0.01, 16e-6, rng=np.random.default_rng(4), method="fft", **kw)
    x2, y_dir = road.synthesize_profile(50.0, 0.01, 16e-6, rng=np.random.default_rng(4), method="direct", **kw)
    assert np.array_equal(x, x2)
    assert np.max(np.abs(y_fft - y_dir)) < 1e-12 * np.max(np.abs(y_dir)) + 1e-15


def test_profile_variance_equals_band_integral_of_gd():
    # Random-phase sums have exactly Σ S_d²/2 = Σ Δn·G_d(n) as mean square (Eq. 3).
    gd, l_min, l_max, L = 64e-6, 0.1, 10.0, 400.0
    x, y = road.synthesize_profile(L, 0.02, gd, lambda_min_m=l_min, lambda_max_m=l_max, rng=np.random.default_rng(0))
    n, dn = road.spatial_grid(l_min, l_max, L)
    assert np.mean(y ** 2) == pytest.approx(np.sum(dn * road.displacement_psd(n, gd)), rel=1e-9)
    # ... and that sum approximates the closed-form integral ∫ G_d n0² n⁻² dn for w = 2.
    exact = gd * road.N0 ** 2 * (l_max - l_min)
    assert np.mean(y ** 2) == pytest.approx(exact, rel=0.02)


@pytest.mark.parametrize("cls", ["A", "C", "E"])
def test_estimated_class_recovers_synthesis(cls):
    gd = road.class_gd_n0(cls)
    x, y = road.synthesize_profile(2000.0, 0.05, gd, lambda_min_m=0.1, lambda_max_m=100.0,
                                   rng=np.random.default_rng(11))
    est, est_cls = road.estimate_gd_n0(x, y)
    assert est_cls == cls
    assert est == pytest.approx(gd, rel=0.15)  # Welch log-mean over ≈ 100 bins


def test_band_validation():
    with pytest.raises(FreqscootError, match="lambda_min_m"):
        road.validate_band(5.0, 5.0)
    with pytest.raises(FreqscootError, match="lambda_min_m"):
        road.validate_band(-1.0, 5.0)
    with pytest.raises(FreqscootError, match="method"):
        road.synthesize_profile(10, 0.01, 1e-6, rng=np.random.default_rng(0), method="magic")


@settings(max_examples=25, deadline=None)
@given(w=st.floats(1.0, 3.5), k=st.integers(0, 7))
def test_psd_scales_with_class_and_has_reference_value(w, k):
    gd = road.class_gd_n0(road.ROAD_CLASSES[k])
    assert road.displacement_psd(road.N0, gd, w) == pytest.approx(gd)
    assert road.displacement_psd(2 * road.N0, gd, w) == pytest.approx(gd * 2.0 ** -w)


@settings(max_examples=60, deadline=None)
@given(w=st.floats(0.5, 4.0), k=st.floats(0.0, 7.0), n_lo=st.floats(0.2, 5.0), span=st.floats(1.5, 50.0))
def test_class_level_is_the_w2_line_through_the_fit_at_the_band_centre(w, k, n_lo, span):
    """ISO 8608 Annex C reads the class on w = 2: the level of the w = 2 line that meets the fitted
    line at the band's geometric centre, and the fit's own G_d(n0) where w = 2."""
    gd = road.GD_N0_CLASS_A * 4.0 ** k
    n_c = n_lo * np.sqrt(span)
    level = road.class_level(gd, w, (n_lo, n_lo * span))
    assert road.displacement_psd(n_c, level, 2.0) == pytest.approx(road.displacement_psd(n_c, gd, w), rel=1e-9)
    assert road.class_level(gd, 2.0, (n_lo, n_lo * span)) == pytest.approx(gd, rel=1e-12)


def test_a_steeper_fit_over_a_band_keeps_the_roads_class():
    """A class-B road seen over 1.5-9 cycles/m (10-60 Hz at 23 km/h) and fitted there by a w = 3 line
    through its band centre: extrapolated to n0 the fit reads class E (37x the level), its w = 2 level B."""
    gd_b, band = road.class_gd_n0("B"), (1.5, 9.0)
    n_c = np.sqrt(band[0] * band[1])
    gd_fit = road.displacement_psd(n_c, gd_b, 2.0) * (n_c / road.N0) ** 3.0   # w = 3 through the same point
    assert road.classify(gd_fit) == "E"
    assert road.classify(road.class_level(gd_fit, 3.0, band)) == "B"


def test_class_level_band_must_be_positive():
    with pytest.raises(FreqscootError, match="n_band"):
        road.class_level(1e-5, 2.5, (0.0, 3.0))


def test_below_classes_note_only_two_class_steps_below_class_a():
    from freqscoot.road import BELOW_CLASSES_STEPS, GD_N0_CLASS_A, below_classes_note

    edge = GD_N0_CLASS_A / 4.0 ** BELOW_CLASSES_STEPS          # 1e-6 m³
    assert below_classes_note(edge * 1.01) is None and below_classes_note(GD_N0_CLASS_A) is None
    assert below_classes_note(1e-3) is None                   # a rough road: a class, no note
    note = below_classes_note(edge / 4.0)
    assert note.startswith("the road level 2.5e-07 m³ lies 3.0 class steps")
    with pytest.raises(FreqscootError, match="gd_n0"):
        below_classes_note(0.0)
