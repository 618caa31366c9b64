"""Realistic ride recordings built from the time-domain reference (issue #9 "Tests").

Every fixture starts from :func:`freqscoot.simulation.simulate` at 1 kHz (the
oversampled truth), is read at jittered instants by cubic-spline interpolation at a
phone rate, rotated into a tilted triaxial frame with gravity and lateral/longitudinal
content added, given per-axis sensor noise, punched with NaN bursts and a time gap, and
written in one of the layouts people export. Its *clean equivalent* is the same
simulation read at exact uniform instants at the same rate, vertical only, same noise
density, written as ``freqscoot simulate`` would. Nothing here is a recording.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import tomli_w
from scipy.interpolate import CubicSpline
from scipy.signal import butter, sosfiltfilt

from freqscoot.simulation import simulate

G = 9.80665
CASE = "paper-2.5bar-23kmh"
SIM_FS = 1000.0
EDGE_S = 0.5                 # [s] margin at both ends of the reference, beyond the anti-alias filter's reach
NOISE_DENSITY = 200e-6 * G   # [m/s²/√Hz] per axis: a phone MEMS accelerometer (150-300 µg/√Hz)
OP = {"tire_pressure_bar": 2.5, "rider_mass_kg": 80.0}


@lru_cache(maxsize=8)
def truth(duration_s: float = 60.0, seed: int = 3, speed_kmh: float | None = None):
    """The 1 kHz reference: time [s] and deck/handlebar vertical accelerations [m/s²]."""
    from freqscoot.config import load_config
    cfg = load_config(CASE) if speed_kmh is None else load_config(CASE).replace(speed_kmh=speed_kmh)
    res = simulate(cfg, duration_s, SIM_FS, seed)
    return res.time_s, {p: np.asarray(res.outputs[p]) for p in ("deck", "handlebar")}


UPSAMPLE = 8   # the reference is upsampled to 8 kHz before the spline reads it: interpolation error < -80 dB


def as_sensor(t, x, fs):
    """A 1 kHz reference as a sensor with output rate ``fs`` sees it, ready to be read anywhere.

    A sharp linear-phase low-pass at 0.45·fs (a MEMS accelerometer's digital anti-alias
    filter; 801-tap FIR, flat to 0.43·fs), then an 8× polyphase upsampling, so that the
    cubic spline of :func:`read_at` adds no error of its own.
    """
    from scipy.signal import fftconvolve, firwin, resample_poly

    y = fftconvolve(x, firwin(801, 0.45 * fs, fs=SIM_FS), mode="same")
    return t[0] + np.arange(y.size * UPSAMPLE) / (SIM_FS * UPSAMPLE), resample_poly(y, UPSAMPLE, 1)


@lru_cache(maxsize=16)
def sensed(fs: float, duration_s: float = 60.0, seed: int = 3):
    """The reference of :func:`truth` through :func:`as_sensor`, with ``EDGE_S`` to spare at both ends
    (the filter's edge transients, 0.4 s, fall outside the stretch the fixtures read)."""
    t, x = truth(duration_s + 2 * EDGE_S, seed)
    out = {p: as_sensor(t, v, fs) for p, v in x.items()}
    return next(iter(out.values()))[0], {p: v[1] for p, v in out.items()}


def instants(duration_s: float, fs: float, jitter: float, rng) -> np.ndarray:
    """Sample instants [s] at ``fs`` with Gaussian jitter of ``jitter`` intervals rms (kept increasing)."""
    n = int(duration_s * fs) - 2
    t = (np.arange(n) + 0.5 + jitter * np.clip(rng.standard_normal(n), -3, 3)) / fs
    return t + EDGE_S


def read_at(t_true, x_true, t):
    """The truth read at instants ``t`` (cubic spline of the 1 kHz record: error < -80 dB below 100 Hz)."""
    return CubicSpline(t_true, x_true)(t)


def lowpass_noise(n, fs, rms, fc, rng):
    x = sosfiltfilt(butter(2, fc, fs=fs, output="sos"), rng.standard_normal(n))
    return rms * x / np.std(x)


def rotation(tilt_x_deg: float, tilt_y_deg: float) -> np.ndarray:
    """Sensor axes in world axes (columns): a sensor tilted about x then y."""
    a, b = np.radians(tilt_x_deg), np.radians(tilt_y_deg)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    return rx @ ry


def triaxial(vertical, t, fs, R, rng, *, gravity=True):
    """Sensor-axis accelerations (3, n) [m/s²]: world [longitudinal, lateral, vertical (+g)] seen through R."""
    n = t.size
    world = np.vstack([lowpass_noise(n, fs, 0.3, 8.0, rng), lowpass_noise(n, fs, 0.5, 15.0, rng),
                       vertical + (G if gravity else 0.0)])
    sensor = R.T @ world
    return sensor + NOISE_DENSITY * np.sqrt(fs / 2) * rng.standard_normal(sensor.shape)


def up_vector(R) -> np.ndarray:
    """World up in sensor axes: what [orientation] must say."""
    return R.T @ np.array([0.0, 0.0, 1.0])


def nan_bursts(x, fs, rng, count=2, length_s=0.1):
    x = x.copy()
    for _ in range(count):
        i = int(rng.integers(int(5 * fs), x.shape[-1] - int(5 * fs)))
        x[..., i:i + int(length_s * fs)] = np.nan
    return x


def clean_equivalent(directory: Path, fs: float, locations=("deck",), seed: int = 3, name="clean"):
    """The same ride read at exact uniform instants, vertical only, same noise: a simulate-layout run."""
    rng = np.random.default_rng(1000 + seed)
    t_true, x_true = sensed(fs, seed=seed)
    t = (np.arange(int(60.0 * fs) - 2) + 0.5) / fs + EDGE_S
    cols = {"time_s": t}
    for loc in locations:
        cols[loc] = read_at(t_true, x_true[loc], t) + NOISE_DENSITY * np.sqrt(fs / 2) * rng.standard_normal(t.size)
    path = directory / f"{name}.csv"
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="",
               fmt=["%.9f"] + ["%.9g"] * len(locations))
    (directory / f"{name}.toml").write_text(tomli_w.dumps({**OP, "speed_kmh": 23.0}))
    return path


