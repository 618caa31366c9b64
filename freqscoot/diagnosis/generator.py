"""Synthetic "measured" runs with hidden effects, for testing the diagnosis.

A run is the time-domain reference simulation (:func:`freqscoot.simulation.simulate`)
of a paper case on a random ISO 8608 road, plus white accelerometer noise, plus the
hidden effect(s), all drawn from one seeded ``numpy.random.Generator``. The diagnosis
gets :attr:`SyntheticRun.run` (a :class:`~freqscoot.measured.MeasuredRun`) and
:attr:`SyntheticRun.config` (the model it should compare with); :attr:`SyntheticRun.truth`
is for grading only.

Base run (every seed)
---------------------
=====================  ======================================================  =====================================
quantity               range                                                   why
=====================  ======================================================  =====================================
case                   paper-2.5bar-23kmh or paper-1.5bar-17kmh                the paper's two operating points
speed                  14-25 km/h                                              e-scooter cruising speeds (EU limit 25)
rider mass             65-95 kg                                                adult riders
road class             A or B                                                  smooth urban asphalt (paper: A)
road λ_min (data)      0.02 m                                                  above 100 Hz at these speeds
model λ_min            0.02 m (except ``road_cutoff``)                         the model is complete in the band
accelerometer noise    50-300 µg/√Hz white, each channel                       MEMS (ADXL35x) to smartphone-grade IMU
=====================  ======================================================  =====================================

Hidden effects (one or more per run)
------------------------------------
The ranges are realistic (sources below) and are *not* widened to make the gains pass:
several effects move the full-band error by less than 3 dB (stiffness and damping
mismatches, lines, a mode at one channel), which is why the acceptance figure of the
non-road causes is the gain over the finding band (:mod:`freqscoot.diagnosis.diagnose`,
:data:`freqscoot.diagnosis.scoring.ROAD_CAUSES`). Even there a stiffness scale of
× 0.33-0.5 / × 2.0-2.8 leaves the error *before* — the ceiling of any gain — below 3 dB
on most seeds: the model's rear-wheel mode moves only as k_tire^0.16 (two thirds of its
strain energy is in the rider's deck impedance).

* ``sensor_noise``: a white floor of 0.2-0.9 mg/√Hz on 1-4 channels (the noisiest accelerometer
  classes, up to coarse quantisation: the plausible range of
  :mod:`freqscoot.diagnosis.causes.sensor`), on a quiet run — a lab drum whose excitation is
  scaled so the first chosen channel's floor lies 3-12 dB below its median PSD: on a road a
  plausible floor is 25-40 dB below the ride's PSDs and shows nowhere.
* ``road_cutoff``: the data has the full road spectrum (λ_min = 0.02 m); the model is
  handed λ_min with v/λ_min in 25-55 Hz (the paper's 0.1 m gives 47-64 Hz).
* ``periodic_excitation``: an out-of-round front or rear wheel, radial run-out
  0.5-2 mm at the first order (cheap solid tires, bent rims), order k amplitude × U(0.3, 1)/k, driving the vehicle
  through the model's own front (or rear) transfer function; f_w = v/(πD).
* ``unmodelled_mode``: a base-excited SDOF (stem/frame bending) at f_n 25-90 Hz
  (≥ 10 % from every model mode: nearer, it is a damping mismatch), ζ 0.02-0.06,
  participation 0.5-1 at the handlebar, and with probability ½ also 0.2-0.5 at the deck.
* ``stiffness_mismatch``: one tire's stiffness scale × 0.33-0.5 or × 2.0-2.8, inside the
  diagnosis's plausible range × 0.3-3 (:data:`freqscoot.diagnosis.causes.calibration.PARAMETERS`;
  a factor beyond it is refused as that cause by design, so drawing one would grade the
  range, not the fit).
* ``damping_mismatch``: one tire's radial damping × 4-9 (400-900 N·s/m, inside the plausible
  × 0.1-10; the model's
  100 N·s/m is an order-of-magnitude assumption, and the wheel modes are damped mostly elsewhere).
* ``speed_mismatch``: true speed = logged × (1 ± 0.10-0.20) (a wrong wheel-size
  setting of the speedometer, 8.5 vs 10 inch, is 18 %).
* ``road_waviness``: w in 1.2-1.5 or 2.6-3.0 (measured roads span 1.5-3.5, Andrén 2006).
* ``tire_enveloping``: Gaussian contact-patch σ a = 0.015-0.03 m (patch 6-12 cm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import tomli_w
from scipy.signal import bilinear, lfilter

from ..analysis import POINTS
from ..config import CASES, load_config
from ..errors import FreqscootError
from ..files import check_not_input, write_text
from ..measured.io import MeasuredRun
from ..model.assembly import OUTPUTS, assemble
from ..model.modes import mode_list
from ..model.response import frequency_response
from ..simulation import simulate
from .causes import CAUSES

#: Effects the generator can hide (the cause vocabulary).
EFFECTS = tuple(CAUSES)
_G = 9.80665


@dataclass(frozen=True, eq=False)
class SyntheticRun:
    run: MeasuredRun
    config: object          #: the model configuration handed to the diagnosis
    truth: tuple            #: for grading only: ({"cause", "frequency_hz", "channels", ...}, ...)


def _sdof_filter(fn: float, zeta: float, p: float, fs: float):
    """Digital ``1 + p·r²/(1 − r² + 2jζr)`` (bilinear, prewarped at f_n): numerator, denominator."""
    wn = 2 * fs * np.tan(np.pi * fn / fs)          # prewarp so the resonance lands on fn
    num = [(1 - p) / wn ** 2, 2 * zeta / wn, 1.0]
    den = [1 / wn ** 2, 2 * zeta / wn, 1.0]
    return bilinear(num, den, fs)


def _u(rng, lo, hi):
    return float(rng.uniform(lo, hi))


def hidden_effect_run(seed: int, effects=None, *, duration_s: float = 60.0, fs: float = 1000.0,
                      case: str | None = None) -> SyntheticRun:
    """A synthetic measured run with hidden effect(s) drawn from ``seed``.

    Parameters
    ----------
    seed : int
        Seed of the ``numpy.random.Generator`` that draws everything.
    effects : str, sequence of str or None
        Effect(s) to hide (names of :data:`EFFECTS`); ``"random"`` draws one; ``None`` or
        ``()`` hides nothing.
    duration_s, fs : float
        Record length [s] and sample rate [Hz].
    case : str, optional
        Paper case (default drawn from the seed).
    """
    rng = np.random.default_rng(seed)
    if effects == "random":
        effects = (EFFECTS[int(rng.integers(len(EFFECTS)))],)
    effects = () if effects is None else ((effects,) if isinstance(effects, str) else tuple(effects))
    for e in effects:
        if e not in EFFECTS:
            raise FreqscootError("effects", e, f"must be among {', '.join(EFFECTS)}")
    case = case or CASES[int(rng.integers(2))]
    speed = _u(rng, 14.0, 25.0)
    base = load_config(case).replace(speed_kmh=speed, rider_mass_kg=_u(rng, 65, 95), lambda_min_m=0.02)
    road_class = "AB"[int(rng.integers(2))]
    model_cfg = base
    data_cfg = base
    truth = []
    road_filter = None
    v = speed / 3.6
    modes = mode_list(assemble(base.flat()))
    wheel_hz = {m.label: m.frequency_hz for m in modes}

    for e in effects:
        t = {"cause": e, "frequency_hz": None, "channels": None}
        if e == "road_cutoff":
            fc = _u(rng, 25.0, 55.0)
            model_cfg = model_cfg.replace(lambda_min_m=v / fc)
            t.update(frequency_hz=fc, lambda_min_model_m=v / fc)
        elif e == "stiffness_mismatch":
            wheel = ("front", "rear")[int(rng.integers(2))]
            k = _u(rng, 0.33, 0.5) if rng.random() < 0.5 else _u(rng, 2.0, 2.8)
            path = f"tires.stiffness_scale_{wheel}"
            data_cfg = data_cfg.replace(**{path: base[path] * k})
            t.update(wheel=wheel, factor=k, frequency_hz=next(m.frequency_hz for m in mode_list(assemble(data_cfg.flat()))
                                                              if m.label == f"{wheel}_wheel"))
        elif e == "damping_mismatch":
            wheel = ("front", "rear")[int(rng.integers(2))]
            k = _u(rng, 4.0, 9.0)
            path = f"tires.damping_{wheel}_Ns_m"
            data_cfg = data_cfg.replace(**{path: base[path] * k})
            t.update(wheel=wheel, factor=k, frequency_hz=next(m.frequency_hz for m in mode_list(assemble(data_cfg.flat()))
                                                              if m.label == f"{wheel}_wheel"))
        elif e == "speed_mismatch":
            k = 1 + (1 if rng.random() < 0.5 else -1) * _u(rng, 0.10, 0.20)
            data_cfg = data_cfg.replace(speed_kmh=speed * k)
            t.update(true_speed_kmh=speed * k, frequency_hz=speed * k / 3.6 / base["wheelbase_m"])
        elif e == "road_waviness":
            w = _u(rng, 1.2, 1.5) if rng.random() < 0.5 else _u(rng, 2.6, 3.0)
            data_cfg = data_cfg.replace(road_waviness=w)
            t.update(waviness=w)
        elif e == "tire_enveloping":
            a = _u(rng, 0.015, 0.03)
            road_filter = (lambda n, a=a: np.exp(-0.5 * (2 * np.pi * n * a) ** 2))   # amplitude = sqrt(power)
            t.update(patch_sigma_m=a)
        truth.append(t)

    sim_seed = int(rng.integers(2 ** 31))
    res = simulate(data_cfg, duration_s, fs, sim_seed, road_class=road_class, road_filter=road_filter)
    n = res.time_s.size
    ch = {p: np.array(res.outputs[p], dtype=float) for p in POINTS}
    t_s = res.time_s

    for t in truth:
        e = t["cause"]
        if e == "periodic_excitation":
            wheel = int(rng.integers(2))
            fw = v / (np.pi * base["wheel_diameter_m"])
            orders = np.arange(1, int(0.4 * fs / fw) + 1)
            runout = 1e-3 * _u(rng, 0.5, 2.0)                      # first-order radial run-out [m]
            amp = runout * rng.uniform(0.3, 1.0, orders.size) / orders
            amp[0] = runout
            phase = rng.uniform(0, 2 * np.pi, orders.size)
            for p, x in wheel_lines(data_cfg, fw, amp, phase, wheel, t_s).items():
                ch[p] = ch[p] + x
            t.update(frequency_hz=float(fw), wheel=("front", "rear")[wheel], channels=list(POINTS))
        elif e == "unmodelled_mode":
            for _ in range(100):
                fn = float(np.exp(rng.uniform(np.log(25.0), np.log(90.0))))
                if all(abs(fn / f - 1) >= 0.10 for f in wheel_hz.values()):
                    break
            zeta = _u(rng, 0.02, 0.06)
            part = {"handlebar": _u(rng, 0.5, 1.0)}
            if rng.random() < 0.5:
                part["deck"] = _u(rng, 0.2, 0.5)
            for p, pp in part.items():
                b, a = _sdof_filter(fn, zeta, pp, fs)
                ch[p] = lfilter(b, a, ch[p])
            t.update(frequency_hz=fn, damping_ratio=zeta, participation=part, channels=list(part))

    noise_rng = np.random.default_rng(int(rng.integers(2 ** 31)))
    for t in truth:
        if t["cause"] == "sensor_noise":
            from ..analysis import psd as model_psd
            fb = np.linspace(1.0, min(100.0, 0.4 * fs), 200)
            ref = model_psd(data_cfg, fb, road_class=road_class, outputs=POINTS)
            k = int(rng.integers(1, len(POINTS) + 1))
            chosen = [POINTS[i] for i in sorted(rng.choice(len(POINTS), size=k, replace=False))]
            # A plausible floor (0.2-0.9 mg/√Hz, the noisiest accelerometer classes up to coarse
            # quantisation; freqscoot.diagnosis.causes.sensor) is 25-40 dB below a ride's PSDs,
            # so it can only show on a quiet run: a lab drum at low excitation. The excitation
            # is scaled so the first chosen channel's floor lies 3-12 dB below its median PSD.
            dens = {p: float(np.exp(rng.uniform(np.log(0.2e-3), np.log(0.9e-3)))) * _G for p in chosen}
            gain = np.sqrt(dens[chosen[0]] ** 2 * 10 ** (_u(rng, 3.0, 12.0) / 10) / float(np.median(ref[chosen[0]])))
            for p in POINTS:
                ch[p] = ch[p] * gain
            floors = {}
            for p in chosen:
                floors[p] = dens[p] ** 2
                ch[p] = ch[p] + noise_rng.normal(0.0, np.sqrt(floors[p] * fs / 2), n)
            t.update(channels=chosen, floor_m2_s4_per_hz=floors, excitation_scale=float(gain))
    for p in POINTS:
        density = _u(rng, 50e-6, 300e-6) * _G                  # m/s²/√Hz
        ch[p] = ch[p] + noise_rng.normal(0.0, density * np.sqrt(fs / 2), n)

    for p in POINTS:
        ch[p] = ch[p] - ch[p].mean()
        ch[p].setflags(write=False)
    t_s = t_s.copy()
    t_s.setflags(write=False)
    meta = {"speed_kmh": speed, "tire_pressure_bar": float(base["tire_pressure_bar"]),
            "rider_mass_kg": float(base["rider_mass_kg"]), "sample_rate_hz": fs, "case": case}
    run = MeasuredRun(t_s, fs, ch, speed, float(base["tire_pressure_bar"]), float(base["rider_mass_kg"]),
                      meta, {}, ())
    return SyntheticRun(run, model_cfg, tuple(truth))


def write_run(synthetic: SyntheticRun, path) -> tuple:
    """Write a synthetic run as ``RUN.csv`` + ``RUN.toml`` (the ``freqscoot simulate`` layout)."""
    from pathlib import Path

    from ..cli import _write_csv

    out = Path(path)
    if out.suffix.lower() != ".csv":
        raise FreqscootError("path", str(out), "must end in .csv")
    side = out.with_suffix(".toml")
    check_not_input("path", out, [])
    r = synthetic.run
    _write_csv(out, ["time_s", *r.channels], [r.time_s] + list(r.channels.values()), "path")
    write_text(side, tomli_w.dumps(r.metadata))
    return out, side


def wheel_lines(cfg, fw_hz: float, amplitude_m, phase_rad, wheel: int, time_s) -> dict:
    """Accelerations [m/s²] at the four points of a wheel's radial run-out harmonics.

    Order k (k = 1…len(amplitude_m)) of the run-out, amplitude ``amplitude_m[k−1]`` [m] and
    phase ``phase_rad[k−1]``, is a road input at ``k·fw_hz`` [Hz] under the front
    (``wheel`` 0) or rear (1) tire, passed through the model's own transfer function
    (:func:`freqscoot.model.response.frequency_response`). Returns {point: (n,)}.
    """
    amp = np.asarray(amplitude_m, dtype=float)
    fk = np.arange(1, amp.size + 1) * fw_hz
    H = frequency_response(assemble(cfg.flat()), fk, [OUTPUTS.index(p) for p in POINTS])[:, :, wheel]
    e = np.exp(2j * np.pi * np.outer(fk, time_s))
    return {p: ((H[:, j] * amp * np.exp(1j * np.asarray(phase_rad)))[:, None] * e).real.sum(axis=0)
            for j, p in enumerate(POINTS)}


def _as_run(outputs: dict, time_s, fs: float, cfg, case: str, rng, densities: dict | None = None) -> MeasuredRun:
    """Channels of a simulation + white accelerometer noise (``densities`` {point: [m/s²/√Hz]},
    default drawn 50-300 µg/√Hz per channel) as a MeasuredRun."""
    ch = {}
    for p in POINTS:
        density = _u(rng, 50e-6, 300e-6) * _G if densities is None else densities[p]
        x = np.array(outputs[p], dtype=float) + rng.normal(0.0, density * np.sqrt(fs / 2), len(time_s))
        x -= x.mean()
        x.setflags(write=False)
        ch[p] = x
    meta = {"speed_kmh": float(cfg["speed_kmh"]), "tire_pressure_bar": float(cfg["tire_pressure_bar"]),
            "rider_mass_kg": float(cfg["rider_mass_kg"]), "sample_rate_hz": fs, "case": case}
    return MeasuredRun(np.asarray(time_s).copy(), fs, ch, meta["speed_kmh"], meta["tire_pressure_bar"],
                       meta["rider_mass_kg"], meta, {}, ())


def paper_case_run(kind: str, seed: int = 0, *, duration_s: float = 60.0, fs: float = 1000.0) -> SyntheticRun:
    """The paper's own discrepancies (Section 4) as synthetic runs.

    ``kind="road_cutoff"``: paper-2.5bar-23kmh data with the full road spectrum
    (λ_min = 0.02 m) against the model with the paper's λ_min = 0.1 m (cut-off 64 Hz).
    ``kind="rear_wheel_45hz"``: paper-1.5bar-17kmh data whose rear-wheel mode sits at
    45 Hz (rear stiffness scale calibrated to 45 Hz, :func:`freqscoot.model.calibrate.calibrate`) against the
    model as shipped (≈ 50 Hz).
    """
    from ..model.calibrate import calibrate
    from ..paper import road_cutoff_hz

    rng = np.random.default_rng(seed)
    if kind == "road_cutoff":
        case = CASES[0]
        model_cfg = load_config(case)
        data_cfg = model_cfg.replace(lambda_min_m=0.02)
        truth = ({"cause": "road_cutoff", "frequency_hz": road_cutoff_hz(model_cfg), "channels": list(POINTS)},)
    elif kind == "rear_wheel_45hz":
        case = CASES[1]
        model_cfg = load_config(case).replace(lambda_min_m=0.02)
        cal = calibrate(model_cfg, {"rear_wheel": 45.0}, {"tires.stiffness_scale_rear": (0.2, 1.0)})
        data_cfg = cal.config
        truth = ({"cause": "stiffness_mismatch", "frequency_hz": cal.achieved["rear_wheel"], "wheel": "rear",
                  "factor": data_cfg["tires.stiffness_scale_rear"], "channels": None},)
    else:
        raise FreqscootError("kind", kind, "must be 'road_cutoff' or 'rear_wheel_45hz'")
    res = simulate(data_cfg, duration_s, fs, int(rng.integers(2 ** 31)), road_class="A")
    return SyntheticRun(_as_run(res.outputs, res.time_s, fs, data_cfg, case, rng), model_cfg, truth)


def one_scooter_rides(seed: int, speeds_kmh, road_classes, *, mode_hz: float | None = None,
                      mode_damping: float = 0.03, mode_participation: float = 0.8, duration_s: float = 40.0,
                      fs: float = 1000.0, case: str = CASES[0], lambda_min_m: float = 0.02,
                      runout_m: float | None = None, wheel: str = "front") -> list:
    """Rides of one scooter at several speeds (issue #9 item 5): the time-domain reference of
    ``case`` at each speed on its own ISO 8608 road, with the same added handlebar mode in
    every ride (a fixed-frequency effect: a stem bending mode at ``mode_hz`` [Hz], damping
    ratio ``mode_damping`` [-], participation ``mode_participation`` [-], as the
    ``unmodelled_mode`` effect of :func:`hidden_effect_run`) and white accelerometer noise
    of one density per channel for all rides (the same sensors; drawn 50-300 µg/√Hz).

    The data's road extends to ``lambda_min_m`` [m] (default 0.02 m: beyond the band); the
    returned ``config`` of each ride is ``case`` at the ride's speed, unchanged otherwise
    (its own λ_min). ``truth`` lists the mode and the lines if any.

    ``runout_m`` [m]: an out-of-round ``wheel`` ("front" or "rear") with this first-order
    radial run-out, order k × U(0.3, 1)/k (as the ``periodic_excitation`` effect of
    :func:`hidden_effect_run`), the same wheel in every ride: lines at k·v/(πD) that move
    with each ride's speed (a speed-scaled effect).
    """
    rng = np.random.default_rng(seed)
    densities = {p: _u(rng, 50e-6, 300e-6) * _G for p in POINTS}
    base = load_config(case)
    n_orders = int(0.4 * fs / (min(speeds_kmh) / 3.6 / (np.pi * base["wheel_diameter_m"])))
    amp = None
    if runout_m is not None:
        amp = runout_m * rng.uniform(0.3, 1.0, n_orders) / np.arange(1, n_orders + 1)
        amp[0] = runout_m
        phase = rng.uniform(0, 2 * np.pi, n_orders)
    out = []
    for v, cls in zip(speeds_kmh, road_classes):
        cfg = base.replace(speed_kmh=float(v))
        res = simulate(cfg.replace(lambda_min_m=lambda_min_m), duration_s, fs, int(rng.integers(2 ** 31)), road_class=cls)
        outputs = {p: np.asarray(res.outputs[p], dtype=float) for p in POINTS}
        truth = ()
        if amp is not None:
            fw = float(v) / 3.6 / (np.pi * base["wheel_diameter_m"])
            k = int(0.4 * fs / fw)
            for p, x in wheel_lines(cfg, fw, amp[:k], phase[:k], ("front", "rear").index(wheel), res.time_s).items():
                outputs[p] = outputs[p] + x
            truth += ({"cause": "periodic_excitation", "frequency_hz": fw, "wheel": wheel,
                       "wheel_diameter_m": float(base["wheel_diameter_m"]), "channels": list(POINTS)},)
        if mode_hz is not None:
            b, a = _sdof_filter(mode_hz, mode_damping, mode_participation, fs)
            outputs["handlebar"] = lfilter(b, a, outputs["handlebar"])
            truth += ({"cause": "unmodelled_mode", "frequency_hz": float(mode_hz), "damping_ratio": mode_damping,
                      "participation": {"handlebar": mode_participation}, "channels": ["handlebar"]},)
        out.append(SyntheticRun(_as_run(outputs, res.time_s, fs, cfg, case, rng, densities), cfg, truth))
    return out
