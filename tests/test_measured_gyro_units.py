"""The gyroscope's unit checked against its accelerometer (:func:`freqscoot.measured.gyro.gyro_scale`).

On one sensor the gravity direction ĝ seen by the accelerometer turns at the gyroscope's rate,
``dĝ/dt = −ω×ĝ``; the reader fits the scale ``s`` between the two and writes a ``gyro_units`` note
when all of ``s ± 3 se`` lies past the geometric midpoint between 1 and 57.3^±1 (deg/s read as
rad/s gives s = 1/57.3, rad/s read as deg/s 57.3). Fixtures: :func:`ride_fixtures.turning_imu`, a
sensor whose attitude is the exact integral of its body rates, with road content and sensor noise.
"""

from __future__ import annotations

import numpy as np
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from freqscoot.measured import read_run
from freqscoot.measured.gyro import DEG_PER_RAD, gyro_scale, unit_verdict

try:
    import ride_fixtures as rf
except ImportError:  # pragma: no cover
    from tests import ride_fixtures as rf

FS = 200.0


def _write(tmp_path, acc, gyro, *, units=None, header_unit=None, name="r"):
    """A run file with the accelerometer and the gyroscope in one table (time, ax.., wx..) and its sidecar."""
    t = np.arange(acc.shape[1]) / FS
    wn = [f"w{a}" + (f" [{header_unit}]" if header_unit else "") for a in "xyz"]
    path = tmp_path / f"{name}.csv"
    np.savetxt(path, np.column_stack([t, *acc, *gyro]), delimiter=",", comments="", fmt="%.9g",
               header=",".join(["time_s", "ax", "ay", "az", *wn]))
    table = {f"w{a}": "handlebar" for a in "xyz"}
    if units is not None:
        table["units"] = units
    meta = {**rf.OP, "speed_kmh": 20.0, "channels": {"ax": "handlebar", "ay": "handlebar", "az": "handlebar"},
            "gyro": table}
    (tmp_path / f"{name}.toml").write_text(tomli_w.dumps(meta))
    return path


def _unit_notes(run):
    return [n for n in run.notes if n.kind == "gyro_units"]


@pytest.fixture(scope="module")
def turning():
    """60 s of a handlebar sensor turning 4° (per axis) at 0.3 and 0.7 Hz, rates in rad/s."""
    _, acc, gyro = rf.turning_imu(np.random.default_rng(11))
    return acc, gyro


def test_the_scale_of_a_turning_sensor_is_one(turning):
    acc, gyro = turning
    fit = gyro_scale(acc, gyro, [(0, acc.shape[1])], FS)
    # No lever arm and no lean in the fixture: s = 1 up to the road content's scatter. Measured
    # 1.01 ± 0.013; 0.05 is ~4 standard errors, a twentieth of the smallest deviation that matters
    # here (s = 1/57.3 or 57.3).
    assert fit.scale == pytest.approx(1.0, abs=0.05)
    assert 0 < fit.se < 0.05
    # The fit is linear in the rates: a unit factor shows as its inverse in s, exactly.
    scaled = gyro_scale(acc, gyro * DEG_PER_RAD, [(0, acc.shape[1])], FS)
    assert scaled.scale == pytest.approx(fit.scale / DEG_PER_RAD, rel=1e-9)
    assert scaled.se == pytest.approx(fit.se / DEG_PER_RAD, rel=1e-9)


@pytest.mark.parametrize("data, units, header", [
    ("rad/s", None, None),          # the default, right
    ("rad/s", "rad/s", None),
    ("deg/s", "deg/s", None),
    ("deg/s", None, "deg/s"),       # said by the header
])
def test_a_right_unit_gets_no_note(tmp_path, turning, data, units, header):
    acc, gyro = turning
    run = read_run(_write(tmp_path, acc, gyro * (DEG_PER_RAD if data == "deg/s" else 1.0), units=units,
                          header_unit=header))
    assert _unit_notes(run) == []
    assert np.std(run.axes["handlebar_gyro_x"]) == pytest.approx(np.std(gyro[0]), rel=0.5)   # read as rad/s