def comma_two_locations(directory: Path, seed: int = 3):
    """500 Hz, 2 % jitter, deck tilted 15°/4°, handlebar 8°/-20°, NaN bursts on the deck: comma CSV."""
    fs, rng = 500.0, np.random.default_rng(seed)
    t_true, x_true = sensed(fs, seed=seed)
    t = instants(60.0, fs, 0.02, rng)
    deck = nan_bursts(triaxial(read_at(t_true, x_true["deck"], t), t, fs, rotation(15, 4), rng), fs, rng)
    bar = triaxial(read_at(t_true, x_true["handlebar"], t), t, fs, rotation(8, -20), rng)
    names = ["time_s", "deck_x", "deck_y", "deck_z", "bar_x", "bar_y", "bar_z"]
    path = directory / "comma.csv"
    np.savetxt(path, np.column_stack([t, *deck, *bar]), delimiter=",", header=",".join(names), comments="",
               fmt=["%.6f"] + ["%.7g"] * 6)
    meta = {**OP, "speed_kmh": 23.0,
            "channels": {"deck_x": "deck", "deck_y": "deck", "deck_z": "deck",
                         "bar_x": "handlebar", "bar_y": "handlebar", "bar_z": "handlebar"}}
    path.with_suffix(".toml").write_text(tomli_w.dumps(meta))
    return path, fs, ("deck", "handlebar")


def semicolon_decimal_comma(directory: Path, seed: int = 3):
    """198 Hz ns clock with 1 % jitter, preamble, trailing ';', decimal comma, a 2 s gap and a NaN burst."""
    fs, rng = 198.0, np.random.default_rng(seed + 1)
    t_true, x_true = sensed(fs, seed=seed)
    t = instants(60.0, fs, 0.01, rng)
    acc = nan_bursts(triaxial(read_at(t_true, x_true["deck"], t), t, fs, rotation(15, 0), rng), fs, rng, count=1)
    keep = (t < 30.0) | (t > 32.0)                      # the logger paused for 2 s
    t, acc = t[keep], acc[:, keep]
    ns = 3544556172608021 + np.round(t * 1e9).astype(np.int64)
    rows = [f"{k};{x:.4f};{y:.4f};{z:.4f};".replace(".", ",") for k, x, y, z in zip(ns, *acc)]
    rows = [r.replace("nan", "NaN") for r in rows]
    text = "Sensor: test accelerometer\nVendor: freqscoot tests\n" \
           "TimestampAcc [ns]; AccX [m/s^2]; AccY [m/s^2]; AccZ [m/s^2]\n" + "\n".join(rows) + "\n"
    path = directory / "semicolon_Acc.csv"
    path.write_text(text, encoding="utf-8")
    meta = {**OP, "speed_kmh": 23.0, "time_column": "TimestampAcc [ns]",
            "channels": {"AccX [m/s^2]": "deck", "AccY": "deck", "AccZ": "deck"}}
    (directory / "semicolon.toml").write_text(tomli_w.dumps(meta))
    return path, fs, ("deck",)


