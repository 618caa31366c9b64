"""Fit unknown parameters, inside physical bounds, to target eigenfrequencies.

Least squares (``scipy.optimize.least_squares``, trust-region reflective) on the
relative frequency errors ``f_model/f_target − 1`` of the labelled modes, with the free
parameters mapped to [0, 1] inside their bounds so that the trust region sees all of
them on one scale. Targets that the bounds cannot reach are reported, not forced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..config import SCHEMA, TEXT_KEYS, Config, load_config, not_numeric_path
from ..errors import MISSING, FreqscootError
from .assembly import assemble
from .modes import mode_list

#: Plausible ranges for the parameters the paper does not give [unit of SCHEMA],
#: used when ``--free NAME`` comes without explicit bounds. Narrower than SCHEMA's
#: validity ranges: a calibration must not buy a frequency with an implausible value.
PLAUSIBLE = {
    "frame.mass_kg": (7.0, 20.0),               # kick e-scooters: 10-25 kg incl. wheels
    "frame.pitch_inertia_kgm2": (0.3, 3.0),     # 7-20 kg spread over 0.8-1.2 m
    "frame.cg_x_m": (0.25, 0.60),               # within the middle 2/3 of a 0.8 m wheelbase
    "frame.deck_x_m": (0.15, 0.50),             # the deck spans the rear 2/3 of the wheelbase
    "frame.handlebar_x_m": (0.60, 0.80),
    "rider.ankle_stiffness_Nm_rad": (300.0, 3000.0),  # both ankles, 10²-10³ N·m/rad each [24]
    "rider.pitch_inertia_kgm2": (1.5, 6.0),     # 0.554·M·(0.2-0.3 m)², M = 60-100 kg
    "rider.handlebar_load_fraction": (0.0, 0.2),
    "tires.damping_front_Ns_m": (20.0, 500.0),
    "tires.damping_rear_Ns_m": (20.0, 500.0),
    "hand_arm.hand_mass_kg": (0.3, 3.0),
    "tires.stiffness_scale_front": (0.5, 2.0),
    "tires.stiffness_scale_rear": (0.5, 2.0),
}

#: A target is reported as met when within this relative error.
TOLERANCE = 0.02


@dataclass(frozen=True)
class CalibrationResult:
    config: Config
    targets: dict        #: label -> target frequency [Hz]
    achieved: dict       #: label -> model frequency [Hz] (None if the label is absent)
    free: dict           #: path -> calibrated value
    bounds: dict         #: path -> (lo, hi)
    met: dict            #: label -> bool (within TOLERANCE)
    message: str

    @property
    def success(self) -> bool:
        return all(self.met.values())


def parse_free(spec: str, field: str = "free") -> tuple[str, tuple[float, float]]:
    """``"NAME"`` or ``"NAME=LO:HI"`` -> (path, (lo, hi)); errors name ``field`` (the CLI: ``--free``)
    and, for an unknown name, the nearest parameter path."""
    name, _, rng = spec.partition("=")
    name = name.strip()
    if name in TEXT_KEYS:
        raise FreqscootError(field, name, "is not numeric; give a numeric parameter path, e.g. frame.mass_kg")
    if name not in SCHEMA:
        raise FreqscootError(field, name, not_numeric_path(name))
    if rng:
        try:
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise FreqscootError(field, spec, "bounds must read NAME=LO:HI") from None
    elif name in PLAUSIBLE:
        lo, hi = PLAUSIBLE[name]
    else:
        raise FreqscootError(field, name, f"has no default plausible range; give NAME=LO:HI ({SCHEMA[name].unit})")
    s = SCHEMA[name]
    if not (lo < hi) or lo < s.lo or hi > s.hi:
        raise FreqscootError(field, spec, f"bounds must satisfy {s.lo:g} <= LO < HI <= {s.hi:g} {s.unit}")
    return name, (lo, hi)


def parse_target(spec: str, field: str = "target") -> tuple[str, float]:
    """``"label=Hz"`` -> (label, frequency); errors name ``field`` (the CLI: ``--target``)."""
    label, _, val = spec.partition("=")
    try:
        f = float(val)
    except ValueError:
        raise FreqscootError(field, spec, "must read LABEL=HZ, e.g. pitch=4.5") from None
    if not np.isfinite(f) or f <= 0:
        raise FreqscootError(field, spec, "frequency must be > 0 Hz")
    return label.strip(), f


def mode_frequencies(cfg: Config) -> dict:
    """label -> frequency [Hz] of one configuration."""
    return {m.character: m.frequency_hz for m in mode_list(assemble(cfg.flat()))}


def calibrate(config, targets: dict, free: dict) -> CalibrationResult:
    """Fit ``free`` parameters (path -> (lo, hi)) so labelled modes hit ``targets`` [Hz].

    Raises
    ------
    FreqscootError
        No free parameter, no target, or a target label the model does not have.
    """
    cfg = load_config(config)
    if not free:
        raise FreqscootError("free", MISSING, "give at least one parameter to fit (--free NAME)")
    if not targets:
        raise FreqscootError("target", MISSING, "give at least one target (--target LABEL=HZ)")
    labels0 = mode_frequencies(cfg)
    for label in targets:
        if label not in labels0:
            raise FreqscootError("target", label, f"must be a mode label of this model: {', '.join(labels0)}")
    paths = list(free)
    lo = np.array([free[p][0] for p in paths])
    hi = np.array([free[p][1] for p in paths])
    x0 = np.clip((np.array([cfg[p] for p in paths], dtype=float) - lo) / (hi - lo), 0.0, 1.0)

    def to_cfg(x):
        return cfg.replace(**{p: float(v) for p, v in zip(paths, lo + x * (hi - lo))})

    def residual(x):
        got = mode_frequencies(to_cfg(x))
        # A lost label (modes swapped their energy) is a large, finite penalty.
        return np.array([got[k] / f - 1.0 if k in got else 1.0 for k, f in targets.items()])

    best = None
    # Two starts (the current values and the box centre): mode labels can swap, which
    # makes the residual piecewise smooth; the better of two local fits is kept.
    for start in (x0, np.full_like(x0, 0.5)):
        sol = least_squares(residual, start, bounds=(0.0, 1.0), diff_step=1e-4, xtol=1e-10, ftol=1e-10)
        if best is None or sol.cost < best.cost:
            best = sol
    out = to_cfg(best.x)
    got = mode_frequencies(out)
    achieved = {k: got.get(k) for k in targets}
    met = {k: (v is not None and abs(v / targets[k] - 1) <= TOLERANCE) for k, v in achieved.items()}
    at_bound = [p for p, x in zip(paths, best.x) if x < 1e-6 or x > 1 - 1e-6]
    msg = f"all targets met (within {100 * TOLERANCE:g} %)" if all(met.values()) else (
        "not met: " + ", ".join(f"{k} {achieved[k]:.2f} Hz vs {targets[k]:g} Hz" for k in targets if not met[k]))
    if at_bound:
        msg += "; at a bound: " + ", ".join(at_bound)
    return CalibrationResult(out, dict(targets), achieved, {p: float(out[p]) for p in paths},
                             dict(free), met, msg)
