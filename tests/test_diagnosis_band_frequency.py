"""A calibration finding gives a frequency only where the analysed band holds its mode.

A calibration is tied to its element's mode (the rear tire to the rear wheel-hop) wherever that
mode lies; a 99 Hz phone's band ends at 39.6 Hz, below the rear wheel-hop. There the data move the
parameter through the modes they hold, and the mode's frequency is the calibrated model's
inference, not a peak in the spectrum: the finding has no ``frequency_hz``, its statement says
where the mode is, and ``evidence.fitted_mode_hz`` keeps the model's value.
"""

import pytest

from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.generator import hidden_effect_run


@pytest.fixture(scope="module")
def rear_stiffness_run():
    # Own-model seed 1: the rear tire 0.40 × as stiff, its wheel-hop at 44.05 Hz.
    sr = hidden_effect_run(1, ("stiffness_mismatch",))
    (truth,) = sr.truth
    assert truth["wheel"] == "rear" and 40.0 < truth["frequency_hz"] < 50.0
    return sr


def _calibration(res):
    (f,) = [f for f in res["findings"] if f["cause"] == "stiffness_mismatch"]
    return f


def test_a_mode_above_the_band_gives_no_frequency(rear_stiffness_run):
    sr = rear_stiffness_run
    f = _calibration(diagnose(sr.run, sr.config, band=(1.0, 30.0), intervals=False).to_dict())
    ev = f["evidence"]
    assert ev["parameter"] == "tires.stiffness_scale_rear"
    assert f["frequency_hz"] is None and ev["mode_in_band"] is False
    assert "outside the analysed band 1-30 Hz" in ev["statement"]
    # The model's inference is kept, and on the model's own data it is right.
    assert ev["fitted_mode_hz"] == pytest.approx(sr.truth[0]["frequency_hz"], rel=0.01)


def test_the_same_mode_inside_the_band_is_reported_at_its_frequency(rear_stiffness_run):
    sr = rear_stiffness_run
    f = _calibration(diagnose(sr.run, sr.config, intervals=False).to_dict())
    assert f["evidence"]["mode_in_band"] is True and "outside the analysed band" not in f["evidence"]["statement"]
    assert f["frequency_hz"] == pytest.approx(sr.truth[0]["frequency_hz"], rel=0.01)
