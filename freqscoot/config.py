"""Configurations: the shipped paper cases, TOML files, validation and the parameter table.

A configuration is a nested mapping with the schema of :data:`SCHEMA`. Every
parameter carries its unit, its physical bounds and the source of the shipped value
(paper table, literature, calibration or "assumption: why"), so the report and
``freqscoot config show`` can print an auditable parameter table.

Dotted paths (``"frame.mass_kg"``) address parameters for sweeps and calibration.
"""

from __future__ import annotations

import copy
import difflib
import functools
import json
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Iterator, Mapping

import tomli_w

from .errors import MISSING, FreqscootError


@dataclass(frozen=True)
class Param:
    """One configuration parameter: unit, allowed range and the source of its value."""

    unit: str
    lo: float
    hi: float
    source: str
    description: str
    lo_open: bool = False  # True: value must be > lo (not >=)


def _p(unit, lo, hi, source, description, lo_open=False):
    return Param(unit, lo, hi, source, description, lo_open)


_INF = math.inf

#: Parameter schema: dotted path -> Param. Top-level keys are the interface contract.
SCHEMA: dict[str, Param] = {
    "speed_kmh": _p("km/h", 0, 200, "paper Section 4: ≈23 km/h (2.5 bar), ≈17 km/h (1.5 bar)",
                    "forward speed", lo_open=True),
    "tire_pressure_bar": _p("bar", 0, 20, "paper Table 1 (measured at 1.5, 2.0, 2.5 bar); other pressures "
                            "need a [tires.law] that covers them", "inflation pressure, front and rear"),
    "rider_mass_kg": _p("kg", 20, 200, "assumption: 80 kg, average adult; the paper's rider "
                        "is ≈90 % of the system mass (Section 1)", "rider mass M (paper Table 2)",
                        lo_open=True),
    "wheelbase_m": _p("m", 0.3, 2.0, "paper Eq. 3: wheelbase filter v/p ≈ 8 Hz at ≈23 km/h "
                      "→ p ≈ 0.80 m", "wheelbase p"),
    "wheel_diameter_m": _p("m", 0.1, 0.8, "assumption: 8.5-inch tire (0.216 m), the common "
                           "commuter e-scooter size", "wheel outer diameter D"),
    "road_class": _p("-", 0, 0, "paper Section 4: A-class road (ISO 8608)", "ISO 8608 class A-H"),
    "lambda_min_m": _p("m", 0, _INF, "paper Section 4: λ_min = 0.1 m (paper cases, with short_wavelength = "
                       "'cutoff'); under 'enveloping' a numerical limit only, kept well below the contact length",
                       "shortest road wavelength", lo_open=True),
    "enveloping_length_m": _p("m", 0, 1, "optional; default: each tire's contact length 2·sqrt(2Rδ − δ²) at "
                              "its static deflection (freqscoot.enveloping)", "contact length of the "
                              "enveloping filter, both tires (overrides the computed ones)"),
    "enveloping_scale": _p("-", 0, 10, "optional; default 1 (sensitivity factor, metrics --sensitivity)",
                           "factor on the enveloping contact length(s)"),
    "lambda_max_m": _p("m", 0, _INF, "assumption: 100 m, far below the 1 Hz band edge v/λ",
                       "longest road wavelength", lo_open=True),
    "road_waviness": _p("-", 0.5, 4.0, "ISO 8608 simplified profile w = 2", "road exponent w"),
    "frame.mass_kg": _p("kg", 3, 40, "calibrated to the paper's modes; bounds: kick e-scooters "
                        "weigh 8-25 kg", "rigid frame incl. wheels, motor, battery", lo_open=True),
    "frame.pitch_inertia_kgm2": _p("kg·m²", 0.05, 10, "calibrated to the paper's modes; bounds: "
                                   "slender bodies of 0.8-1.2 m length", "frame pitch inertia about its CoG",
                                   lo_open=True),
    "frame.cg_x_m": _p("m", 0, 2, "calibrated to the paper's modes (front hub motor, stem and "
                       "handlebar pull the CoG forward)", "frame CoG ahead of the rear axle"),
    "frame.deck_x_m": _p("m", 0, 2, "assumption: centre of the rider's stance, rear half of deck",
                         "deck centre (rider's feet) ahead of the rear axle"),
    "frame.handlebar_x_m": _p("m", 0, 2, "assumption: grips 8 cm behind the front axle (steering "
                              "column rake)", "handlebar ahead of the rear axle"),
    "tires.damping_front_Ns_m": _p("N·s/m", 0, 5000, "assumption: 100 N·s/m, bicycle-tire radial "
                                   "damping order of magnitude (paper Section 3.1 takes it from "
                                   "bicycle literature without a value); optional when [tires.law] "
                                   "gives damping_Ns_m", "front tire radial damping"),
    "tires.damping_rear_Ns_m": _p("N·s/m", 0, 5000, "as front", "rear tire radial damping"),
    "tires.stiffness_scale_front": _p("-", 0.2, 5, "1 = paper Table 1 law", "factor on the front "
                                      "tire law (a tire other than the paper's)", lo_open=True),
    "tires.stiffness_scale_rear": _p("-", 0.2, 5, "1 = paper Table 1 law", "factor on the rear "
                                     "tire law", lo_open=True),
    "rider.handlebar_load_fraction": _p("-", 0, 0.5, "assumption: 5 % of the rider's weight on the "
                                        "grips in straight running", "static rider weight carried by the hands"),
    "rider.ankle_stiffness_Nm_rad": _p("N·m/rad", 0, 20000, "derived unless given: 3.68·M·g·h, h = 0.511·H "
                                       "(Loram & Lakie 2002: ankle stiffness scales with m·g·h; factor "
                                       "calibrated to the 4.5 Hz pitch mode); of the order of 10³ N·m/rad "
                                       "per ankle in stiffened stance and hopping (paper ref. [24])",
                                       "ankle rotational stiffness, both ankles, deck - rider lower mass",
                                       lo_open=True),
    "rider.ankle_damping_Nms_rad": _p("N·m·s/rad", 0, 2000, "assumption: 20 N·m·s/rad, light; "
                                      "[24] found joint damping negligible", "ankle rotational damping"),
    "rider.pitch_inertia_kgm2": _p("kg·m²", 0.1, 50, "derived unless given: Winter (2009) segment data, "
                                   "lower mass 0.554·M with the leg's radius of gyration 0.160·H",
                                   "rider lower mass pitch inertia about its CoG", lo_open=True),
    "rider.deck_stiffness_scale": _p("-", 0.05, 20, "optional; default 1 = paper Table 2 (calibration "
                                     "factor: the standing body's resonances move with posture, Matsumoto & "
                                     "Griffin 1998)", "factor on Table 2's deck - rider lower-body stiffness k_A",
                                     lo_open=True),
    "rider.deck_damping_scale": _p("-", 0.05, 20, "optional; default 1 = paper Table 2 (as the stiffness)",
                                   "factor on Table 2's deck - rider lower-body damping c_A", lo_open=True),
    "rider.height_m": _p("m", 1.0, 2.3, "optional; default 1.75 m (assumption: average adult)",
                         "rider stature H (scales the derived rider parameters)"),
    "hand_arm.k_C_N_m": _p("N/m", 0, 1e6, "paper Table 3", "handlebar - hand stiffness", lo_open=True),
    "hand_arm.k_D_N_m": _p("N/m", 0, 1e6, "paper Table 3", "hand - upper body stiffness", lo_open=True),
    "hand_arm.c_C_Ns_m": _p("N·s/m", 0, 1e4, "paper Table 3", "handlebar - hand damping"),
    "hand_arm.c_D_Ns_m": _p("N·s/m", 0, 1e4, "paper Table 3", "hand - upper body damping"),
    "hand_arm.hand_mass_kg": _p("kg", 0, 10, "assumption: 1.0 kg, both hands and part of the forearms "
                                "(ISO 10068 model masses are ≤ a few kg)", "hand mass", lo_open=True),
}

