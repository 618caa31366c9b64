"""Runs with known parameter values from the time-domain reference, to check the identification.

The reference (:func:`freqscoot.simulation.simulate`) synthesises the road as a harmonic sum
with deterministic amplitudes and random phases (paper Eqs. 3-4). The likelihood of
:mod:`.likelihood` is derived for a Gaussian road (ISO 8608's random process), whose
harmonics have Rayleigh-distributed amplitudes: ``gaussian=True`` draws those amplitudes
through the reference's own ``road_filter`` hook (a Rayleigh gain per harmonic with
E[gain²] = 1, so the PSD is unchanged).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import load_config
from ..measured import MeasuredRun
from ..model.assembly import POINTS
from ..simulation import simulate


def reference_run(case, truth: dict, seed: int, duration_s: float, fs: float = 2000.0, *,
                  gaussian: bool = True) -> MeasuredRun:
    """A reference run of ``case`` with ``truth`` (dotted path -> value) changed, logged at the case's operating point.

    Parameters
    ----------
    case : str, Path or Config
        The model case; its speed [km/h], tire pressure [bar] and rider mass [kg] are what
        the run's sidecar says, whatever ``truth`` sets.
    truth : dict
        The true values of the parameters that differ from the case.
    seed : int
        Seed of the road phases (and, with ``gaussian``, of the amplitudes: ``10_000 + seed``).
    duration_s, fs : float
        Record length [s] and sample rate [Hz]. At 500 Hz the reference's first-order hold
        attenuates the road near v/λ_min by 0.2-0.3 dB (a model error); at 2 kHz by < 0.05 dB.
    gaussian : bool
        Rayleigh harmonic amplitudes (a Gaussian road) instead of the reference's fixed ones.
    """
    base = load_config(case)
    rng = np.random.default_rng(10_000 + seed)
    gain = (lambda n: rng.rayleigh(math.sqrt(0.5), np.size(n))) if gaussian else None
    sim = simulate(base.replace(**truth), duration_s, fs, seed, road_filter=gain)
    return MeasuredRun(sim.time_s, fs, {k: sim.outputs[k] for k in POINTS}, float(base["speed_kmh"]),
                       float(base["tire_pressure_bar"]), float(base["rider_mass_kg"]),
                       {"truth": dict(truth), "seed": seed, "gaussian_road": gaussian}, {})
