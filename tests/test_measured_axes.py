"""The run's other axes (``MeasuredRun.axes``): horizontal components and gyroscope rates in the
levelled frame, on the same samples and segments as the vertical (issue #8 item 7, issue #9).

Fixtures are written by tests/ride_fixtures.py (the public pavement set's layout, built from the
time-domain reference); the truth is the world-frame signal the fixture rotated into the sensor.
"""

from __future__ import annotations

import numpy as np
import pytest
import tomli_w
from scipy.interpolate import CubicSpline

from freqscoot.errors import FreqscootError
from freqscoot.measured import read_run

try:
    import ride_fixtures as rf
except ImportError:  # pragma: no cover
    from tests import ride_fixtures as rf


def _rel_rms(got, want):
    got, want = got - np.mean(got), want - np.mean(want)
    return float(np.sqrt(np.mean((got - want) ** 2)) / np.sqrt(np.mean(want ** 2)))


@pytest.fixture(scope="module", params=[(15, 3), (5, 75)], ids=["z-up", "x-up"])
def session(request, tmp_path_factory):
    d = tmp_path_factory.mktemp("pavement")
    paths, truth, R = rf.pavement_session(d, tilt=request.param)
    run = read_run(paths["acc"], paths["meta"], speed=paths["gnss"])
    return run, paths, truth, R


def _world_at(run, truth):
    """Truth (world frame) at the run's output instants: time_s + the first sample's own time."""
    t = truth["t"]
    t_run = run.time_s + t[0]
    return CubicSpline(t, truth["world"], axis=1)(t_run), truth["omega_at"](t_run)


def test_horizontal_components_are_the_world_horizontals_in_the_levelled_frame(session):
    run, _, truth, R = session
    world, _ = _world_at(run, truth)
    # The reader's ĝ is the direction of the record's mean specific force, not exact world up:
    # over 55 s the longitudinal/lateral means are ~0.01 m/s² (1 mrad), which alone leaks 1.6 %
    # of the 5 m/s² rms vertical into a 0.3 m/s² horizontal. The expected frame uses the same
    # definition (the mean of the truth over the samples read), so the check is exact.
    B = rf.level_basis(R, up=world.mean(axis=1))          # rows ê_x, ê_y, ê_z in world axes
    expected = B @ world
    assert set(run.axes) == {"handlebar_x", "handlebar_y", "handlebar_gyro_x", "handlebar_gyro_y", "handlebar_gyro_z"}
    # Sample-by-sample agreement. Error budget: the mean taken over the resampled rather than the
    # read instants (< 1e-4 rad), 4-decimal printing (3e-5 m/s² against 0.3-0.5 m/s² rms) and the cubic resampling of a 0.15 %-jitter
    # clock (< 1e-3 below 15 Hz): 1 % is a tenth of the smallest error a wrong frame would make
    # (a frame rotated by 6° about the vertical mixes 10 % of the other component in).
    assert _rel_rms(run.axes["handlebar_x"], expected[0]) < 0.01
    assert _rel_rms(run.axes["handlebar_y"], expected[1]) < 0.01
    assert _rel_rms(run.channels["handlebar"], expected[2]) < 0.01
    for k in ("handlebar_x", "handlebar_y"):
        assert abs(float(np.mean(run.axes[k]))) < 1e-9


def test_gyro_rates_are_rotated_into_the_levelled_frame(session):
    run, _, truth, R = session
    world, omega = _world_at(run, truth)
    expected = rf.level_basis(R, up=world.mean(axis=1)) @ omega
    # Linear interpolation of a < 3 Hz rate between 198 Hz samples: error < (π·3/198)²/2 = 0.1 %;
    # 4 decimals of 0.1-0.3 rad/s: < 0.05 %. A sign or axis mix-up gives errors of order 100 %.
    for i, a in enumerate("xyz"):
        assert _rel_rms(run.axes[f"handlebar_gyro_{a}"], expected[i]) < 0.01, a


