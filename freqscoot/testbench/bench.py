"""``bench_run``: one measured-looking run of a test-bench scooter, with its truth.

The bench scooter (:mod:`.structure`, parameters :mod:`.parameters`) rides an ISO 8608
road at the *true* speed; its sensors (:mod:`.sensor`) produce what a data logger would
store; the sidecar carries the *logged* operating point. :class:`Truth` says what the run
holds: the named effects that were switched on (:mod:`.effects`), the calibration
differences against the shipped model (what a fit of the model's own parameters could
explain), and the background physics that is always there (contact patch, rider's ankle
mode, sensor floor) with its size.

Random streams: ``SeedSequence(seed)`` spawns independent streams for the scooter, the road,
the rider's and the steering's motion and the sensor noise; every effect draws from a
stream keyed by its own name. Switching an effect on or changing its size therefore leaves
the scooter, the road and the other effects as they were.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from ..config import CASES, load_config
from ..errors import FreqscootError, check_positive, check_range
from ..files import check_not_input, write_text
from ..measured.io import LOCATIONS, MeasuredRun
from ..road import class_gd_n0
from . import effects as fx
from .parameters import SENSORS, draw_parameters
from .sensor import acquire, mount_tilt, project_vertical
from .simulate import band_noise, patch_filter, patch_half_length, respond, road_spectrum
from .structure import G, build

#: Gyro white-noise density [rad/s/√Hz].
_GYRO_NOISE = np.deg2rad(0.007)   # rad/s/√Hz, BMI160-class gyro data sheet (0.007 °/s/√Hz)


@dataclass(frozen=True)
class Effect:
    """One named effect (or background physics) in a bench run."""

    cause: str
    frequency_hz: float | None    #: where it has one (coupled mode, true wheel frequency, knee, ripple)
    channels: tuple               #: locations it shows in
    size: float                   #: physical size, unit ``size_unit``
    size_unit: str
    size_scale: float | None      #: the scale s in [0, 1] it was drawn at (None for background)
    parameters: dict              #: everything else, SI units


@dataclass(frozen=True)
class Calibration:
    """A difference of the bench scooter from the shipped model that a parameter of the model covers."""

    parameter: str                #: the model's dotted config path, e.g. ``tires.damping_front_Ns_m``
    model_value: float
    bench_value: float            #: the equivalent true value on the bench
    note: str = ""


@dataclass(frozen=True)
class Truth:
    """What a bench run holds. Only graders read it; the diagnosis never sees it."""

    named: tuple                  #: Effect, one per switched-on effect
    calibration: tuple            #: Calibration
    background: tuple             #: Effect (always-present physics, size said)
    wheel_hop: dict               #: front/rear -> {frequency_hz, damping_ratio, tire_strain_fraction,
    #:                               model_frequency_hz, model_damping_ratio}
    modes: tuple                  #: bench modes below 200 Hz: {frequency_hz, damping_ratio, element}
    operating: dict               #: true and logged speed [km/h], pressure [bar], rider mass [kg], road,
    #:                               ADC clipped fraction per channel
    contact_loss_fraction: dict   #: front/rear [-]
    parameters: dict = field(repr=False)  #: every drawn bench parameter (SI)

    @property
    def causes(self) -> tuple:
        return tuple(e.cause for e in self.named)

    def to_dict(self) -> dict:
        d = asdict(self)
        return json.loads(json.dumps(d, default=lambda x: x.tolist() if hasattr(x, "tolist") else str(x)))


@dataclass(frozen=True, eq=False)
class BenchRun:
    run: MeasuredRun              #: what the diagnosis gets
    truth: Truth                  #: for grading only
    config: object                #: the model to compare with: nearest paper case at the run's point, λ_min 0.02 m
    axes: dict = field(default_factory=dict, repr=False)  #: triaxial/gyro axes at the output rate, by name


#: λ_min [m] of the bench's model: v/λ_min ≥ 100 Hz from 7.2 km/h up, so the model's road content is
#: complete in the default 1-100 Hz band (the paper cases' 0.1 m cuts it at 64 Hz at 23 km/h).
MODEL_LAMBDA_MIN_M = 0.02


def _model_case(pressure_bar: float) -> str:
    return min(CASES, key=lambda c: abs(float(load_config(c)["tire_pressure_bar"]) - pressure_bar))


def _stream(seed: int, key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(key,)))


def _mode_kwargs(p: dict, f0: float) -> dict:
    """``build`` keywords of the ``unmodelled_mode`` element at uncoupled frequency ``f0`` [Hz]."""
    if p["element"] == "battery_mount":
        return {"battery": {"mass_kg": p["flex_mass_kg"], "x_m": p["x_m"], "mount_hz": f0,
                            "mount_zeta": p["mount_zeta"]}}
    if p["element"] == "deck_bending":
        return {"deck_hz": f0, "deck_flex_mass_kg": p["flex_mass_kg"]}
    return {"stem_hz": f0, "stem_flex_mass_kg": p["flex_mass_kg"]}


def _tune_mode(par, pressure, p):
    """Uncoupled frequency [Hz] of the ``unmodelled_mode`` element that puts its coupled mode
    (the mode holding most of the element's strain energy) at ``p["target_hz"]`` (secant in log f)."""
    target = p["target_hz"]

    def err(x):
        st = build(par, pressure, **_mode_kwargs(p, np.exp(x)))
        return np.log(st.mode_of(p["element"])["frequency_hz"]) - np.log(target)

    x0, x1 = np.log(target), np.log(target * 1.3)
    y0, y1 = err(x0), err(x1)
    for _ in range(30):
        if abs(y1) < 1e-5 or y1 == y0:
            break
        x0, x1, y0 = x1, x1 - y1 * (x1 - x0) / (y1 - y0), y1
        y1 = err(x1)
    return float(np.exp(x1))


def _wheel_hop(st):
    out = {}
    for w in ("front", "rear"):
        cand = [m for m in st.modes() if 10.0 <= m["frequency_hz"] <= 100.0] or st.modes()
        m = max(cand, key=lambda m: m["strain_energy"][f"tire_{w}"])
        out[w] = {"frequency_hz": m["frequency_hz"], "damping_ratio": m["damping_ratio"],
                  "tire_strain_fraction": m["strain_energy"][f"tire_{w}"]}
    return out


def _model_side(cfg):
    """The shipped model's wheel-hop modes and static tire stiffnesses at the logged operating point."""
    from ..model.assembly import assemble, static_state
    from ..model.modes import mode_list

    flat = cfg.flat()
    modes = {m.label: m for m in mode_list(assemble(flat))}
    st = static_state(flat)
    return modes, {"front": float(st.stiffness_front_n_m), "rear": float(st.stiffness_rear_n_m)}


def bench_run(seed: int, effects=(), sizes=None, *, duration_s: float = 120.0, fs: float = 2000.0,
              speed_kmh: float = 23.0, tire_pressure_bar: float = 2.5, triaxial: bool = False, gyro: bool = False,
              road_class: str | None = None, overrides: dict | None = None, nonlinear: bool = True,
              oversample: int = 2, effect_parameters: dict | None = None) -> BenchRun:
    """A run of a test-bench scooter (not the model) with named effects, and its truth.

    Parameters
    ----------
    seed : int
        Seed of every random stream (scooter, road, motion, noise, effects).
    effects : str or sequence of str
        Named effects to switch on (:data:`~freqscoot.testbench.effects.EFFECTS`).
    sizes : float or dict, optional
        Size scale s in [0, 1] per effect (or one for all): the physical size is
        :func:`~freqscoot.testbench.effects.effect_size`; default drawn in [0.5, 1].
    duration_s, fs : float
        Record length [s] and output sample rate [Hz].
    speed_kmh : float
        *Logged* speed [km/h] (the true one differs under ``speed_mismatch``).
    tire_pressure_bar : float
        Tire pressure [bar], 1.5-2.5 (anchors the bench tire to the paper's Table 1).
    triaxial : bool
        Triaxial sensors, vertical projected on the mean gravity direction; the three axes
        are in :attr:`BenchRun.axes` (``<location>_x/_y/_z`` [m/s²]).
    gyro : bool
        Also rate gyros (``<location>_gyro_x/_y/_z`` [rad/s]) in ``axes``.
    road_class : str, optional
        ISO 8608 class (default A or B from the seed); level drawn within the class.
    overrides : dict, optional
        Fixed bench parameters (:data:`~freqscoot.testbench.parameters.RANGES` keys).
    nonlinear : bool
        Nonlinear tires (default) or their linearisation.
    oversample : int
        Simulation rate / output rate (the anti-alias filter acts on the faster signal).
    effect_parameters : dict, optional
        ``{cause: {parameter: value}}`` replacing drawn effect parameters (e.g. ``target_hz``).

    Returns
    -------
    BenchRun
    """
    effects = fx.check_effects(effects)
    duration_s = check_positive("duration_s", duration_s)
    fs = check_positive("fs", fs)
    speed_kmh = check_range("speed_kmh", speed_kmh, 5.0, 40.0, "km/h")
    pressure = check_range("tire_pressure_bar", tire_pressure_bar, 1.5, 2.5, "bar")
    if int(oversample) != oversample or oversample < 1:
        raise FreqscootError("oversample", oversample, "must be an integer >= 1")
    oversample = int(oversample)
    par = draw_parameters(_stream(seed, 0), overrides)
    rng_road, rng_motion, rng_steer, rng_noise = (_stream(seed, k) for k in (1, 2, 3, 4))

    # Effect parameters, each from its own stream.
    eff = {}
    for c in effects:
        r = _stream(seed, 100 + fx.EFFECTS.index(c))
        s = (sizes.get(c) if isinstance(sizes, dict) else sizes) if sizes is not None else None
        s = float(r.uniform(0.5, 1.0)) if s is None else check_range(f"sizes[{c!r}]", s, 0.0, 1.0)
        p = fx.draw_effect(c, s, r, par)
        p.update((effect_parameters or {}).get(c, {}))
        eff[c] = (s, p)

    # Structure (with a softened node under unmodelled_mode).
    build_kw = {}
    if "unmodelled_mode" in eff:
        s_mode, p = eff["unmodelled_mode"]
        if p["element"] not in ("battery_mount", "stem_bending", "deck_bending"):
            raise FreqscootError("effect_parameters['unmodelled_mode']['element']", p["element"],
                                 "must be battery_mount, stem_bending or deck_bending")
        if p["element"] != "battery_mount" and "flex_mass_kg" not in (effect_parameters or {}).get("unmodelled_mode", {}):
            p["node_mass_kg"] = par["handlebar_node_mass_kg" if p["element"] == "stem_bending" else "deck_node_mass_kg"]
            p["flex_mass_kg"] = fx.effect_size("unmodelled_mode", s_mode, node_mass_kg=p["node_mass_kg"])
        p["uncoupled_hz"] = _tune_mode(par, pressure, p)
        build_kw = _mode_kwargs(p, p["uncoupled_hz"])
    st = build(par, pressure, **build_kw)

    speed_error = eff["speed_mismatch"][1]["speed_error"] if "speed_mismatch" in eff else 0.0
    v_log = speed_kmh / 3.6
    v = v_log / (1.0 + speed_error)                     # logged = true × (1 + e)
    fs_sim = fs * oversample
    N = int(round(duration_s * fs)) * oversample
    if N % 2:
        N += oversample
    T = N / fs_sim
    f = np.fft.rfftfreq(N, 1.0 / fs_sim)
    p_wb = par["wheelbase_m"]

    # Road: level within the class, effects on its spectrum, contact patches, wheelbase delay.
    rc = road_class or "AB"[int(rng_road.integers(2))]
    gd = class_gd_n0(rc) * 2.0 ** rng_road.uniform(-1.0, 1.0)
    wav = eff.get("road_waviness", (None, {}))[1]
    cut = eff.get("road_cutoff", (None, {}))[1]
    Y = road_spectrum(f, v, T, gd, rng_road, waviness_change=wav.get("waviness_change", 0.0),
                      break_n=wav.get("break_n_cycles_m", 1.0), cutoff_hz=cut.get("cutoff_hz"))
    length_factor = eff["tire_enveloping"][1]["length_factor"] if "tire_enveloping" in eff else 1.0
    a_patch = {w: patch_half_length(par["tire_radius_m"], st.tires[w].static_deflection) for w in ("front", "rear")}
    n = f / v
    U = {"front": Y * patch_filter(n, a_patch["front"] * length_factor),
         "rear": Y * patch_filter(n, a_patch["rear"] * length_factor) * np.exp(-2j * np.pi * f * p_wb / v)}

    # Rider input: push force pair and ankle torque (band 0.3-3 Hz) plus weight-shift kicks.
    forces = np.zeros((2, f.size), dtype=complex)
    kick_times = []
    if "rider_input" in eff:
        ri = eff["rider_input"][1]
        forces[0] = band_noise(f, ri["push_rms_N"], 0.3, 3.0, rng_motion)
        forces[1] = band_noise(f, ri["ankle_rms_Nm"], 0.3, 3.0, rng_motion)
        t = np.arange(N) / fs_sim
        n_k = rng_motion.poisson(ri["kick_rate_hz"] * T)
        pulse = np.zeros(N)
        for t0, d in zip(rng_motion.uniform(0, T, n_k), rng_motion.uniform(0.4, 0.8, n_k)):
            x = np.clip((t - t0) / d, 0, 1)
            pulse += 0.5 * (1 - np.cos(2 * np.pi * x)) * ri["kick_fraction_of_weight"] * par["rider_mass_kg"] * G
            kick_times.append(float(t0))
        forces[0] += np.fft.rfft(pulse - pulse.mean())

    # Wheel run-out lines at the true rotation frequency.
    lines = None
    fw_true = {w: v / (2 * np.pi * (par["tire_radius_m"] - st.tires[w].static_deflection / 3)) for w in ("front", "rear")}
    if "periodic_excitation" in eff:
        pe = eff["periodic_excitation"][1]
        fw = fw_true[pe["wheel"]]
        m = np.arange(1, int(min(64, 0.45 * fs / fw)) + 1)
        amps = pe["runout_m"] * np.where(m == 1, 1.0, np.asarray(pe["order_decay"])[m - 1] / m)
        # The contact patch averages the tire's out-of-round circumference as it averages the
        # road (order k has the wavelength v/(k·f_w) along the road): without it the high
        # orders' µm reach the hub unfiltered (order 64 at 600 Hz: ~9 g) and clip its sensor.
        amps = amps * patch_filter(m * fw / v, a_patch[pe["wheel"]] * length_factor)
        lines = {"wheel": pe["wheel"], "freqs": m * fw, "amps": amps, "phases": np.asarray(pe["phases_rad"])[m - 1]}
        pe.update(wheel_frequency_hz=float(fw), orders=int(m.size))

    res = respond(st, fs_sim, N, U, forces, lines, nonlinear=nonlinear)

    # Steering, lean and speed fluctuation (kinematic); orientation_leak enlarges them.
    ol = eff.get("orientation_leak", (None, {}))[1]
    steer_rms = ol.get("steer_rms_rad", par["steer_rms_rad"])
    dv_rms = ol.get("speed_fluctuation_rms_m_s", par["speed_fluctuation_rms_m_s"])
    w_ = 2 * np.pi * f
    Psi = band_noise(f, steer_rms, 0.2, 2.0, rng_steer)
    DV = band_noise(f, dv_rms, 0.05, 1.0, rng_steer)
    psi = np.fft.irfft(Psi, n=N)
    psi_rate = np.fft.irfft(1j * w_ * Psi, n=N)
    a_x = np.fft.irfft(1j * w_ * DV, n=N)
    for t0 in kick_times:                              # a kick also pushes the scooter forward
        tt = np.arange(N) / fs_sim
        x = np.clip((tt - t0) / 0.5, 0, 1)
        a_x += 1.0 * np.sin(np.pi * x) * (x < 1)
    rake = par["steer_rake_rad"]
    a_y = v ** 2 * psi * np.cos(rake) / p_wb           # path curvature of a kinematic two-wheeler
    roll = -np.arctan(a_y / G)                         # quasi-static lean into the turn
    R_ = np.fft.rfft(roll)
    roll_rate, roll_acc = np.fft.irfft(1j * w_ * R_, n=N), np.fft.irfft(-(w_ ** 2) * R_, n=N)
    axis = np.array([-np.sin(rake), 0.0, np.cos(rake)])

    # Sensors.
    noise_extra = eff.get("sensor_noise", (None, {"channels": []}))[1]
    channels, axes = {}, {}
    sensor_tilts, clipped = {}, {}
    for k, loc in enumerate(SENSORS):
        h = st.geometry["heights_m"][loc]
        acc = np.stack([a_x - h * res.pitch_acc, a_y - h * roll_acc, res.accel[loc]], axis=1)
        tilt, az = par[f"mount_tilt_rad.{loc}"], rng_noise.uniform(0, 2 * np.pi)
        if loc == "handlebar" and ol:
            tilt, az = ol["mount_tilt_rad"], ol["mount_azimuth_rad"]
        sensor_tilts[loc] = float(tilt)
        fvec = acc.copy()
        fvec[:, 2] += G
        fvec = _rotate_back(fvec, roll, res.pitch, psi if loc in ("handlebar", "front_hub") else None, axis)
        fvec = fvec @ mount_tilt(tilt, az)              # Rᵀ_mount applied to row vectors
        cx = rng_noise.uniform(-1, 1, (3, 3)) * par[f"cross_axis.{loc}"]
        np.fill_diagonal(cx, 0.0)
        dens = par[f"noise_density_g.{loc}"] * G
        if loc in noise_extra["channels"]:
            dens = float(np.hypot(dens, noise_extra["noise_density_m_s2_rthz"]))
        sel = slice(0, 3) if triaxial else slice(2, 3)
        out = acquire(fvec[:, sel], fs_sim, oversample, noise_density=dens, f_mount=par[f"mount_hz.{loc}"],
                      mount_zeta=par[f"mount_zeta.{loc}"], cross_axis=cx[sel, sel],
                      f_aa=par[f"antialias_frac.{loc}"] * fs, adc_bits=int(par["adc_bits"]),
                      range_m_s2=par["range_g"] * G, rng=_stream(seed, 10 + k))
        clipped[loc] = float(np.mean(np.abs(out) >= par["range_g"] * G * (1 - 1e-12)))
        vert = project_vertical(out) if triaxial else out[:, 0]
        if triaxial:
            for j, ax in enumerate("xyz"):
                axes[f"{loc}_{ax}"] = out[:, j]
        if gyro:
            om = np.stack([roll_rate, -np.fft.irfft(1j * w_ * np.fft.rfft(res.pitch), n=N), np.zeros(N)], 1)
            if loc in ("handlebar", "front_hub"):
                om = om + psi_rate[:, None] * axis[None, :]
            om = (om @ mount_tilt(tilt, az))[::oversample]
            om += _stream(seed, 20 + k).normal(0, _GYRO_NOISE * np.sqrt(fs / 2), om.shape)
            for j, ax in enumerate("xyz"):
                axes[f"{loc}_gyro_{ax}"] = om[:, j]
        x = vert - vert.mean()
        x.setflags(write=False)
        channels[loc] = x

    n_out = N // oversample
    t_out = np.arange(n_out) / fs
    t_out.setflags(write=False)
    meta = {"speed_kmh": float(speed_kmh), "tire_pressure_bar": float(pressure),
            "rider_mass_kg": round(float(par["rider_mass_kg"]), 3), "sample_rate_hz": float(fs),
            "bench_seed": int(seed), "bench_effects": list(effects), "source": "freqscoot.testbench"}
    run = MeasuredRun(t_out, float(fs), {c: channels[c] for c in LOCATIONS}, float(speed_kmh), float(pressure),
                      meta["rider_mass_kg"], meta, {}, ("gravity offset removed (bench: sensors read +1 g at rest)",))

    base = _model_case(pressure)
    cfg = load_config(base).replace(speed_kmh=float(speed_kmh), tire_pressure_bar=float(pressure),
                                    rider_mass_kg=meta["rider_mass_kg"], lambda_min_m=MODEL_LAMBDA_MIN_M)
    # The case text says what this model is (it is written to RUN.model.toml and calibrate copies it
    # into NEW.toml), not what the paper case it starts from was.
    cfg = cfg.replace(case=f"{base}-bench", description=(
        f"freqscoot.testbench model: {base} at the run's {speed_kmh:.4g} km/h, {pressure:.4g} bar and "
        f"{meta['rider_mass_kg']:.4g} kg rider; road cut at lambda_min = {MODEL_LAMBDA_MIN_M} m "
        f"(short_wavelength = {cfg['short_wavelength']}), i.e. at {speed_kmh / 3.6 / MODEL_LAMBDA_MIN_M:.0f} Hz"))
    truth = _truth(st, par, eff, cfg, v, v_log, pressure, rc, gd, res, fw_true, a_patch, length_factor, fs,
                   sensor_tilts, steer_rms, dv_rms, triaxial)
    truth.operating["clipped_fraction"] = clipped
    return BenchRun(run, truth, cfg, axes)


def _rotate_back(fvec, roll, pitch, steer, axis):
    """``R(t)ᵀ f`` for ``R = R_x(φ) R_y(−θ) [R_steer(ψ)]`` applied to rows f (N, 3), vectorised."""
    x, y, z = fvec[:, 0], fvec[:, 1], fvec[:, 2]
    c, s = np.cos(roll), np.sin(roll)                  # R_x(φ)ᵀ
    y, z = c * y + s * z, -s * y + c * z
    c, s = np.cos(-pitch), np.sin(-pitch)              # R_y(−θ)ᵀ
    x, z = c * x - s * z, s * x + c * z
    if steer is not None:                              # Rodrigues with −ψ about the unit axis k
        k0, k1, k2 = axis
        c, s = np.cos(steer), np.sin(-steer)
        dot = (x * k0 + y * k1 + z * k2) * (1 - c)
        x, y, z = (x * c + (k1 * z - k2 * y) * s + k0 * dot, y * c + (k2 * x - k0 * z) * s + k1 * dot,
                   z * c + (k0 * y - k1 * x) * s + k2 * dot)
    return np.stack([x, y, z], axis=1)


def _truth(st, par, eff, cfg, v, v_log, pressure, rc, gd, res, fw_true, a_patch, length_factor, fs,
           sensor_tilts, steer_rms, dv_rms, triaxial) -> Truth:
    model_modes, model_k = _model_side(cfg)
    hop = _wheel_hop(st)
    for w in ("front", "rear"):
        mm = model_modes.get(f"{w}_wheel")
        hop[w].update(model_frequency_hz=mm.frequency_hz if mm else None, model_damping_ratio=mm.damping_ratio if mm else None)
    named = []
    all_ch = tuple(SENSORS)
    for c, (s, p) in eff.items():
        name, unit = fx.SIZE[c][0], fx.SIZE[c][1]
        freq, chans = None, all_ch
        if c == "unmodelled_mode":
            m = st.mode_of(p["element"])
            amp = {loc: abs(st.rows[loc] @ m["shape"]) for loc in SENSORS}
            top = max(amp.values())
            chans = tuple(loc for loc in SENSORS if amp[loc] >= 0.3 * top)
            freq = m["frequency_hz"]
            p = dict(p, damping_ratio=m["damping_ratio"], shape_at_sensors={k: float(a / top) for k, a in amp.items()})
        elif c == "periodic_excitation":
            freq = p["wheel_frequency_hz"]
        elif c == "speed_mismatch":
            freq = v / par["wheelbase_m"]
            p = dict(p, true_speed_kmh=v * 3.6, logged_speed_kmh=v_log * 3.6,
                     ripple_spacing_true_hz=freq, ripple_spacing_logged_hz=v_log / par["wheelbase_m"])
        elif c == "road_cutoff":
            freq = p["cutoff_hz"]
            p = dict(p, lambda_c_m=v / p["cutoff_hz"])
        elif c == "road_waviness":
            p = dict(p, waviness_high=2.0 + p["waviness_change"], waviness_low=2.0,
                     break_hz=p["break_n_cycles_m"] * v)
        elif c == "tire_enveloping":
            p = dict(p, averaging_half_length_m={w: a_patch[w] * length_factor for w in a_patch})
        elif c == "sensor_noise":
            chans = tuple(p["channels"])
        elif c == "orientation_leak":
            chans = ("handlebar",)
            p = dict(p, triaxial=triaxial)
        named.append(Effect(c, None if freq is None else float(freq), chans, float(abs(p[name])), unit, s,
                            {k: val for k, val in p.items() if k not in ("order_decay", "phases_rad")}))
    # Background physics, always there.
    top = min(100.0, 0.45 * fs)
    att = {w: float(-20 * np.log10(abs(patch_filter(top / v, a_patch[w] * length_factor)) + 1e-300))
           for w in a_patch}
    background = [
        Effect("tire_enveloping", None, all_ch, float(2 * np.mean(list(a_patch.values()))), "m", None,
               {"contact_half_length_m": a_patch, "pressure_distribution": "parabolic",
                "attenuation_db_at_band_top": att, "band_top_hz": top}),
        Effect("sensor_noise", None, all_ch,
               float(max(par[f"noise_density_g.{loc}"] for loc in SENSORS) * G), "m/s²/√Hz", None,
               {"noise_density_m_s2_rthz": {loc: par[f"noise_density_g.{loc}"] * G for loc in SENSORS},
                "adc_lsb_m_s2": 2 * par["range_g"] * G / 2 ** par["adc_bits"]}),
        Effect("orientation_leak", None, all_ch, float(max(sensor_tilts.values())), "rad", None,
               {"mount_tilt_rad": sensor_tilts, "steer_rms_rad": steer_rms, "speed_fluctuation_rms_m_s": dv_rms}),
    ]
    ankle = st.mode_of("ankle")
    background.append(Effect("rider_pitch_mode", ankle["frequency_hz"], all_ch, ankle["damping_ratio"], "-", None,
                             {"note": "rider's inverted-pendulum pitch on the ankles (the model has no gravity term)"}))
    geom = st.geometry
    ms = geom["scooter_mass_kg"]
    xc = geom["scooter_cg_x_m"]
    Ipitch = (par["frame_mass_kg"] * (par["frame_radius_of_gyration_m"] ** 2 + (geom["x_cg_m"] - xc) ** 2)
              + par["deck_node_mass_kg"] * (geom["x_deck_m"] - xc) ** 2
              + par["handlebar_node_mass_kg"] * (geom["x_handlebar_m"] - xc) ** 2
              + par["wheel_front_mass_kg"] * (geom["wheelbase_m"] - xc) ** 2 + par["wheel_rear_mass_kg"] * xc ** 2)
    cal = [
        Calibration("frame.mass_kg", float(cfg["frame.mass_kg"]), ms, "scooter incl. wheels and nodes"),
        Calibration("frame.cg_x_m", float(cfg["frame.cg_x_m"]), xc),
        Calibration("frame.pitch_inertia_kgm2", float(cfg["frame.pitch_inertia_kgm2"]), float(Ipitch),
                    "scooter about its CoG"),
        Calibration("frame.deck_x_m", float(cfg["frame.deck_x_m"]), geom["x_feet_m"], "load-weighted feet"),
        Calibration("frame.handlebar_x_m", float(cfg["frame.handlebar_x_m"]), geom["x_handlebar_m"]),
        Calibration("wheelbase_m", float(cfg["wheelbase_m"]), geom["wheelbase_m"]),
        Calibration("wheel_diameter_m", float(cfg["wheel_diameter_m"]), 2 * par["tire_radius_m"],
                    "free diameter; lines sit at the loaded rolling radius R − δ₀/3"),
        Calibration("rider.handlebar_load_fraction", float(cfg["rider.handlebar_load_fraction"]),
                    par["handlebar_load_frac"]),
        Calibration("rider.ankle_stiffness_Nm_rad", float(cfg["rider.ankle_stiffness_Nm_rad"]),
                    par["ankle_stiffness_Nm_rad"], "bench ankle also carries gravity's −m·g·h"),
        Calibration("rider.pitch_inertia_kgm2", float(cfg["rider.pitch_inertia_kgm2"]),
                    float(geom["rider_pitch_inertia_kgm2"]), "bench: upper-body branch about the ankles, m₁·h²"),
        Calibration("hand_arm.hand_mass_kg", float(cfg["hand_arm.hand_mass_kg"]), geom["hands_mass_kg"],
                    "bench chain: hands, then arms of " f"{geom['arms_mass_kg']:.3g} kg on forearm and shoulder"),
    ]
    for w in ("front", "rear"):
        cal.append(Calibration(f"tires.damping_{w}_Ns_m", float(cfg[f"tires.damping_{w}_Ns_m"]),
                               par[f"tire_damping_{w}_Ns_m"]))
        cal.append(Calibration(f"tires.stiffness_scale_{w}", float(cfg[f"tires.stiffness_scale_{w}"]),
                               float(st.tires[w].stiffness / model_k[w]),
                               f"bench linearised stiffness {st.tires[w].stiffness:.4g} N/m over the model's "
                               f"{model_k[w]:.4g} N/m at its own static load"))
    modes = tuple({"frequency_hz": m["frequency_hz"], "damping_ratio": m["damping_ratio"],
                   "element": max(m["strain_energy"], key=m["strain_energy"].get)}
                  for m in st.modes() if m["frequency_hz"] < 200.0)
    operating = {"true_speed_kmh": v * 3.6, "logged_speed_kmh": v_log * 3.6, "tire_pressure_bar": pressure,
                 "rider_mass_kg": par["rider_mass_kg"], "road_class": rc, "gd_n0_m3": gd,
                 "wheel_frequency_hz": fw_true, "model_case": str(cfg.source),
                 "nonlinear_iterations": res.iterations}
    return Truth(tuple(named), tuple(cal), tuple(background), hop, modes, operating,
                 res.contact_loss_fraction, dict(par))


def write_bench_run(bench: BenchRun, path) -> tuple:
    """Write ``RUN.csv`` + ``RUN.toml`` (what ``freqscoot diagnose`` reads), ``RUN.truth.json`` and
    ``RUN.model.toml`` (the model case to compare with: ``freqscoot diagnose RUN.csv --config
    RUN.model.toml``).

    Extra triaxial/gyro axes become extra CSV columns (the reader ignores them with a note).
    Returns the four paths.
    """
    from ..cli import _write_csv

    out = Path(path)
    if out.suffix.lower() != ".csv":
        raise FreqscootError("path", str(out), "must end in .csv (RUN.toml and RUN.truth.json are written beside it)")
    side, truth, model = out.with_suffix(".toml"), out.with_suffix(".truth.json"), out.with_suffix(".model.toml")
    check_not_input("path", out, [])
    r = bench.run
    names = ["time_s", *r.channels, *bench.axes]
    _write_csv(out, names, [r.time_s, *r.channels.values(), *bench.axes.values()], "path")
    write_text(side, tomli_w.dumps(r.metadata))
    write_text(truth, json.dumps(bench.truth.to_dict(), indent=1))
    write_text(model, bench.config.to_toml())
    return out, side, truth, model
