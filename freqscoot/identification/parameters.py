"""Which model parameters can be freed, and their default bounds.

Any numeric parameter of the configuration schema (:data:`freqscoot.config.SCHEMA`) can
be identified by its dotted path, ``speed_kmh`` included. Bounds come, in this order,
from the user (``NAME=LO:HI``), from the calibration's plausible ranges
(:data:`freqscoot.model.calibrate.PLAUSIBLE`), from :data:`DEFAULTS` below, from the
diagnosis's calibration ranges (``diagnosis.causes.calibration.PARAMETERS``, factors of the
model value with their sources: the ankle damping, the rider's deck-interface factors), or — for a
parameter none of these covers — a factor of :data:`DEFAULT_FACTOR` either side of the
model's own value (assumption: the model is the right order of magnitude), always
inside the schema's validity range.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import SCHEMA, TEXT_KEYS, Config
from ..errors import MISSING, FreqscootError
from ..model.calibrate import PLAUSIBLE

#: Default bounds of parameters the calibration's PLAUSIBLE table does not give.
#: ``speed_kmh`` is relative to the logged (sidecar) speed: (lo, hi) factors.
DEFAULTS = {
    # Assumption: a logged speed within ±15 %: phone GPS speed is good to about 1 km/h
    # at 20 km/h (5 %); a display or hub-motor speed from the wheel's rotation is off by the
    # loaded rolling radius (a few %). Narrower bounds let the fit keep more of the band
    # (``identify.road_band_limit``).
    "speed_kmh": ("relative", 0.85, 1.15),
    # Adult body mass, about the 1st to 99th percentile of adults (NCD-RisC 2016 body-
    # mass data put the adult mean near 62-88 kg by country); plus clothing and a backpack.
    "rider_mass_kg": ("absolute", 40.0, 150.0),
    # The diagnosis's range (causes/calibration.py, frame_mismatch): assumption, axle-to-axle
    # distance of one scooter class ±7 % (the wheelbase ripple's spacing v/p moves with it
    # as with the speed, so the two are confounded: freed together, the data fix v/p).
    "wheelbase_m": ("relative", 0.93, 1.07),
}
#: Factor either side of the model value for parameters without a listed range [-].
DEFAULT_FACTOR = 2.0

#: ``--nuisance structural``: the parameters the diagnosis's calibration extensions fit
#: (``freqscoot.diagnosis.causes.calibration.PARAMETERS``: tire stiffness and damping, the
#: ankle, the frame's mass, pitch inertia, CoG and the wheelbase, attributed by mode energy)
#: plus the road exponent (its ``road_waviness`` extension). On a scooter the model is not,
#: these stand in for the structural differences; freed as nuisance and profiled out, the
#: confounding they carry enters the intervals of the parameters asked for. Their bounds are
#: the diagnosis's plausible ranges (its factors on the model value, with their sources);
#: the road exponent's: ISO 8608's w = 2 (paper Eq. 2) ± 1.5 (assumption: measured roads
#: depart from the single slope, Dodds & Robson 1973, J. Sound Vib. 31:175, fitted them with
#: two slopes; the schema allows 0.5-4).
STRUCTURAL = "structural"
ROAD_WAVINESS_BOUNDS = (1.5, 3.5)


def structural_nuisance(config: Config, exclude=()) -> list[str]:
    """``NAME=LO:HI`` specs of :data:`STRUCTURAL` present in ``config`` (less ``exclude``)."""
    import importlib

    table = importlib.import_module("freqscoot.diagnosis.causes.calibration").PARAMETERS
    out = []
    for rows in table.values():
        for path, _element, (f_lo, f_hi), _source in rows:
            try:
                v = float(config[path])          # given, derived from the rider's size, or a default factor
            except KeyError:
                continue
            if path in exclude or v <= 0:
                continue
            s = SCHEMA[path]
            lo = max(v * f_lo, s.lo * (1 + 1e-9) if s.lo_open else s.lo)
            out.append(f"{path}={lo!r}:{min(v * f_hi, s.hi)!r}")
    if "road_waviness" not in exclude:
        out.append(f"road_waviness={ROAD_WAVINESS_BOUNDS[0]!r}:{ROAD_WAVINESS_BOUNDS[1]!r}")
    return out


@dataclass(frozen=True)
class FreeParameter:
    """A parameter to identify: dotted ``path``, bounds ``lo``-``hi`` and ``unit`` (the schema's)."""

    path: str
    lo: float
    hi: float
    unit: str

    @property
    def width(self) -> float:
        return self.hi - self.lo


def _diagnosis_ranges() -> dict:
    """``{path: (lo, hi) factors of the model value}`` of the diagnosis's calibration parameters
    (:data:`freqscoot.diagnosis.causes.calibration.PARAMETERS`)."""
    import importlib

    table = importlib.import_module("freqscoot.diagnosis.causes.calibration").PARAMETERS
    return {path: rng for rows in table.values() for path, _e, rng, _s in rows}


def default_bounds(path: str, config: Config) -> tuple[float, float]:
    """Default (lo, hi) of ``path`` for ``config`` [unit of SCHEMA] (module docstring)."""
    s = SCHEMA[path]
    if path in PLAUSIBLE:
        lo, hi = PLAUSIBLE[path]
    elif path in DEFAULTS:
        kind, a, b = DEFAULTS[path]
        v = float(config[path])
        lo, hi = (a * v, b * v) if kind == "relative" else (a, b)
    elif path in _diagnosis_ranges():
        # The range the diagnosis scans the parameter over (with its source there): a fit of the
        # same parameter on the same run must not be boxed tighter by the command that follows it up.
        a, b = _diagnosis_ranges()[path]
        v = float(config[path])
        lo, hi = a * v, b * v
    else:
        v = float(config[path])
        if v <= 0:
            raise FreqscootError("free", path, f"has no default range (model value {v:g}); give NAME=LO:HI ({s.unit})")
        lo, hi = v / DEFAULT_FACTOR, v * DEFAULT_FACTOR
    return max(lo, s.lo), min(hi, s.hi)


def parse_free(spec: str, config: Config, field: str = "--free") -> FreeParameter:
    """``"NAME"`` or ``"NAME=LO:HI"`` -> :class:`FreeParameter`, checked against ``config``.

    Raises
    ------
    FreqscootError
        Unknown or non-numeric name, a parameter of an option the configuration does not
        have, malformed bounds, or bounds outside the schema's range or with LO >= HI.
    """
    name, _, rng = str(spec).partition("=")
    name = name.strip()
    if name not in SCHEMA or name in TEXT_KEYS:
        from ..config import not_numeric_path

        raise FreqscootError(field, name, not_numeric_path(name, road_class=False))
    try:
        config[name]                       # given, derived from the rider's size, or a default factor
    except KeyError:
        raise FreqscootError(field, name, "is a parameter of a design option this configuration does not have") from None
    s = SCHEMA[name]
    if rng:
        try:
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise FreqscootError(field, spec, "bounds must read NAME=LO:HI") from None
        lo_ok = lo > s.lo if s.lo_open else lo >= s.lo
        if not (lo < hi and lo_ok and hi <= s.hi):
            raise FreqscootError(field, spec, f"bounds must satisfy {s.lo:g} {'<' if s.lo_open else '<='} LO < HI "
                                 f"<= {s.hi:g} {s.unit}")
    else:
        lo, hi = default_bounds(name, config)
    return FreeParameter(name, float(lo), float(hi), s.unit)


def as_free(free, config: Config, *, allow_empty: bool = False, exclude=(), field: str = "--free") -> list[FreeParameter]:
    """Normalise ``free`` — a mapping path -> (lo, hi) or None, or a sequence of specs — to a list.

    The order is the user's; a parameter freed twice is an error. The spec ``"structural"``
    expands to :func:`structural_nuisance` (less ``exclude``, the parameters freed otherwise);
    ``field`` names the option in errors.
    """
    if isinstance(free, dict):
        specs = [p if b is None else f"{p}={float(b[0])!r}:{float(b[1])!r}" for p, b in free.items()]
    else:
        specs = []
        for s in ([free] if isinstance(free, str) else list(free)):
            specs += structural_nuisance(config, exclude) if str(s).strip() == STRUCTURAL else [s]
    if allow_empty and not specs:
        return []
    if not specs:
        raise FreqscootError(field, MISSING, "give at least one parameter to identify (--free NAME[=LO:HI])")
    out = [parse_free(s, config, field) for s in specs]
    seen = set()
    for p in out:
        if p.path in seen:
            raise FreqscootError(field, p.path, "is given twice")
        seen.add(p.path)
    return out