def test_axes_share_the_channels_samples_and_segments(session):
    run, *_ = session
    for x in run.axes.values():
        assert x.shape == run.channels["handlebar"].shape
        assert not x.flags.writeable
        assert np.all(np.isfinite(x))
    assert any(n.kind == "resampled" and "gyroscope" in n for n in run.notes)
    assert any(n.kind == "speed" for n in run.notes)


def test_nan_burst_and_short_segment_drop_cut_the_axes_too(tmp_path):
    paths, truth, R = rf.pavement_session(tmp_path, seed=4)
    text = paths["acc"].read_text().splitlines()
    # A dropped packet 8 s in (NaN on all axes of 3 samples), and 0.5 s of gyro missing 40 s in;
    # the GNSS trace starts the run at 4 s: segments of 4, 32 and 20 s.
    i = 3 + int(8 * 197.8)
    for j in range(i, i + 3):
        k = text[j].split(";")[0]
        text[j] = f"{k};NaN;NaN;NaN;"
    paths["acc"].write_text("\n".join(text) + "\n")
    g = paths["gyro"].read_text().splitlines()
    a = 3 + int(40 * 197.8)
    paths["gyro"].write_text("\n".join(g[:a] + g[a + 99:]) + "\n")
    run = read_run(paths["acc"], paths["meta"], speed=paths["gnss"], resolution_hz=0.5)
    assert len(run.segment_ranges) == 3
    for x in run.axes.values():
        assert x.shape == run.channels["handlebar"].shape and np.all(np.isfinite(x))
    # A Welch window at 0.5 Hz is 2.6 s at 198 Hz: nothing is dropped; at 0.1 Hz it is 10.4 s:
    # the first segment goes, from the channels and the axes alike.
    short = read_run(paths["acc"], paths["meta"], speed=paths["gnss"], resolution_hz=0.1)
    assert len(short.segment_ranges) == 2
    # The mean speed the model runs at is that of the samples kept, and a note says so.
    kept = [n for n in short.notes if n.startswith("speed of the samples kept")]
    assert len(kept) == 1 and kept[0].numbers["mean_kmh"] == pytest.approx(short.speed_kmh)
    for x in short.axes.values():
        assert x.shape == short.channels["handlebar"].shape


def test_deg_per_s_header_is_converted(tmp_path):
    paths, truth, R = rf.pavement_session(tmp_path, gyro_units="deg/s", duration_s=20.0)
    run = read_run(paths["acc"], paths["meta"], speed=paths["gnss"])
    world, omega = _world_at(run, truth)
    expected = rf.level_basis(R, up=world.mean(axis=1)) @ omega
    assert _rel_rms(run.axes["handlebar_gyro_z"], expected[2]) < 0.01


def test_gyro_in_the_run_file_and_units_from_the_sidecar(tmp_path):
    t = np.arange(4000) / 200.0
    rng = np.random.default_rng(1)
    acc = np.vstack([0.3 * rng.standard_normal(t.size), 0.3 * rng.standard_normal(t.size),
                     rf.G + rng.standard_normal(t.size)])
    w = 10.0 * rng.standard_normal((3, t.size))                    # deg/s
    np.savetxt(tmp_path / "r.csv", np.column_stack([t, *acc, *w]), delimiter=",", comments="",
               header="time_s,ax,ay,az,wx,wy,wz")
    meta = {**rf.OP, "speed_kmh": 20.0, "channels": {"ax": "deck", "ay": "deck", "az": "deck"},
            "gyro": {"units": "deg/s", "wx": "deck", "wy": "deck", "wz": "deck"}}
    (tmp_path / "r.toml").write_text(tomli_w.dumps(meta))
    run = read_run(tmp_path / "r.csv")
    assert set(run.axes) == {"deck_x", "deck_y", "deck_gyro_x", "deck_gyro_y", "deck_gyro_z"}
    # Sensor axes nearly level (gravity on z): the frame is the identity to within the tilt of the
    # estimated mean (|mean lateral| ~ 0.3/√4000 / 9.8 = 5e-4 rad).
    assert _rel_rms(run.axes["deck_gyro_z"], np.radians(w[2])) < 0.01
    assert not any(n.kind == "ignored" for n in run.notes)       # gyro columns count as used