_OPT = "design option: off unless its section is in the configuration"
#: Optional design elements: section -> fields. A section that is present must be complete.
OPTIONAL_SECTIONS = {
    "suspension_front": ("unsprung_mass_kg", "stiffness_N_m", "damping_Ns_m"),
    "suspension_rear": ("unsprung_mass_kg", "stiffness_N_m", "damping_Ns_m"),
    "isolation_deck": ("mass_kg", "stiffness_N_m", "damping_Ns_m"),
    "isolation_handlebar": ("mass_kg", "stiffness_N_m", "damping_Ns_m"),
}
for _end in ("front", "rear"):
    SCHEMA[f"suspension_{_end}.unsprung_mass_kg"] = _p(
        "kg", 0, 10, _OPT + "; wheel, tire, brake (and hub motor) moving with the wheel; "
        "taken out of frame.mass_kg", f"{_end} unsprung mass", lo_open=True)
    SCHEMA[f"suspension_{_end}.stiffness_N_m"] = _p(
        "N/m", 0, 1e6, _OPT, f"{_end} suspension spring rate at the wheel", lo_open=True)
    SCHEMA[f"suspension_{_end}.damping_Ns_m"] = _p("N·s/m", 0, 1e4, _OPT, f"{_end} suspension damping at the wheel")
