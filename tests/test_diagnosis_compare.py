"""Road-level fit and error figure of the comparison."""

import numpy as np
import pytest

from freqscoot.diagnosis import compare, error_db
from freqscoot.diagnosis.generator import hidden_effect_run


def test_road_class_recovered_and_small_error():
    sr = hidden_effect_run(0, None, duration_s=30.0)
    c = compare(sr.run, sr.config)
    # The generator's class is drawn from A/B; the fitted level lies within a class band.
    assert c.road["class"] in "AB" and c.road["waviness"] == 2.0
    assert c.overall_db < 1.0 and set(c.error_db) == set(sr.run.channels)


def test_error_db_is_clipped_and_log_weighted():
    f = np.linspace(1, 100, 400)
    S = np.ones_like(f)
    assert error_db(f, S, S) == 0.0
    assert error_db(f, S, np.zeros_like(f)) == pytest.approx(30.0)
    assert error_db(f, S, 10 * S) == pytest.approx(10.0)
    half = np.where(f < 10, 10.0, 1.0)        # 10 dB below 10 Hz = half the log band
    assert error_db(f, S, half) == pytest.approx(5.0, abs=0.2)


@pytest.mark.parametrize("scale", [1.0, 1.7])
def test_diagnosis_model_carries_the_contact_patch_like_psd(scale):
    """Under ``short_wavelength = "enveloping"`` the diagnosis's road-driven model is
    freqscoot.psd's: each tire's own contact-patch filter, side lobes included (a batch
    member with another ``enveloping_scale`` equals the configuration with that scale)."""
    import freqscoot as fs
    from freqscoot.config import load_config
    from freqscoot.diagnosis.expected import ModelState
    from freqscoot.diagnosis.road_level import Context
    from freqscoot.diagnosis.spectra import measured_spectra

    cfg = load_config("design-suspension-isolation").replace(speed_kmh=8.0)
    ch = {c: np.random.default_rng(0).normal(size=30000) for c in ("front_hub", "rear_hub", "deck", "handlebar")}
    ctx = Context(measured_spectra(ch, 1000.0))
    st = ModelState(cfg, 0.0, float(cfg["road_waviness"]), float(cfg["lambda_min_m"]))
    M = ctx.unit_batch(st, {"enveloping_scale": np.array([1.0, scale])})[1]     # (nch, n_fine), unit G_d(n0)
    ref = fs.psd(cfg.replace(enveloping_scale=scale), ctx.f_fine)
    gd = float(fs.road.class_gd_n0(cfg["road_class"]))
    inside = (ctx.f_fine > 1.0) & (ctx.f_fine < 0.9 * float(cfg["speed_kmh"]) / 3.6 / float(cfg["lambda_min_m"]))
    for i, c in enumerate(ctx.channels):
        np.testing.assert_allclose(gd * M[i, inside], ref.psd[c][inside], rtol=1e-6)
    # The side lobes are in band at 8 km/h: the filter has zeros between 1 and 100 Hz.
    from freqscoot.enveloping import patch_gain
    assert np.any(np.diff(np.sign(patch_gain(ctx.f_fine / (8.0 / 3.6), 0.07 * scale))) != 0)