@pytest.mark.parametrize("data, units, header, says", [
    ("deg/s", None, None, 'set units = "deg/s" in [gyro] (rad/s is the default)'),
    ("deg/s", "rad/s", None, "set units = \"deg/s\" in [gyro] (it says 'rad/s')"),
    ("deg/s", None, "rad/s", "the column headers say rad/s: correct them to [deg/s]"),
    ("rad/s", "deg/s", None, "set units = \"rad/s\" in [gyro] (it says 'deg/s')"),
    ("rad/s", "dps", None, "set units = \"rad/s\" in [gyro] (it says 'dps')"),
])
def test_a_wrong_unit_is_named(tmp_path, turning, data, units, header, says):
    acc, gyro = turning
    run = read_run(_write(tmp_path, acc, gyro * (DEG_PER_RAD if data == "deg/s" else 1.0), units=units,
                          header_unit=header))
    (n,) = _unit_notes(run)
    assert says in n and "\n" not in n
    assert n.numbers["looks_like"] == data
    # The rates over the turning: 57.3 for deg/s read as rad/s, 1/57.3 the other way (to the fit's scatter).
    expected = DEG_PER_RAD if data == "deg/s" else 1 / DEG_PER_RAD
    assert n.numbers["rates_over_turning"] == pytest.approx(expected, rel=0.05)
    assert n.numbers["scale_se"] < 0.05 * n.numbers["scale"]


@pytest.mark.parametrize("factor", [DEG_PER_RAD, 1 / DEG_PER_RAD], ids=["deg-read-as-rad", "rad-read-as-deg"])
def test_a_sensor_that_does_not_turn_cannot_tell(tmp_path, factor):
    # Gyro noise and bias only, the accelerometer's gravity fixed: s = 0 ± se, no rotation to tell
    # the unit by; no note, whatever the unit.
    _, acc, gyro = rf.turning_imu(np.random.default_rng(12), amp_deg=0.0)
    fit = gyro_scale(acc, gyro * factor, [(0, acc.shape[1])], FS)
    assert abs(fit.scale) < 4 * fit.se
    run = read_run(_write(tmp_path, acc, gyro * factor))
    assert _unit_notes(run) == []


def test_rates_unrelated_to_the_accelerometer_get_no_note(tmp_path):
    # A static sensor whose "gyro" is low-pass noise of 0.1-0.3 rad/s (as the pavement fixture's):
    # large rates, no turning of ĝ: s ≈ 0, which says nothing about the unit.
    rng = np.random.default_rng(13)
    _, acc, _ = rf.turning_imu(rng, amp_deg=0.0)
    n = acc.shape[1]
    gyro = np.vstack([rf.lowpass_noise(n, FS, r, 3.0, rng) for r in (0.2, 0.1, 0.3)]) * DEG_PER_RAD
    run = read_run(_write(tmp_path, acc, gyro))
    assert _unit_notes(run) == []


def test_segments_are_fitted_apart(tmp_path, turning):
    # A gap (NaN on all axes for 1 s) cuts the run in two; each segment has its own mean and edges.
    acc, gyro = turning
    acc = acc.copy()
    acc[:, 6000:6200] = np.nan
    run = read_run(_write(tmp_path, acc, gyro * DEG_PER_RAD))
    (n,) = _unit_notes(run)
    assert n.numbers["rates_over_turning"] == pytest.approx(DEG_PER_RAD, rel=0.05)


@settings(max_examples=12, deadline=None)
@given(amp_deg=st.floats(1.0, 8.0), freq_hz=st.floats(0.2, 1.0), seed=st.integers(0, 2**16))
def test_property_the_unit_is_told_for_any_steering(amp_deg, freq_hz, seed):
    # One sinusoid per axis, 1-8° at 0.2-1 Hz, 30 s at 100 Hz: right units never get a verdict, the
    # wrong ones always, and the standard error covers the scale's scatter.
    fs = 100.0
    _, acc, gyro = rf.turning_imu(np.random.default_rng(seed), duration_s=30.0, fs=fs, amp_deg=amp_deg,
                                  freqs_hz=(freq_hz,))
    seg = [(0, acc.shape[1])]
    fit = gyro_scale(acc, gyro, seg, fs)
    assert abs(fit.scale - 1.0) < 4 * fit.se
    assert unit_verdict(fit) is None
    assert unit_verdict(gyro_scale(acc, gyro * DEG_PER_RAD, seg, fs)) == "deg/s"
    assert unit_verdict(gyro_scale(acc, gyro / DEG_PER_RAD, seg, fs)) == "rad/s"