for _where, _what in (("deck", "deck plate / mat the rider stands on"), ("handlebar", "grip sleeve")):
    SCHEMA[f"isolation_{_where}.mass_kg"] = _p("kg", 0, 10, _OPT + "; added hardware", f"{_what} mass", lo_open=True)
    SCHEMA[f"isolation_{_where}.stiffness_N_m"] = _p("N/m", 0, 1e7, _OPT, f"{_what} layer stiffness", lo_open=True)
    SCHEMA[f"isolation_{_where}.damping_Ns_m"] = _p("N·s/m", 0, 1e5, _OPT, f"{_what} layer damping")

#: Optional parameters outside the design sections: absent means "default" or "derived"
#: (:data:`DERIVED` says from what).
OPTIONAL_KEYS = ("enveloping_length_m", "enveloping_scale", "rider.height_m", "rider.pitch_inertia_kgm2",
                 "rider.ankle_stiffness_Nm_rad", "rider.deck_stiffness_scale", "rider.deck_damping_scale")

#: Non-numeric top-level keys.
TEXT_KEYS = ("case", "description", "road_class", "short_wavelength", "enveloping_pressure")
#: The text keys that only name or describe a configuration: they set no condition of the model, so
#: an override of the checked state (``freqscoot check --at``) refuses them.
LABEL_KEYS = ("case", "description")
#: The text keys that do set a condition (the road, the short-wavelength input): ``--at`` takes them.
CONDITION_TEXT_KEYS = tuple(k for k in TEXT_KEYS if k not in LABEL_KEYS)

#: The paper's two validation cases (Figures 4 and 5).
CASES = ("paper-2.5bar-23kmh", "paper-1.5bar-17kmh")
#: Every packaged case: the paper's, plus examples of the design options.
SHIPPED = CASES + ("design-suspension-isolation",)


def is_optional(path: str) -> bool:
    """True for parameters that may be absent: optional design sections, defaults, derived values."""
    return path.split(".")[0] in OPTIONAL_SECTIONS or path in OPTIONAL_KEYS


#: Tables kept whole in the flat view (their values are lists): path -> checker.
TABLES = ("tires.law",)