def test_a_sidecar_unit_that_agrees_with_the_header_is_accepted(tmp_path):
    paths, truth, R = rf.pavement_session(tmp_path, gyro_units="deg/s", duration_s=20.0)
    import tomllib
    meta = tomllib.loads(paths["meta"].read_text())
    ref = read_run(paths["acc"], paths["meta"], speed=paths["gnss"]).axes["handlebar_gyro_z"]
    meta["gyro"]["units"] = "dps"                                 # the header's deg/s, spelt otherwise
    paths["meta"].write_text(tomli_w.dumps(meta))
    np.testing.assert_array_equal(read_run(paths["acc"], paths["meta"], speed=paths["gnss"]).axes["handlebar_gyro_z"], ref)


def test_single_axis_runs_have_no_axes(tmp_path):
    path = rf.clean_equivalent(tmp_path, 200.0)
    assert read_run(path).axes == {}


@pytest.mark.parametrize("gyro, match", [
    ({"GyroX": "handlebar", "GyroY": "handlebar"}, "needs 3 columns"),
    ({"GyroX": "deck", "GyroY": "deck", "GyroZ": "deck"}, "triaxial accelerometer at deck"),
    ({"GyroX": "stem", "GyroY": "handlebar", "GyroZ": "handlebar"}, "unknown location"),
    ({"GyroQ": "handlebar", "GyroY": "handlebar", "GyroZ": "handlebar"}, "column 'GyroQ' not in"),
    ({"units": "rpm", "GyroX": "handlebar", "GyroY": "handlebar", "GyroZ": "handlebar"}, "'rad/s', .*'deg/s'"),
    # The header says rad/s: a sidecar unit that disagrees is refused (it scaled the rates by 1/57, silently).
    ({"units": "deg/s", "GyroX": "handlebar", "GyroY": "handlebar", "GyroZ": "handlebar"},
     r"gyro.units = 'deg/s': contradicts the header of column 'GyroX \[rad/s\]'"),
    ({"file": "nope.csv", "GyroX": "handlebar"}, "not found"),
])
def test_bad_gyro_tables_get_one_line(tmp_path, gyro, match):
    paths, *_ = rf.pavement_session(tmp_path, duration_s=10.0)
    import tomllib
    meta = tomllib.loads(paths["meta"].read_text())
    meta["gyro"] = {"file": "S_Gyro.csv", **gyro}
    paths["meta"].write_text(tomli_w.dumps(meta))
    with pytest.raises(FreqscootError, match=match) as err:
        read_run(paths["acc"], paths["meta"], speed=paths["gnss"])
    assert "\n" not in str(err.value)


def test_inspect_lists_the_axes(tmp_path, capsys):
    from freqscoot.cli import main

    paths, *_ = rf.pavement_session(tmp_path, duration_s=10.0)
    main(["inspect", str(paths["acc"]), "--meta", str(paths["meta"]), "--speed", str(paths["gnss"])])
    out = capsys.readouterr().out
    assert "handlebar_x" in out and "handlebar_gyro_z" in out and "rad/s rms" in out


def test_a_speed_trace_of_another_ride_is_named_as_such(tmp_path):
    # A GNSS file whose clock does not overlap the run's (another session's file) was reported as
    # "nothing usable: 0 samples ... below 6 km/h"; it is now named as the trace that does not overlap.
    paths, *_ = rf.pavement_session(tmp_path, duration_s=10.0)
    lines = paths["gnss"].read_text().splitlines()
    shifted = tmp_path / "other_GNSS.csv"
    shifted.write_text("\n".join([lines[0]] + [f"{int(ln.split(';')[0]) + 10**12};" + ln.split(";", 1)[1]
                                              for ln in lines[1:] if ln.strip()]) + "\n")
    with pytest.raises(FreqscootError, match="does not overlap the run's") as err:
        read_run(paths["acc"], paths["meta"], speed=shifted)
    assert err.value.field == "--speed" and "\n" not in str(err.value)