def _java_e(x: float) -> str:
    """Java-style scientific notation as phyphox writes it: 1.006282043E1, -3.5E-1, 0.000000000E0."""
    if x == 0:
        return "0.000000000E0"
    m, e = f"{x:.9E}".split("E")
    return f"{m}E{int(e)}"


def phyphox(directory: Path, seed: int = 3):
    """phyphox "Acceleration with g", CSV (Comma, decimal point): quoted header, Java E notation, 400 Hz."""
    fs, rng = 400.0, np.random.default_rng(seed + 2)
    t_true, x_true = sensed(fs, seed=seed)
    t = instants(60.0, fs, 0.015, rng)
    acc = triaxial(read_at(t_true, x_true["deck"], t), t, fs, rotation(-10, 12), rng)
    t = t - t[0]
    absolute = np.sqrt(np.sum(acc ** 2, axis=0))
    header = '"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)","Acceleration z (m/s^2)",' \
             '"Absolute acceleration (m/s^2)"'
    rows = [",".join(_java_e(v) for v in r) for r in zip(t, *acc, absolute)]
    path = directory / "Raw Data.csv"
    path.write_text(header + "\n" + "\n".join(rows) + "\n", encoding="utf-8")
    meta = {**OP, "speed_kmh": 23.0, "channels": {"Acceleration x": "deck", "Acceleration y": "deck",
                                                  "Acceleration z": "deck"}}
    (directory / "phyphox.toml").write_text(tomli_w.dumps(meta))
    return path, fs, ("deck",)


def sensor_logger(directory: Path, seed: int = 3):
    """Sensor Logger Accelerometer.csv (gravity removed): time [ns epoch], seconds_elapsed, z, y, x; 100 Hz."""
    fs, rng = 100.0, np.random.default_rng(seed + 3)
    t_true, x_true = sensed(fs, seed=seed)
    t = instants(60.0, fs, 0.03, rng)
    R = rotation(20, 5)
    acc = triaxial(read_at(t_true, x_true["deck"], t), t, fs, R, rng, gravity=False)
    ns = 1698501144401773000 + np.round((t - t[0] + 0.2) * 1e9).astype(np.int64)
    rows = [f"{k},{s:.9f},{z:.9g},{y:.9g},{x:.9g}" for k, s, x, y, z in zip(ns, t - t[0] + 0.2, *acc)]
    path = directory / "Accelerometer.csv"
    path.write_text("time,seconds_elapsed,z,y,x\n" + "\n".join(rows) + "\n", encoding="utf-8")
    meta = {**OP, "speed_kmh": 23.0, "channels": {"x": "deck", "y": "deck", "z": "deck"},
            "orientation": {"deck": [float(v) for v in up_vector(R)]}}
    (directory / "sensor_logger.toml").write_text(tomli_w.dumps(meta))
    return path, fs, ("deck",)