def _unknown_path(name: str) -> str:
    """The "allowed" text for a key :meth:`Config.replace` does not know, with the nearest one."""
    close = difflib.get_close_matches(name, list(SCHEMA) + [k for k in TEXT_KEYS if k not in SCHEMA], n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown parameter path{hint}; every path is listed by `freqscoot config show CASE`"


def not_numeric_path(name: str, *, road_class: bool = True, text_keys: bool = False) -> str:
    """The "allowed" text of an error for ``name``, which is not a parameter path the caller takes:
    the numeric ones (which sweeps and :func:`freqscoot.metrics.evaluate` take arrays for), plus
    ``road_class`` where ``road_class``, or every text key that sets a condition
    (:data:`CONDITION_TEXT_KEYS`) where ``text_keys`` (``freqscoot check --at``). The nearest
    accepted path is suggested."""
    text = CONDITION_TEXT_KEYS if text_keys else ("road_class",) if road_class else ()
    if text_keys and name in LABEL_KEYS:
        return (f"is a label of the configuration, not a condition of it (it changes no result); give a "
                f"numeric parameter or one of {', '.join(CONDITION_TEXT_KEYS)}, see `freqscoot config show CASE`")
    if name.startswith("tires.law."):           # a field of the table: its stiffness is swept by the scales
        return ("is a field of the [tires.law] table, which is set whole in the base configuration "
                "(e.g. Config.replace(**{'tires.law': {'stiffness_N_m': 1e5}})); to vary the tire stiffness, "
                "sweep tires.stiffness_scale_front / tires.stiffness_scale_rear (they multiply any law)")
    if (name in TEXT_KEYS and name not in text) or name in TABLES:
        return (f"is not numeric: numeric parameters only{' (and road_class)' if road_class else ''}; set it "
                "in the base configuration")
    close = difflib.get_close_matches(name, [k for k in SCHEMA if k not in TEXT_KEYS] + list(text), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    what = (f"numeric parameters or the text keys {', '.join(CONDITION_TEXT_KEYS)}" if text_keys else
            "numeric parameters only" + (" (and road_class)" if road_class else ""))
    return f"unknown parameter path{hint}; {what}, see `freqscoot config show CASE`"


def _flatten(d: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    for k, v in d.items():
        if not prefix and k == "expect":
            # Acceptance bands (`freqscoot check`), not parameters: checked on their own.
            from .design.expect import parse_expect_table
            parse_expect_table(v)
            continue
        path = f"{prefix}{k}"
        if isinstance(v, Mapping) and path not in TABLES:
            yield from _flatten(v, path + ".")
        else:
            yield path, v


def _bounds(path: str, positive: bool) -> tuple[float, bool, float]:
    """``(lo, lo_open, hi)`` of ``path``'s schema range; ``positive`` excludes 0 and below too."""
    spec = SCHEMA[path]
    if positive and (spec.lo < 0 or (spec.lo == 0 and not spec.lo_open)):
        return 0.0, True, spec.hi
    return spec.lo, spec.lo_open, spec.hi


def allowed_range(path: str, positive: bool = False) -> str:
    """The schema range of ``path`` as text with its unit, e.g. ``"(20, 200] kg"``."""
    lo, lo_open, hi = _bounds(path, positive)
    return f"{'(' if lo_open else '['}{lo:g}, {'inf' if hi == _INF else f'{hi:g}'}] {SCHEMA[path].unit}"


def check_value(path: str, value: Any, positive: bool = False) -> float:
    """Return ``value`` as float, or raise naming ``path`` and its whole schema range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FreqscootError(path, value, f"must be a number [{SCHEMA[path].unit}]")
    x = float(value)
    lo, lo_open, hi = _bounds(path, positive)
    if not (math.isfinite(x) and (x > lo if lo_open else x >= lo) and x <= hi):
        raise FreqscootError(path, value, f"must be within {allowed_range(path, positive)}")
    return x


class Config(Mapping):
    """A validated, immutable configuration (nested mapping, SI units as named by its keys).

    Construct with :func:`load_config`. ``cfg["frame.mass_kg"]`` and ``cfg["frame"]["mass_kg"]``
    both work; :meth:`replace` returns a validated copy with dotted-path overrides.
    """

    def __init__(self, data: Mapping[str, Any], *, source: str = "<dict>"):
        self._data = copy.deepcopy(dict(data))
        self.source = source
        self._validate()

    # -- Mapping protocol over the top level
    def __getitem__(self, key: str) -> Any:
        if "." in key:
            node: Any = self._data
            try:
                for part in key.split("."):
                    node = node[part]
            except KeyError:
                derived = self.derived()
                if key in derived:
                    return derived[key]
                from .model.rider import DEFAULTS
                if key in DEFAULTS:
                    return DEFAULTS[key]
                raise
            return node
        return self._data[key]

    def derived(self) -> dict:
        """Values this configuration leaves to be derived (rider size): path -> value."""
        from .model.rider import derived_parameters

        return {k: float(v) for k, v in derived_parameters(self.flat()).items()}

    def __iter__(self):
        return iter(self._data)

    def __len__(self):
        return len(self._data)

    def __repr__(self):
        """``Config('paper-2.5bar-23kmh')`` for a shipped case as shipped; a copy that differs from the
        case its ``case`` key names says so and where (``Config('paper-2.5bar-23kmh', modified:
        rider_mass_kg)``), so a changed design does not print as the paper's case."""
        name = self._data.get("case", self.source)
        diffs = differences_from_case(self)
        if not diffs:
            return f"Config({name!r})"
        shown = ", ".join(diffs[:4]) + (f" and {len(diffs) - 4} more" if len(diffs) > 4 else "")
        return f"Config({name!r}, modified: {shown})"

    def _validate(self) -> None:
        flat = dict(_flatten(self._data))
        from .model import tire
        for path, value in flat.items():
            if path in TEXT_KEYS:
                continue
            if path == "tires.law":
                if not isinstance(value, Mapping):
                    raise FreqscootError("tires.law", value, "must be a table [tires.law]")
                tire.check_law(value)
                continue
            if path not in SCHEMA:
                from .measured.io import READ_KEYS

                close = difflib.get_close_matches(path, list(SCHEMA), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                if path.split(".")[0] in READ_KEYS:
                    # A run's sidecar (or simulate's RUN.toml) given as the configuration.
                    hint = " (a key of a run's sidecar, which goes with its run as --meta, not as a configuration)"
                raise FreqscootError(path, value, f"unknown key{hint}; see `freqscoot config show`")
            check_value(path, value)
        law = flat.get("tires.law")
        has_damping = bool(law) and "damping_Ns_m" in law
        missing = [k for k in SCHEMA if k not in flat and not is_optional(k)
                   and not (has_damping and k.startswith("tires.damping_"))]
        if missing:
            raise FreqscootError(missing[0], MISSING, "is required (start from `freqscoot config show CASE`)")
        for section, fields in OPTIONAL_SECTIONS.items():
            if section in self._data:
                for fld in fields:
                    if f"{section}.{fld}" not in flat:
                        raise FreqscootError(f"{section}.{fld}", MISSING, f"is required when [{section}] is given "
                                             f"(fields: {', '.join(fields)})")
        unsprung = sum(flat.get(f"suspension_{e}.unsprung_mass_kg", 0.0) for e in ("front", "rear"))
        if unsprung >= flat["frame.mass_kg"]:
            raise FreqscootError("suspension_front.unsprung_mass_kg + suspension_rear.unsprung_mass_kg", unsprung,
                                 f"must be < frame.mass_kg = {flat['frame.mass_kg']:g} kg")
        tire.coefficients(flat["tire_pressure_bar"], law)
        from .enveloping import model_of, pressure_of
        from .road import class_gd_n0, validate_band
        model_of(flat)
        pressure_of(flat)
        class_gd_n0(flat["road_class"])
        validate_band(flat["lambda_min_m"], flat["lambda_max_m"])
        for name in ("deck_x_m", "handlebar_x_m", "cg_x_m"):
            if flat[f"frame.{name}"] > flat["wheelbase_m"]:
                raise FreqscootError(f"frame.{name}", flat[f"frame.{name}"],
                                     f"must lie within the wheelbase [0, {flat['wheelbase_m']:g}] m")

    def to_dict(self) -> dict:
        """Deep copy of the nested data (JSON/TOML serialisable)."""
        return copy.deepcopy(self._data)

    def flat(self) -> dict[str, Any]:
        """``{dotted.path: value}`` for every entry."""
        return dict(_flatten(self._data))

    def replace(self, **overrides: Any) -> "Config":
        """Validated copy with overrides; keys are dotted paths (use ``**{"frame.mass_kg": 9}``)."""
        data = self.to_dict()
        for path, value in overrides.items():
            node = data
            parts = path.split(".")
            if len(parts) == 2 and parts[0] in OPTIONAL_SECTIONS:
                node.setdefault(parts[0], {})   # adding a field switches the option on
            for part in parts[:-1]:
                if part not in node or not isinstance(node[part], dict):
                    raise FreqscootError(path, value, _unknown_path(path))
                node = node[part]
            if parts[-1] not in node and path not in SCHEMA and path not in TEXT_KEYS and path not in TABLES:
                raise FreqscootError(path, value, _unknown_path(path))
            node[parts[-1]] = value
        return Config(data, source=self.source)

    def to_toml(self) -> str:
        """The configuration as TOML. A copy that differs from the shipped case its ``case`` key
        names, and still carries that case's ``description``, says so in its description (a saved
        design read "Paper Figure 4: ... so the report reproduces the figure")."""
        data = self._data
        diffs = differences_from_case(self)
        if diffs and data.get("description") == dict(_shipped_flat(str(data["case"]))).get("description"):
            shown = ", ".join(diffs[:4]) + (f" and {len(diffs) - 4} more" if len(diffs) > 4 else "")
            data = {**data, "description": f"changed copy of {data['case']} ({shown}); the case: {data['description']}"}
        return tomli_w.dumps(data)

    def to_json(self) -> str:
        return json.dumps(self._data, indent=2)


def _read_toml(path: Path) -> dict:
    from .files import decode_text

    try:
        return tomllib.loads(decode_text(path.read_bytes()))
    except UnicodeDecodeError as exc:
        # A binary or UTF-16 file given as --config ended in a UnicodeDecodeError traceback.
        raise FreqscootError("config", str(path), f"is not text: byte {exc.start} is not UTF-8 (nor is the file UTF-16 "
                             "with a byte-order mark); a configuration is a TOML text file, saved as UTF-8") from None
    except FileNotFoundError:
        raise FreqscootError("config", str(path), f"file not found; or use a case name: {', '.join(SHIPPED)}") from None
    except IsADirectoryError:
        raise FreqscootError("config", str(path), f"is a directory: give a TOML file or a case name ({', '.join(SHIPPED)})") from None
    except tomllib.TOMLDecodeError as exc:
        raise FreqscootError("config", str(path), f"is not valid TOML ({exc})") from None


def load_config(name_or_path: "str | Path | Config") -> Config:
    """Load a shipped case by name (``"paper-2.5bar-23kmh"``) or a TOML file by path.

    Raises
    ------
    FreqscootError
        Unknown case, unreadable file, unknown or misspelt key, value out of range.
    """
    if isinstance(name_or_path, Config):
        return name_or_path
    name = str(name_or_path)
    if name in SHIPPED:
        text = resources.files("freqscoot").joinpath(f"cases/{name}.toml").read_bytes()
        return Config(tomllib.loads(text.decode()), source=name)
    path = Path(name)
    if path.suffix.lower() != ".toml" and not path.exists():
        raise FreqscootError("config", name, f"must be a case name ({', '.join(SHIPPED)}) or a TOML file")
    cfg = Config(_read_toml(path), source=str(path))
    _warn_unused_law_damping(cfg, path)
    return cfg


def _warn_unused_law_damping(cfg: Config, path: Path) -> None:
    """A file whose ``[tires.law]`` gives ``damping_Ns_m`` while ``[tires]`` gives the damping of
    both tires: the law's damping is not used ("given, those win", docs/rider-and-tires.md), and
    ``freqscoot config show CASE`` writes both ``tires.damping_*``, so a law added to its output
    would be ignored without a word. Warned once per load (:class:`FreqscootWarning`)."""
    import warnings

    from .errors import FreqscootWarning

    flat = cfg.flat()
    law = flat.get("tires.law") or {}
    ends = [e for e in ("front", "rear") if f"tires.damping_{e}_Ns_m" in flat]
    if "damping_Ns_m" not in law or not ends:
        return
    given = " and ".join(f"tires.damping_{e}_Ns_m = {flat[f'tires.damping_{e}_Ns_m']:g}" for e in ends)
    one = len(ends) == 1
    warnings.warn(FreqscootWarning(
        f"tires.law.damping_Ns_m = {law['damping_Ns_m']!r}: not used for the {' and '.join(ends)} "
        f"tire{'' if one else 's'} in {path.name}, where {given} win{'s' if one else ''}; delete "
        f"{'that line' if one else 'those lines'} to use the law's damping"), stacklevel=3)


@functools.lru_cache(maxsize=None)
def _shipped_flat(name: str) -> tuple:
    return tuple(sorted(load_config(name).flat().items(), key=lambda kv: kv[0]))


def differences_from_case(cfg: Config) -> list[str] | None:
    """Parameter paths where ``cfg`` differs from the shipped case its ``case`` key names (added,
    removed or changed; ``description`` aside), ``[]`` if it is that case, None if the key names
    no shipped case. A design started from ``freqscoot config show CASE`` keeps the key: this says
    whether it is still that case (the report compares only the paper's own cases with the paper)."""
    name = cfg.get("case")
    if name not in SHIPPED:
        return None
    ref = dict(_shipped_flat(str(name)))
    own = cfg.flat()
    keys = sorted((set(ref) | set(own)) - {"description"})
    return [k for k in keys if ref.get(k, MISSING) != own.get(k, MISSING)]


def parameter_table(cfg: Config) -> list[tuple[str, Any, str, str]]:
    """Rows ``(path, value, unit, source)`` for every parameter, in schema order.

    Derived values (not in the configuration) have a source starting with ``derived:``; a value
    that differs from the shipped case the ``case`` key names (a ``calibrate`` output, an edited
    copy) starts with ``changed from CASE's VALUE; there:`` before that case's source, which is not
    this value's.
    """
    flat = cfg.flat()
    derived = cfg.derived()
    case = cfg.get("case")
    ref = dict(_shipped_flat(str(case))) if case in SHIPPED else {}
    rows = []
    for path, spec in SCHEMA.items():
        if path in flat:
            source = spec.source
            if path in ref and ref[path] != flat[path]:
                shown = f"{ref[path]:g}" if isinstance(ref[path], float) else str(ref[path])
                source = f"changed from {case}'s {shown}; there: {source}"
            rows.append((path, flat[path], spec.unit, source))
        elif path in derived:
            rows.append((path, derived[path], spec.unit, "derived: " + spec.source.removeprefix("derived unless given: ")))
    return rows
