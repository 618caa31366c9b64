"""``freqscoot check`` and ``freqscoot compare``."""

from __future__ import annotations

import sys

from ..errors import FreqscootError

_CASE_HELP = "case name (paper-2.5bar-23kmh, paper-1.5bar-17kmh, design-suspension-isolation) or TOML file"


def _text_checks() -> dict:
    """The configuration's own checks of its non-numeric keys that set a condition (the checks a
    config file's value passes), by key."""
    from ..enveloping import model_of, pressure_of
    from ..road import class_gd_n0

    return {"road_class": class_gd_n0,
            "short_wavelength": lambda v: model_of({"short_wavelength": v}),
            "enveloping_pressure": lambda v: pressure_of({"enveloping_pressure": v})}


def parse_at(spec: str) -> tuple[str, object]:
    """``NAME=VALUE`` of ``--at`` -> (dotted path, float), or the text of a non-numeric key that sets
    a condition (``road_class``, ``short_wavelength``, ``enveloping_pressure``), checked as a
    configuration file's value is. The labels ``case`` and ``description`` are refused (they change
    nothing the check judges); an unknown name gets the nearest path."""
    from ..config import CONDITION_TEXT_KEYS, SCHEMA, not_numeric_path

    name, eq, value = spec.partition("=")
    name = name.strip()
    if not eq or not name:
        raise FreqscootError("--at", spec, "must read NAME=VALUE, e.g. rider_mass_kg=110, road_class=B or "
                             "short_wavelength=enveloping")
    if name in CONDITION_TEXT_KEYS:
        text = value.strip()
        try:
            _text_checks()[name](text)
        except FreqscootError as exc:
            raise FreqscootError(f"--at {name}", text, exc.allowed) from None
        return name, text
    if name not in SCHEMA:
        raise FreqscootError("--at", name, not_numeric_path(name, text_keys=True))
    try:
        return name, float(value)
    except ValueError:
        raise FreqscootError(f"--at {name}", value, f"must be a number [{SCHEMA[name].unit}]") from None


def add_parser(sub) -> None:
    """Register ``check`` and ``compare`` on the main CLI's subparsers."""
    p = sub.add_parser("check", help="check a design against acceptance bands (exit 1 if any fails; JUnit XML)",
                       description="Judge mode frequencies and comfort / road-holding metrics against bands "
                       "NAME=LO:HI (either side may be open: deck.wk_rms=:1.5). Bands come from --expect and "
                       "from the case file's [expect] table (--expect wins for the same name). A mode band binds "
                       "to the mode with that label in the case as given (the reference) and, with --at, to "
                       "the mode of the same shape (MAC) in the changed state. Exit 0: all hold; 1: any fails; "
                       "2: bad input.")
    p.add_argument("--config", required=True, metavar="CASE", help=_CASE_HELP)
    p.add_argument("--expect", action="append", default=[], metavar="NAME=LO:HI",
                   help="mode label (pitch, front_wheel, ...) [Hz] or metric (deck.wk_rms, front.dlc, ...) and its "
                   "band; repeatable")
    p.add_argument("--at", action="append", default=[], metavar="NAME=VALUE",
                   help="check the case with this parameter changed (speed_kmh=15, rider_mass_kg=110, road_class=B, "
                   "short_wavelength=enveloping, enveloping_pressure=uniform); repeatable")
    p.add_argument("--riding-time", type=float, default=1.0, metavar="H", help="daily riding time for A(8) [h]")
    p.add_argument("--junit", metavar="OUT.xml", help="also write the result as JUnit XML (for CI test reports)")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("compare", help="design memo: a base design against variants (PDF or HTML)",
                       description="Overlaid PSDs at the four points, the modes side by side matched by shape "
                       "(MAC), every comfort and road-holding metric with its change in % and ISO label, at one "
                       "operating point (--speed-kmh, default the base case's speed) or over a speed range. Every "
                       "design rides the base's road (class, short_wavelength, λ_min); a variant's own setting that "
                       "is replaced is noted. Designs are named by their case key, or by file name when two share "
                       "one.")
    p.add_argument("base", metavar="BASE", help=_CASE_HELP)
    p.add_argument("variants", nargs="+", metavar="VARIANT", help="one or more designs compared with BASE")
    p.add_argument("--out", required=True, metavar="MEMO.pdf|MEMO.html", help="the memo; format from the suffix")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--speed-kmh", type=float, metavar="V", help="operating speed of every design [km/h]")
    g.add_argument("--speed-range", metavar="LO:HI:N", help="also tabulate the metrics over N speeds [km/h]")
    p.add_argument("--road-class", metavar="X", help="ISO 8608 road class of every design (default: the base's)")
    p.add_argument("--riding-time", type=float, default=1.0, metavar="H", help="daily riding time for A(8) [h]")
    p.set_defaults(func=cmd_compare)


def _input_files(*values) -> list:
    from ..files import config_input
    return [config_input(v) for v in values]



def _once(option: str, specs, parse, twice: str) -> dict:
    """``{name: value}`` of the ``option`` specs, each parsed to ``(name, value)``; a name given twice is
    refused with ``twice`` (a format string taking the name)."""
    out = {}
    for spec in specs:
        name, value = parse(spec)
        if name in out:
            raise FreqscootError(option, spec, twice.format(name))
        out[name] = value
    return out

def cmd_check(args) -> None:
    from ..errors import check_range
    from ..files import check_not_input, check_suffix, write_text
    from .check import check_design, junit_xml
    from .expect import parse_expect_option

    check_range("--riding-time", args.riding_time, 0.0, 24.0, "h")
    if args.junit:
        check_not_input("--junit", args.junit, _input_files(args.config))
        check_suffix("--junit", args.junit, [".xml"])
    # A name given twice: the last won, silently (--expect pitch=1:10 --expect pitch=2:3 judged 2-3 only).
    expectations = _once("--expect", args.expect, parse_expect_option, "gives {} a second band; give each name once")
    at = _once("--at", args.at, parse_at, "sets {} a second time; give each parameter once")
    res = check_design(args.config, expectations, at=at, riding_time_h=args.riding_time)
    for o in res.outcomes:
        print(o.line())
    print(res.summary())
    if args.junit:
        write_text(args.junit, junit_xml(res), field="--junit")
        print(f"wrote {args.junit}", file=sys.stderr)
    if not res.passed:
        sys.exit(1)


def cmd_compare(args) -> None:
    from ..errors import check_range
    from ..files import check_not_input
    from ..report.pdf import output_format
    from .compare import compare, parse_speed_range

    check_range("--riding-time", args.riding_time, 0.0, 24.0, "h")
    output_format(args.out, None, "--out")          # a misnamed memo fails now, not after the comparison
    check_not_input("--out", args.out, _input_files(args.base, *args.variants))
    speeds = parse_speed_range(args.speed_range) if args.speed_range else None
    cmp = compare(args.base, *args.variants, speed_kmh=args.speed_kmh, speed_range_kmh=speeds,
                  road_class=args.road_class, riding_time_h=args.riding_time)
    for line in cmp.summary_lines():
        print(line)
    out = cmp.write(args.out)
    print(f"wrote {out}", file=sys.stderr)
