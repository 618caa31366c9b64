"""Causes of a model-vs-measurement misfit: one detector + fitted extension per cause.

Every cause is a function ``fit(ctx, state) -> Candidate | None`` with the same
contract: starting from the current model ``state`` it fits its extension to the
measured spectrum in ``ctx`` (road level re-fitted each time) and returns the extended
state, the fitted parameters (SI units), the channels it explains, its frequency [Hz]
(or None) and the detector's evidence. ``None`` means the detector found nothing the
extension could act on. Whether a candidate is *accepted* is decided in
:mod:`freqscoot.diagnosis.acceptance` by an information criterion and a split-half check,
never here. The cause names are the JSON vocabulary.

============================  ==============================================================
cause                         extension (parameters)
============================  ==============================================================
``road_waviness``             road exponent w [-] (ISO 8608 Eq. 2 with w ≠ 2)
``road_cutoff``               smaller λ_min [m]: the road content above v/λ_min
``tire_enveloping``           Gaussian contact-patch filter ``exp(−(2π n a)²)``, a [m]
``unmodelled_mode``           added modal DOF: f_n [Hz], ζ [-], participation per channel [-]
``stiffness_mismatch``        ``tires.stiffness_scale_front`` or ``_rear`` [-]
``damping_mismatch``          ``tires.damping_front_Ns_m`` or ``_rear`` [N·s/m]
``periodic_excitation``       lines at k·f_w, f_w ≈ v/(πD) [Hz], variance per line [(m/s²)²]
``speed_mismatch``            speed [km/h] (moves the wheelbase ripple v/p, cut-off, level)
``sensor_noise``              white floor per channel [(m/s²)²/Hz]
============================  ==============================================================
"""

from __future__ import annotations

from .base import Candidate
from .calibration import fit_damping_mismatch, fit_speed_mismatch, fit_stiffness_mismatch
from .lines import fit_periodic_excitation
from .modes import fit_unmodelled_mode
from .road import fit_road_cutoff, fit_road_waviness, fit_tire_enveloping
from .sensor import MIN_NOISE_DENSITY, MIN_NOISE_RELATIVE, fit_sensor_noise, noise_floor_minimum

#: The causes in the order they are tried (the JSON vocabulary).
CAUSES = {
    "sensor_noise": fit_sensor_noise,
    "road_cutoff": fit_road_cutoff,
    "periodic_excitation": fit_periodic_excitation,
    "unmodelled_mode": fit_unmodelled_mode,
    "stiffness_mismatch": fit_stiffness_mismatch,
    "damping_mismatch": fit_damping_mismatch,
    "speed_mismatch": fit_speed_mismatch,
    "road_waviness": fit_road_waviness,
    "tire_enveloping": fit_tire_enveloping,
}

#: Each cause in words, for the report's findings table.
DESCRIPTIONS = {
    "road_waviness": "the residual tilts across the band: the road's PSD exponent w is not 2",
    "road_cutoff": "the data has road content above v/λ_min that the model leaves out (paper Section 4)",
    "tire_enveloping": "the data falls off faster than the model at short wavelengths: the tire's contact patch filters the road",
    "unmodelled_mode": "a resonance in the data that the model lacks (e.g. stem or frame bending)",
    "stiffness_mismatch": "a model wheel-hop peak at the wrong frequency: the tire stiffness differs",
    "damping_mismatch": "a model wheel-hop peak of the wrong height or width: the tire damping differs",
    "periodic_excitation": "narrow lines at the wheel rotation frequency v/(πD) and its harmonics (out-of-round wheel, motor cogging)",
    "speed_mismatch": "the wheelbase-filter ripple spacing does not match v/p at the logged speed",
    "sensor_noise": "a flat floor where the model keeps falling: sensor or acquisition noise",
}

__all__ = ["CAUSES", "DESCRIPTIONS", "Candidate", "MIN_NOISE_DENSITY", "MIN_NOISE_RELATIVE", "noise_floor_minimum"]