def test_inspect_gives_a_header_less_column_the_sidecar_s_unit(tmp_path):
    """An IMU logging both sensors in one file without units in its header: ``inspect`` showed
    ``unit -`` for the gyroscope columns the sidecar's ``[gyro] units`` reads in deg/s, and for
    the accelerations its ``units`` reads in g."""
    from freqscoot.measured.inspect import _layout_lines

    run = tmp_path / "imu.csv"
    run.write_text("t,ax,ay,az,gx,gy,gz,temp\n" + "".join(f"{k / 100:.2f},0,0,1,0.5,0,0,20\n" for k in range(50)))
    meta = {"speed_kmh": 20.0, "tire_pressure_bar": 2.5, "rider_mass_kg": 75.0, "time_column": "t", "units": "g",
            "channels": {"ax": "handlebar", "ay": "handlebar", "az": "handlebar"},
            "gyro": {"units": "deg/s", "gx": "handlebar", "gy": "handlebar", "gz": "handlebar"}}
    (tmp_path / "imu.toml").write_text(tomli_w.dumps(meta))
    lines = "\n".join(_layout_lines(run))
    assert "column 'gx': unit deg/s ([gyro] units)" in lines
    assert "column 'az': unit g (sidecar units)" in lines
    assert "column 'temp': unit -" in lines
    meta["gyro"].pop("units")
    (tmp_path / "imu.toml").write_text(tomli_w.dumps(meta))
    meta.pop("units")
    (tmp_path / "imu.toml").write_text(tomli_w.dumps(meta))
    lines = "\n".join(_layout_lines(run))
    assert "column 'gz': unit rad/s ([gyro] default)" in lines and "column 'ax': unit m/s² (default)" in lines


def test_inspect_names_the_time_column_and_the_units_the_reader_uses(tmp_path):
    """``inspect`` showed ``unit -`` for a time column the sidecar's ``[units] time = "ms"`` reads in
    ms, and the header's ``v`` for a channel the sidecar's ``[units] deck = "g"`` reads in g; and it
    did not say which column is the clock."""
    from freqscoot.measured import read_run
    from freqscoot.measured.inspect import _layout_lines

    run = tmp_path / "r.csv"
    run.write_text("time,deck [V],handlebar\n" + "".join(f"{2 * k},{0.1 * (-1) ** k},{(-1) ** (k // 2)}\n"
                                                        for k in range(600)))
    meta = {"speed_kmh": 20.0, "tire_pressure_bar": 2.5, "rider_mass_kg": 75.0, "units": {"time": "ms", "deck": "g"}}
    (tmp_path / "r.toml").write_text(tomli_w.dumps(meta))
    lines = _layout_lines(run)
    assert "  column 'time' (time column): unit ms (sidecar units.time), 0 .. 1198" in lines
    assert any(ln.startswith("  column 'deck [V]': unit g (sidecar units.deck); the header's 'v' is not read")
               for ln in lines)
    assert "  column 'handlebar': unit m/s² (default), -1 .. 1" in lines
    # What it says is what the reader does: the clock in ms (500 Hz), the deck in g.
    r = read_run(run)
    assert r.sample_rate_hz == pytest.approx(500.0)
    assert np.max(np.abs(r.channels["deck"])) == pytest.approx(0.1 * 9.80665, rel=1e-6)
    meta["units"].pop("time")
    (tmp_path / "r.toml").write_text(tomli_w.dumps(meta))
    assert "  column 'time' (time column): unit s (default), 0 .. 1198" in _layout_lines(run)