def varying_speed_ride(directory: Path, seed: int = 5, fs: float = 500.0):
    """A ride at piecewise speeds 14/22/18/26/16 km/h (12 s each), deck only, and its 1 Hz GPS trace.

    Each piece is a steady-speed time-domain simulation (its own road stretch, so the
    reader sees the joins, 2.5 intervals apart, as gaps); no sensor noise, so that the only
    thing the model is not told is the speed; the GPS
    speed is the true speed at 1 Hz plus 0.15 m/s rms noise (a phone's Doppler speed).
    Returns the run CSV, the trace CSV, and the time-weighted mean speed [km/h].
    """
    rng = np.random.default_rng(seed)
    speeds = [14.0, 22.0, 18.0, 26.0, 16.0]
    piece = 12.0
    ts, xs, vs = [], [], []
    for k, v in enumerate(speeds):
        from freqscoot.config import load_config
        res = simulate(load_config(CASE).replace(speed_kmh=v), piece + 2 * EDGE_S, SIM_FS, seed * 100 + k)
        t = instants(piece, fs, 0.01, rng)
        ts.append(t - EDGE_S + k * piece)
        xs.append(read_at(*as_sensor(res.time_s, np.asarray(res.outputs["deck"]), fs), t))
        vs.append(np.full(t.size, v))
    t, x = np.concatenate(ts), np.concatenate(xs)
    path = directory / "varying.csv"
    np.savetxt(path, np.column_stack([t, x]), delimiter=",", header="time_s,deck", comments="", fmt=["%.6f", "%.7g"])
    mean_kmh = float(np.mean(np.concatenate(vs)))
    (directory / "varying.toml").write_text(tomli_w.dumps({**OP}))
    (directory / "varying_mean.toml").write_text(tomli_w.dumps({**OP, "speed_kmh": mean_kmh}))
    gps_t = np.arange(0.0, len(speeds) * piece, 1.0)
    true_v = np.array(speeds)[np.minimum((gps_t // piece).astype(int), len(speeds) - 1)] / 3.6
    gps_v = np.maximum(0.0, true_v + 0.15 * rng.standard_normal(gps_t.size))
    trace = directory / "varying_gps.csv"
    trace.write_text("time [s],Speed [m/s]\n" + "\n".join(f"{a:.3f},{b:.3f}" for a, b in zip(gps_t, gps_v)) + "\n")
    return path, trace, mean_kmh


def level_basis(R, up=(0.0, 0.0, 1.0), names_order=(0, 1, 2)) -> np.ndarray:
    """Expected levelled frame (rows ê_x, ê_y, ê_z in *world* axes) of a sensor with axes R (columns).

    ê_z is ``up`` (world axes; default world up); ê_x the part normal to it of the first sensor axis
    other than the one nearest to up (:mod:`freqscoot.measured.triaxial`); ê_y = ê_z × ê_x.
    """
    up = np.asarray(up, dtype=float) / np.linalg.norm(up)
    k = int(np.argmax(np.abs(R.T @ up)))
    r = next(i for i in names_order if i != k)
    ex = R[:, r] - (R[:, r] @ up) * up
    ex /= np.linalg.norm(ex)
    return np.stack([ex, np.cross(up, ex), up])


def pavement_session(directory: Path, seed: int = 3, *, fs: float = 197.8, duration_s: float = 60.0,
                     gyro_units: str = "rad/s", tilt=(15, 3), name: str = "S"):
    """A phone session in the layout of the public pavement set (issue #9): ``S_Acc.csv``, ``S_Gyro.csv``, ``S_GNSS.csv``.

    Accelerometer: two preamble lines, semicolon header ``TimestampAcc [ns]; AccX [m/s^2]; ...``, a
    trailing separator, an integer ns boot clock with 0.15 % jitter, gravity included, handlebar
    tilted ``tilt`` = 15° about x and 3° about y, longitudinal/lateral content. Gyroscope: the same layout
    (``TimestampGyro [ns]; GyroX [rad/s]; ...``) on its own jittered instants 2.3 ms later, starting
    40 ms after and ending 30 ms before the accelerometer; its world-frame rates are independent
    low-pass noise (the reader only rotates them; they are not the sensor's motion). GNSS: 1 Hz
    ``Speed [m/s]`` on the same ns clock, standing 4 s, then 23 km/h ± 0.15 m/s. Files are
    ``<name>_Acc.csv`` etc. and the sidecar ``<name>.toml``. Returns the paths,
    the world-frame truth and R (sensor axes in world axes, columns).
    """
    rng = np.random.default_rng(seed + 7)
    t_true, x_true = sensed(fs, duration_s=duration_s, seed=seed)
    t = instants(duration_s, fs, 0.0015, rng)
    R = rotation(*tilt)
    n = t.size
    world = np.vstack([lowpass_noise(n, fs, 0.3, 8.0, rng), lowpass_noise(n, fs, 0.5, 15.0, rng),
                       read_at(t_true, x_true["handlebar"], t) + G])
    acc = R.T @ world
    boot = 689392008220354
    ns = boot + np.round(t * 1e9).astype(np.int64)
    rows = "\n".join(f"{k};{x:.4f};{y:.4f};{z:.4f};" for k, x, y, z in zip(ns, *acc))
    acc_path = directory / f"{name}_Acc.csv"
    acc_path.write_text("Sensor: test accelerometer\nVendor: freqscoot tests\n"
                        "TimestampAcc [ns]; AccX [m/s^2]; AccY [m/s^2]; AccZ [m/s^2]\n" + rows + "\n")
    tg = t[(t > t[0] + 0.040) & (t < t[-1] - 0.030)] + 0.0023 + 2e-5 * rng.standard_normal(1)
    tg = np.sort(tg + 0.0015 / fs * rng.standard_normal(tg.size))
    # Rates [rad/s] smooth on the scale of an interval (below 3 Hz): linear interpolation is exact to < 1 %.
    omega_fine_t = np.linspace(t[0] - 1, t[-1] + 1, int((duration_s + 2) * 1000))
    omega_fine = np.vstack([lowpass_noise(omega_fine_t.size, 1000.0, r, 3.0, rng) for r in (0.2, 0.1, 0.3)])
    omega_at = lambda tt: np.vstack([np.interp(tt, omega_fine_t, w) for w in omega_fine])   # noqa: E731
    gyro = R.T @ omega_at(tg)
    scale = 180 / np.pi if gyro_units == "deg/s" else 1.0
    g_ns = boot + np.round(tg * 1e9).astype(np.int64)
    rows = "\n".join(f"{k};{x:.4f};{y:.4f};{z:.4f};" for k, x, y, z in zip(g_ns, *(gyro * scale)))
    gyro_path = directory / f"{name}_Gyro.csv"
    gyro_path.write_text("Sensor: test gyroscope\nVendor: freqscoot tests\n"
                         f"TimestampGyro [ns]; GyroX [{gyro_units}]; GyroY [{gyro_units}]; GyroZ [{gyro_units}]\n"
                         + rows + "\n")
    gps_t = np.arange(t[0] + 0.3, t[-1], 1.0)
    v = np.where(gps_t < t[0] + 4.0, 0.0, 23.0 / 3.6 + 0.15 * rng.standard_normal(gps_t.size))
    gps_ns = boot + np.round(gps_t * 1e9).astype(np.int64)
    gnss_path = directory / f"{name}_GNSS.csv"
    gnss_path.write_text("TimestampGNSS [ns]; UTC time [ms]; Speed [m/s]; Heading [deg];\n" + "\n".join(
        f"{k};{1630097146482 + int(1000 * s)};{max(0.0, x):.4f};151.9;" for k, s, x in zip(gps_ns, gps_t, v)) + "\n")
    meta = {**OP, "time_column": "TimestampAcc [ns]",
            "channels": {"AccX": "handlebar", "AccY": "handlebar", "AccZ": "handlebar"},
            "gyro": {"file": f"{name}_Gyro.csv", "GyroX": "handlebar", "GyroY": "handlebar", "GyroZ": "handlebar"}}
    (directory / f"{name}.toml").write_text(tomli_w.dumps(meta))
    truth_ = {"t": t, "world": world, "omega_at": omega_at}
    return {"acc": acc_path, "gyro": gyro_path, "gnss": gnss_path, "meta": directory / f"{name}.toml"}, truth_, R


def pi_logger_session(directory: Path, surface: str = "street", *, clips: int = 10, seed: int = 3,
                      fs: float = 200.28, moving: bool = True, noise_density: float = 0.005) -> list[Path]:
    """Clips in the layout of the public oakwood44267/scooter set (``<surface>/good/MM-DD-HHMMSS``):
    a Raspberry Pi reading a BMX055 at ``fs`` [Hz], 1300 rows per clip, no header, unix time [s]
    printed with 2 decimals (so every other stamp repeats), gyro P, Q, R [deg/s], accel X, Y, Z
    [m/s², gravity on -Z, the sensor 2° off level], consecutive clips 0.02 s apart. ``moving``: the
    deck vertical of the reference at 23 km/h read at the logger's instants; otherwise the scooter
    parked (vertical zero). White noise of ``noise_density`` [m/s²/√Hz] on each axis."""
    rng = np.random.default_rng(seed)
    n = 1300
    total = clips * n / fs + 0.02 * clips
    # The accelerometer's own output (250 Hz, its 125 Hz band) read at the gyro's ~200 Hz, as the set's logger does.
    t_true, x_true = sensed(250.0, total + 1.0, seed) if moving else (None, None)
    out, t0, unix0 = [], EDGE_S, 1580602055.137
    folder = directory / surface / "good"
    folder.mkdir(parents=True, exist_ok=True)
    R = rotation(2.0, 0.0)
    for k in range(clips):
        t = t0 + np.arange(n) / fs + rng.uniform(-2e-4, 2e-4, n)
        vertical = read_at(t_true, x_true["deck"], t) if moving else np.zeros(n)
        acc = R.T @ np.vstack([np.zeros(n), np.zeros(n), vertical + G])
        acc = -acc + noise_density * np.sqrt(fs / 2) * rng.standard_normal(acc.shape)   # gravity on -Z
        gyro = rng.normal(0.0, 2.0, (3, n))
        stamp = unix0 + t
        rows = np.column_stack([stamp, gyro.T, acc.T])
        name = folder / f"02-01-16{(7 * k) // 60:02d}{(7 * k) % 60:02d}"
        name.write_text("\n".join(",".join("%+08.2f" % v for v in row) for row in rows) + "\n")
        out.append(name)
        t0 = t[-1] + 1 / fs + 0.02
    return out


def _expm_so3(v) -> np.ndarray:
    """Rotation matrix exp([v]×) of a rotation vector ``v`` (3,) [rad] (Rodrigues)."""
    th = float(np.linalg.norm(v))
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(th) / th * K + (1.0 - np.cos(th)) / th**2 * K @ K


def turning_imu(rng, *, duration_s: float = 60.0, fs: float = 200.0, amp_deg: float = 4.0, freqs_hz=(0.3, 0.7),
                tilt=(15, 3), bias_rad_s: float = 0.01, gyro_noise: float = 0.002):
    """A triaxial accelerometer + gyroscope on one sensor that turns (steering, lean), gravity included.

    The sensor's body rates are, on each axis, one sinusoid per frequency in ``freqs_hz`` of angle
    amplitude ``amp_deg`` (rate amplitude 2πf·amp) and random phase; its attitude R(t) (sensor axes in
    world axes, starting at ``rotation(*tilt)``) is their exact integral, R ← R·exp([ω̄]× dt) per
    sample (ω̄ the mean of the step's end rates). The world specific force is gravity plus road
    content (longitudinal 0.3 m/s² rms below 8 Hz, lateral 0.5 below 15 Hz, vertical 3 below 40 Hz),
    seen through R(t), plus 0.02 m/s² white noise per axis. The gyroscope reads the body rates plus
    ``bias_rad_s`` and white noise of ``gyro_noise`` [rad/s/√Hz] (a phone MEMS gyro: ~1e-4; larger here).
    No lever arm and no lean compensation: ``dĝ/dt = −ω×ĝ`` holds up to the road content.

    Returns ``t`` [s] (n,), ``acc`` [m/s²] (3, n), ``gyro`` [rad/s] (3, n).
    """
    n = int(duration_s * fs)
    t = np.arange(n) / fs
    w = np.zeros((3, n))
    for j in range(3):
        for f in freqs_hz:
            w[j] += 2 * np.pi * f * np.radians(amp_deg) * np.cos(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    R = np.empty((n, 3, 3))
    R[0] = rotation(*tilt)
    for k in range(n - 1):
        R[k + 1] = R[k] @ _expm_so3(0.5 * (w[:, k] + w[:, k + 1]) / fs)
    world = np.vstack([lowpass_noise(n, fs, 0.3, 8.0, rng), lowpass_noise(n, fs, 0.5, 15.0, rng),
                       G + lowpass_noise(n, fs, 3.0, 40.0, rng)])
    acc = np.einsum("nji,jn->in", R, world) + 0.02 * rng.standard_normal((3, n))
    gyro = w + bias_rad_s + gyro_noise * np.sqrt(fs / 2) * rng.standard_normal((3, n))
    return t, acc, gyro
