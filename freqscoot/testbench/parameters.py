"""Parameters of the test-bench scooter, rider and sensors: ranges, sources, per-seed draws.

Every parameter is drawn uniformly from its range by a seeded ``numpy.random.Generator``
(one stream for the scooter, independent of the streams of the road, the effects and the
noise, so switching an effect on leaves the scooter and the road unchanged). The table
below is :data:`RANGES`; ``source`` says where the range comes from, or "assumption: why".

All values SI: [kg], [m], [N/m], [N·s/m], [N·m/rad], [Hz], [-].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import FreqscootError, check_finite


@dataclass(frozen=True)
class Range:
    """One drawn parameter: uniform on [lo, hi] in ``unit``, with its source."""

    lo: float
    hi: float
    unit: str
    source: str


_WINTER = ("Winter 2009, Biomechanics and Motor Control of Human Movement, 4th ed., Table 4.1 "
           "(Dempster segment masses: hand 0.006 M, forearm 0.016 M, upper arm 0.028 M per side)")
_MG1998 = ("Matsumoto & Griffin 1998, J. Sound Vib. 212:85-107 (standing apparent mass: principal "
           "resonance about 5-6 Hz in normal standing, a second, lower peak near 10-14 Hz; broad, "
           "i.e. heavily damped); values of the two branches are an assumption inside those features")

#: The drawn parameters. Keys are the names used in :class:`BenchParameters` and in ``overrides``.
RANGES: dict[str, Range] = {
    # --- operating point the bench adds (the logged one comes from bench_run's arguments)
    "rider_mass_kg": Range(60.0, 100.0, "kg", "adult riders (the paper's model is normalised to M)"),
    # --- frame geometry (x forward from the rear axle)
    "wheelbase_m": Range(0.78, 0.82, "m",
                         "assumption: within ±2.5 % of the paper's 0.8 m (a larger difference moves the "
                         "wheelbase ripple v/p like a speed error; override to try it)"),
    "tire_radius_m": Range(0.104, 0.112, "m", "8.5-9 inch pneumatic scooter tires (outer diameter 208-224 mm)"),
    "tire_section_width_m": Range(0.045, 0.055, "m", "8.5 x 2 inch tires (section 2 inch = 51 mm)"),
    "frame_mass_kg": Range(6.0, 9.0, "kg", "assumption: 12-16 kg e-scooters (e.g. 12.5 kg Xiaomi M365 class) "
                           "minus wheels, deck and handlebar nodes"),
    "frame_cg_frac": Range(0.55, 0.72, "-", "assumption: battery under the deck, stem forward (paper: 0.536/0.8 = 0.67)"),
    "frame_radius_of_gyration_m": Range(0.28, 0.36, "m",
                                        "assumption: paper's 1.11 kg·m² on 10 kg is 0.33 m"),
    "deck_start_m": Range(0.08, 0.14, "m", "assumption: deck begins just ahead of the rear fender"),
    "deck_end_m": Range(0.52, 0.62, "m", "assumption: deck ends at the steering-head junction"),
    "feet_rear_m": Range(0.14, 0.22, "m", "assumption: rear foot near the deck's rear third"),
    "feet_front_m": Range(0.34, 0.48, "m", "assumption: front foot ahead of the deck centre"),
    "front_foot_load_frac": Range(0.45, 0.65, "-", "assumption: most weight on the front foot when riding"),
    "handlebar_x_frac": Range(0.86, 0.94, "-", "paper 0.72/0.8 = 0.9: the raked stem puts the bar behind the axle"),
    "handlebar_height_m": Range(0.95, 1.10, "m", "assumption: handlebar height of adult scooters"),
    "steer_rake_rad": Range(np.deg2rad(12.0), np.deg2rad(22.0), "rad", "assumption: scooter steering-axis rake 12-22°"),
    # --- wheels on stiff hub joints; the rear one holds the hub motor
    "wheel_front_mass_kg": Range(0.8, 1.5, "kg", "assumption: 8.5 inch wheel with tire and disc"),
    "wheel_rear_mass_kg": Range(2.0, 3.5, "kg", "assumption: 250-350 W hub motor with tire"),
    "hub_joint_stiffness_N_m": Range(3e6, 8e6, "N/m",
                                     "assumption: axle clamp, fork end and bearings in series (joint mode 150-300 Hz)"),
    "hub_joint_damping_ratio": Range(0.02, 0.05, "-", "assumption: bolted joint"),
    # --- flexible frame: lumped deck-centre and handlebar nodes on bending springs
    "deck_node_mass_kg": Range(0.6, 1.4, "kg", "assumption: deck plate share that moves in its first bending mode"),
    "handlebar_node_mass_kg": Range(1.0, 2.0, "kg", "assumption: bar, grips, display and upper stem"),
    "deck_bending_hz": Range(300.0, 450.0, "Hz",
                             "assumption: stiff aluminium deck node alone; loaded by the rider's feet its "
                             "first bending lands at 120-180 Hz, above the analysed band unless the "
                             "`unmodelled_mode` effect softens it"),
    "stem_bending_hz": Range(150.0, 250.0, "Hz", "assumption: as the deck; the folding joint softens it "
                             "under `unmodelled_mode`"),
    "frame_damping_ratio": Range(0.01, 0.04, "-", "assumption: bolted/welded aluminium structure"),
    # --- tires: F = K·δ^n (between the membrane limit n = 1 and Hertz contact n = 1.5)
    "tire_exponent": Range(1.1, 1.4, "-", "membrane (load = pressure × area ∝ δ, n = 1) to Hertz (n = 1.5) limits"),
    "tire_stiffness_factor_front": Range(0.8, 1.25, "-",
                                         "tire-to-tire spread about the paper's Table 1 stiffness at the bench's "
                                         "static load (assumption: ±25 %)"),
    "tire_stiffness_factor_rear": Range(0.8, 1.25, "-", "as front"),
    "tire_damping_front_Ns_m": Range(60.0, 200.0, "N·s/m",
                                     "the model's 100 N·s/m is an order-of-magnitude bicycle-tire value; the issue's "
                                     "test scooter had 80"),
    "tire_damping_rear_Ns_m": Range(60.0, 200.0, "N·s/m", "as front"),
    # --- rider: parallel two-branch apparent mass on the two feet (not the paper's series model)
    "rider_feet_mass_frac": Range(0.01, 0.03, "-", "assumption: shoes and the part of the feet that moves with the "
                                  "deck (Winter 2009 Table 4.1: foot 0.0145 M per side); the legs are in branch 2"),
    "rider_branch1_frac": Range(0.40, 0.55, "-", _MG1998),
    "rider_branch1_hz": Range(4.5, 6.5, "Hz", _MG1998),
    "rider_branch1_zeta": Range(0.30, 0.50, "-", _MG1998),
    "rider_branch2_hz": Range(13.0, 18.0, "Hz", _MG1998),
    "rider_branch2_zeta": Range(0.06, 0.15, "-", "assumption: lightly damped like the paper's tuned lower body "
                                "(ζ_A = 3.99·M/(2·√(4390·M·0.554·M)) = 0.04), which its measured rear-wheel peak needs"),
    "rider_cg_height_m": Range(0.85, 1.05, "m", "Winter 2009: whole-body CoM at about 0.55 of stature above the floor"),
    "ankle_stiffness_Nm_rad": Range(1500.0, 4000.0, "N·m/rad",
                                    "Rapoport et al. 2003, J. Biomech. Eng. 125:507 (the paper's ankle source, 2550)"),
    "ankle_damping_Nms_rad": Range(15.0, 60.0, "N·m·s/rad", "assumption: around the paper's 20"),
    "shoulder_lever_m": Range(0.10, 0.25, "m", "assumption: shoulders ahead of the ankles when holding the bar"),
    "handlebar_load_frac": Range(0.02, 0.08, "-", "assumption: around the paper's 0.05"),
    # --- hand-arm chain: bar -(palm tissue)- hands -(wrist/forearm)- arms -(shoulder)- upper body
    "grip_hz": Range(20.0, 45.0, "Hz", "assumption: hand-tissue resonance of the hand mass on the palm, tens of Hz "
                     "(the order of ISO 10068:2012's z_h driving-point models)"),
    "grip_zeta": Range(0.25, 0.5, "-", "assumption: soft tissue"),
    "forearm_hz": Range(4.0, 10.0, "Hz", "assumption: arm resonance of a few Hz (ISO 10068:2012, z_h)"),
    "forearm_zeta": Range(0.3, 0.6, "-", "assumption: soft tissue"),
    "shoulder_stiffness_N_m": Range(2000.0, 6000.0, "N/m", "assumption: around the paper's k_D = 2000"),
    "shoulder_damping_Ns_m": Range(80.0, 250.0, "N·s/m", "assumption: around the paper's c_D = 125"),
    # --- accelerometer (every channel its own draw)
    "noise_density_g": Range(20e-6, 80e-6, "g/√Hz", "MEMS data sheets: ADXL355 22.5 µg/√Hz, ADXL356 80 µg/√Hz"),
    "mount_hz": Range(1500.0, 5000.0, "Hz", "adhesive/screw mounts (accelerometer mounting guides: kHz range)"),
    "mount_zeta": Range(0.03, 0.1, "-", "assumption: adhesive layer"),
    "cross_axis": Range(0.0, 0.02, "-", "MEMS data sheets: cross-axis sensitivity ±1-2 %"),
    "mount_tilt_rad": Range(0.0, np.deg2rad(3.0), "rad", "assumption: mounting by eye, within 3°"),
    "antialias_frac": Range(0.30, 0.42, "-", "assumption: anti-alias corner 0.30-0.42 × fs (DAQ or digital filter)"),
    "adc_bits": Range(16.0, 20.0, "bit", "16-bit (ADXL345 class) to 20-bit (ADXL355) converters"),
    "range_g": Range(4.0, 8.0, "g", "assumption: ±4-8 g full scale"),
    # --- rider motion that is always there (the `rider_input` / `orientation_leak` effects enlarge it)
    "steer_rms_rad": Range(np.deg2rad(0.1), np.deg2rad(0.4), "rad", "assumption: steering corrections when riding straight"),
    "speed_fluctuation_rms_m_s": Range(0.02, 0.08, "m/s", "assumption: motor speed control"),
}

#: Sensor locations, in :data:`freqscoot.measured.io.LOCATIONS` order.
SENSORS = ("front_hub", "rear_hub", "deck", "handlebar")
#: Parameters drawn once per sensor.
PER_SENSOR = ("noise_density_g", "mount_hz", "mount_zeta", "cross_axis", "mount_tilt_rad", "antialias_frac")


def draw_parameters(rng: np.random.Generator, overrides: dict | None = None) -> dict:
    """Draw one bench scooter: every :data:`RANGES` entry uniformly, per-sensor ones per sensor.

    Parameters
    ----------
    rng : numpy.random.Generator
        The scooter's own stream.
    overrides : dict, optional
        Fixed values for any :data:`RANGES` key (per-sensor keys as ``"noise_density_g.deck"``
        or the bare key for all sensors), in the key's unit.

    Returns
    -------
    dict
        Name -> value; per-sensor values under ``"<key>.<sensor>"``.
    """
    par = {}
    for name, r in RANGES.items():
        if name in PER_SENSOR:
            for s in SENSORS:
                par[f"{name}.{s}"] = float(rng.uniform(r.lo, r.hi))
        else:
            par[name] = float(rng.uniform(r.lo, r.hi))
    par["adc_bits"] = float(round(par["adc_bits"]))
    for key, value in (overrides or {}).items():
        base = key.split(".")[0]
        if base not in RANGES:
            raise FreqscootError("overrides", key, f"must be a bench parameter ({', '.join(RANGES)})")
        value = check_finite(f"overrides[{key!r}]", value)
        if base in PER_SENSOR and "." not in key:
            for s in SENSORS:
                par[f"{key}.{s}"] = value
        else:
            par[key] = value
    return par
