"""Command-line interface: ``freqscoot SUBCOMMAND --help``.

Every user error ends in one line on stderr, ``freqscoot: error: FIELD = VALUE: what is
allowed``, and exit status 2; nothing prints a traceback for bad input.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import io
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import tomli_w

from .errors import MISSING, FreqscootError, FreqscootWarning

SPEED_PROFILE_HELP = ("speed trace (time + speed columns, units in the header): a ride at varying speed, "
                      "the time-weighted mixture of steady-speed results")
CASE_HELP = "case name (paper-2.5bar-23kmh, paper-1.5bar-17kmh, design-suspension-isolation) or path to a TOML file"


def _config_path(value: str):
    """The input file behind --config, if it is a file (to protect it from being overwritten)."""
    from .files import config_input
    return config_input(value)


def _write_csv(path, header: list[str], columns: list[np.ndarray], field: str = "output") -> None:
    """CSV with 9 significant digits; the first (abscissa) column gets 15 so that long,
    fast-sampled time axes stay uniform to far below a sample interval."""
    from .files import atomic_open

    buf = io.StringIO()
    fmt = ["%.15g"] + ["%.9g"] * (len(columns) - 1)
    np.savetxt(buf, np.column_stack(columns), delimiter=",", header=",".join(header), comments="", fmt=fmt)
    with atomic_open(path, "w", encoding="utf-8", newline="", field=field) as fh:
        fh.write(buf.getvalue())


def cmd_config_show(args) -> None:
    from . import load_config

    cfg = load_config(args.case)
    derived = cfg.derived()
    if args.json:
        # The configuration as given, plus "derived": the values it leaves to the rider's size.
        print(json.dumps({**cfg.to_dict(), "derived": derived}, indent=2))
        return
    text = cfg.to_toml()
    law = cfg.flat().get("tires.law")
    if law:
        from .model.tire import describe_law
        text += f"\n# {describe_law(law)}\n"
    if derived:
        # Comments: the TOML stays a valid --config file in which these values stay derived.
        text += "\n# derived (not in this file; they follow rider_mass_kg and rider.height_m):\n"
        text += "".join(f"# {k} = {v:.6g}\n" for k, v in derived.items())
    print(text, end="")


def cmd_modes(args) -> None:
    from . import modes

    ms = modes(args.config)
    if args.json:
        print(json.dumps({"modes": [{**m.as_dict(), "strain_energy": m.strain_energy, "character": m.character,
                                     "shares": m.shares, "mixed": m.mixed, "note": m.note} for m in ms]}, indent=2))
        return
    w = max(14, *(len(m.label) + 2 for m in ms))
    print(f"{'label':<{w}}{'frequency [Hz]':>16}{'damping ratio':>16}   strain energy (largest shares)")
    for m in ms:
        top = sorted(m.strain_energy.items(), key=lambda kv: -kv[1])[:2]
        shares = ", ".join(f"{k} {v:.0%}" for k, v in top)
        print(f"{m.label:<{w}}{m.frequency_hz:>16.3f}{m.damping_ratio:>16.4f}   {shares}")
    for m in ms:
        if m.note:
            print(f"note: {m.label}: {m.note}")


def cmd_psd(args) -> None:
    from . import psd
    from .analysis import POINTS, default_frequencies
    from .files import check_not_input, check_suffix

    check_suffix("--csv", args.csv, [".csv"])
    check_not_input("--csv", args.csv, [_config_path(args.config)])
    f = default_frequencies(args.fmin, args.fmax, args.df)
    if args.speed_profile:
        from .spectra.speed_mixture import read_speed_profile, speed_mixture_psd
        check_not_input("--csv", args.csv, [Path(args.speed_profile)])
        r = speed_mixture_psd(args.config, f, *read_speed_profile(args.speed_profile), road_class=args.road_class,
                              lambda_min_m=args.lambda_min, outputs=POINTS)
    else:
        r = psd(args.config, f, road_class=args.road_class, lambda_min_m=args.lambda_min, outputs=POINTS)
    _write_csv(args.csv, ["frequency_hz", *POINTS], [f] + [r[p] for p in POINTS], "--csv")
    print(f"wrote {args.csv}: {f.size} frequencies, PSDs in (m/s²)²/Hz", file=sys.stderr)


def cmd_simulate(args) -> None:
    from .analysis import POINTS
    from .files import check_not_input, check_suffix, write_text
    from .simulation import simulate

    out = check_suffix("--out", args.out, [".csv"], "(a RUN.toml sidecar is written beside it)")
    sidecar = out.with_suffix(".toml")
    check_not_input("--out", out, [_config_path(args.config)])
    check_not_input("--out (sidecar)", sidecar, [_config_path(args.config)])
    res = simulate(args.config, args.duration, args.fs, args.seed, road_class=args.road_class,
                   lambda_min_m=args.lambda_min, nonlinear=args.nonlinear)
    _write_csv(out, ["time_s", *POINTS], [res.time_s] + [res.outputs[p] for p in POINTS], "--out")
    meta = dict(res.meta)
    meta["contact_loss_fraction"] = res.contact_loss_fraction
    write_text(sidecar, tomli_w.dumps(meta), field="--out")
    print(f"wrote {out} and {sidecar}: {res.time_s.size} samples at {args.fs:g} Hz, accelerations in m/s²",
          file=sys.stderr)


def cmd_report(args) -> None:
    from .config import CASES
    from .files import check_not_input
    from .report import build_report
    from .report.pdf import output_format

    configs = args.config or list(CASES)
    out = args.out or f"reports/freqscoot-report.{args.format or 'pdf'}"
    output_format(out, args.format, "--out")        # a misnamed output fails now, not after the report
    check_not_input("--out", out, [_config_path(c) for c in configs])
    build_report(configs, out, seed=args.seed, format=args.format,
                 progress=lambda s: print(s, file=sys.stderr, flush=True))


def cmd_metrics(args) -> None:
    from .errors import check_range
    from .config import load_config
    from .metrics import describe_operating_point, metrics_json

    check_range("--riding-time", args.riding_time, 0.0, 24.0, "h")
    if args.sensitivity:
        _print_sensitivity(args)
        return
    profile = None
    if args.speed_profile:
        from .spectra.speed_mixture import read_speed_profile
        profile = read_speed_profile(args.speed_profile)
    doc = metrics_json(args.config, riding_time_h=args.riding_time, speed_profile=profile)
    if args.json:
        print(json.dumps(doc, indent=2))
        return
    print(f"operating point: {describe_operating_point(doc['operating_point'])}")
    d, h = doc["deck"], doc["handlebar"]
    cfg = load_config(args.config)      # the rider's feet and grip: on an isolation plate / sleeve when fitted
    feet = " at the isolation plate" if "isolation_deck" in cfg else ""
    grip = " at the grip sleeve" if "isolation_handlebar" in cfg else ""
    print(f"deck      Wk-weighted RMS{feet} {d['wk_rms']:.3f} m/s²  ({d['comfort']}); A(8) for {args.riding_time:g} h/day "
          f"{d['a8']:.3f} m/s², {d['exposure']}")
    print(f"handlebar Wh-weighted RMS{grip} {h['wh_rms']:.3f} m/s²; A(8) for {args.riding_time:g} h/day "
          f"{h['a8']:.3f} m/s², {h['exposure']}")
    for end in ("front", "rear"):
        e = doc[end]
        print(f"{end:<9} DLC {e['dlc']:.3f}; P(contact loss) {e['contact_loss_probability']:.2e}; "
              f"tire deflection RMS {1e3 * e['deflection_rms_m']:.3f} mm about a static sag of "
              f"{1e3 * e['static_deflection_m']:.2f} mm under {e['static_load_n']:.0f} N")


def _print_sensitivity(args) -> None:
    """``metrics --sensitivity``: each metric's change under the short-wavelength assumptions."""
    from .metrics import METRICS, describe_operating_point, sensitivity

    doc = sensitivity(args.config, riding_time_h=args.riding_time)
    if args.json:
        print(json.dumps(doc, indent=2))
        return
    shown = ("deck.wk_rms", "deck.rms", "handlebar.wh_rms", "handlebar.rms", "front_hub.rms", "rear_hub.rms",
             "front.dlc", "rear.dlc", "front.deflection_rms_m", "rear.deflection_rms_m")
    print(f"base: {describe_operating_point(doc['operating_point'])}")
    names = list(doc["variants"])
    for i, n in enumerate(names):
        print(f"  [{i + 1}] {n}: {describe_operating_point(doc['variants'][n]['operating_point'])}")
    print(f"{'metric':<24}{'base':>12}" + "".join(f"{f'[{i + 1}]':>9}" for i in range(len(names)))
          + "   (change vs base, %)")
    for k in shown:
        row = "".join(f"{100 * doc['variants'][n]['change'][k]:>+9.1f}" for n in names)
        print(f"{k:<24}{doc['base'][k]:>12.4g}{row}   [{METRICS[k]}]")


def cmd_calibrate(args) -> None:
    from .files import check_not_input, check_suffix, write_text
    from .model.calibrate import TOLERANCE, calibrate, parse_free, parse_target

    # Both forms write a configuration: the same suffix check, before any work (the mode-target
    # form wrote TOML to any name, e.g. --out new.txt; --run checked it on its own).
    check_suffix("--out", args.out, [".toml"])
    if args.run:
        from .identification.cli import cmd_calibrate_run
        return cmd_calibrate_run(args)
    for opt, given in (("--config", args.config), ("--target", args.target)):
        if not given:
            raise FreqscootError(opt, MISSING, "is required without --run (see `freqscoot calibrate --help`)")
    check_not_input("--out", args.out, [_config_path(args.config)])
    targets = dict(parse_target(t, "--target") for t in args.target)
    free = dict(parse_free(s, "--free") for s in args.free)
    res = calibrate(args.config, targets, free)
    write_text(args.out, res.config.to_toml(), field="--out")
    for label, f in targets.items():
        got = res.achieved[label]
        model = "model   absent" if got is None else f"model {got:8.3f} Hz ({100 * (got / f - 1):+.1f} %)"
        print(f"{label:<12} target {f:8.3f} Hz  {model}  "
              f"{'met' if res.met[label] else 'NOT MET'} (within {100 * TOLERANCE:g} %)")
    for p, v in res.free.items():
        lo, hi = res.bounds[p]
        # A parameter on a bound is where the fit stopped, not where the targets are best met.
        edge = ("; at its lower bound" if v <= lo + 1e-3 * (hi - lo) else
                "; at its upper bound" if v >= hi - 1e-3 * (hi - lo) else "")
        print(f"{p:<34} = {v:.6g}   (bounds {lo:g} .. {hi:g}{edge})")
    print(f"{res.message}; wrote {args.out}", file=sys.stderr)
    if not res.success:
        sys.exit(1)


def _road_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--road-class", metavar="X", help="ISO 8608 road class A-H (default: the configuration's)")
    p.add_argument("--lambda-min", metavar="M", type=float, help="shortest road wavelength [m] (default: configuration's)")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the house style): what is wrong, and where help is."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    ap = _Parser(prog="freqscoot", description="Frequency-domain vertical dynamics of kick e-scooters "
                                 "and riders (Asperti, Vignati, Braghin). SI units unless a name says otherwise.")
    ap.add_argument("--version", action="version", version=f"freqscoot {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND", parser_class=_Parser)

    p = sub.add_parser("config", help="show configurations")
    csub = p.add_subparsers(dest="config_command", required=True, metavar="ACTION", parser_class=_Parser)
    q = csub.add_parser("show", help="print the resolved configuration (a valid --config TOML file); "
                                     "values derived from the rider's size are listed as comments")
    q.add_argument("case", metavar="CASE", help=CASE_HELP)
    q.add_argument("--json", action="store_true", help='JSON instead of TOML (same structure, plus "derived")')
    q.set_defaults(func=cmd_config_show)

    p = sub.add_parser("modes", help="eigenfrequencies, damping ratios and labels of the linearised model")
    p.add_argument("--config", required=True, metavar="CASE", help=CASE_HELP)
    p.add_argument("--json", action="store_true", help='print {"modes": [{"frequency_hz", "damping_ratio", "label", '
                   '"strain_energy", "character", "shares", "mixed", "note"}]}')
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("psd", help="direct acceleration PSDs at the four points, to CSV")
    p.add_argument("--config", required=True, metavar="CASE", help=CASE_HELP)
    p.add_argument("--fmin", type=float, default=0.5, help="lowest frequency [Hz] (default 0.5)")
    p.add_argument("--fmax", type=float, default=200.0, help="highest frequency [Hz] (default 200)")
    p.add_argument("--df", type=float, default=0.05, help="frequency step [Hz] (default 0.05)")
    _road_options(p)
    p.add_argument("--csv", required=True, metavar="OUT", help="output CSV: frequency_hz,front_hub,rear_hub,deck,handlebar")
    p.add_argument("--speed-profile", metavar="FILE", help=SPEED_PROFILE_HELP)
    p.set_defaults(func=cmd_psd)

    p = sub.add_parser("simulate", help="time-domain reference run on a random ISO 8608 road, to CSV + TOML sidecar")
    p.add_argument("--config", required=True, metavar="CASE", help=CASE_HELP)
    p.add_argument("--duration", type=float, required=True, metavar="S", help="record length [s]")
    p.add_argument("--fs", type=float, required=True, metavar="HZ", help="sample rate [Hz]")
    p.add_argument("--seed", type=int, required=True, metavar="N", help="road seed (numpy Generator)")
    _road_options(p)
    p.add_argument("--nonlinear", action="store_true", help="Table 1 tire law with loss of contact")
    p.add_argument("--out", required=True, metavar="RUN.csv", help="output CSV; RUN.toml is written beside it")
    p.set_defaults(func=cmd_simulate)

    report_help = "report (PDF, or HTML with --format html) reproducing the simulation side of the paper's Figures 4-5"
    p = sub.add_parser("report", help=report_help, description=report_help[0].upper() + report_help[1:] + ".")
    p.add_argument("--config", action="append", metavar="CASE", help=CASE_HELP + " (repeatable; default both paper cases)")
    p.add_argument("--out", help="output file (default reports/freqscoot-report.pdf, or .html with --format html)")
    p.add_argument("--format", choices=("pdf", "html"), help="pdf (bookmarked, default) or one self-contained html "
                   "file; default from the --out suffix")
    p.add_argument("--seed", type=int, default=1, help="road seed of the time-domain runs (default 1)")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("metrics", help="comfort (ISO 2631-1 Wk, ISO 5349-1 Wh, A(8)) and road-holding metrics")
    p.add_argument("--config", required=True, metavar="CASE", help=CASE_HELP)
    p.add_argument("--riding-time", type=float, default=1.0, metavar="H", help="daily riding time for A(8) [h] (default 1)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--sensitivity", action="store_true",
                   help="each metric's change under the short-wavelength assumptions (enveloping length "
                        "±50 %%, uniform pressure, road cut-off at λ_min 0.05/0.1/0.2 m)")
    p.add_argument("--speed-profile", metavar="FILE", help=SPEED_PROFILE_HELP)
    p.set_defaults(func=cmd_metrics)

    p = sub.add_parser("calibrate", help="fit free parameters, inside bounds, to target mode frequencies "
                       "or (--run) to a measured run with 95 %% intervals")
    p.add_argument("--config", metavar="CASE", help=CASE_HELP + " (required without --run; with --run default: "
                   "the paper case nearest in tire pressure)")
    p.add_argument("--target", action="append", metavar="LABEL=HZ", help="e.g. pitch=4.5 (repeatable; without --run)")
    p.add_argument("--free", action="append", required=True, metavar="NAME[=LO:HI]",
                   help="parameter path to fit, e.g. frame.cg_x_m or speed_kmh; default bounds: plausible range (repeatable)")
    p.add_argument("--out", required=True, metavar="NEW.toml", help="calibrated configuration")
    from .identification.cli import add_arguments
    add_arguments(p)
    p.set_defaults(func=cmd_calibrate)

    # Subcommands of the later layers register themselves (sweeps, diagnosis, design, explorer, inspect).
    for module in ("freqscoot.sweeps.cli", "freqscoot.diagnosis.cli", "freqscoot.design.cli",
                   "freqscoot.explorer.serve", "freqscoot.measured.inspect"):
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name and module.startswith(exc.name):
                continue       # layer not installed in this tree
            raise
        mod.add_parser(sub)
    return ap


def _warning_printer():
    """A ``warnings.showwarning`` that prints freqscoot's own warnings as one line on stderr, each
    text once per command (a configuration is loaded more than once by some commands), and shows
    any other warning as Python does."""
    shown, default = set(), warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, FreqscootWarning):
            return default(message, category, filename, lineno, file, line)
        if str(message) not in shown:
            shown.add(str(message))
            print(f"freqscoot: warning: {message}", file=sys.stderr)
    return show


#: OSError numbers that say the path given cannot name a file.
_BAD_PATH_ERRNOS = (errno.ENAMETOOLONG, errno.ENOTDIR)


def _subcommand_parser(parser: argparse.ArgumentParser, args) -> argparse.ArgumentParser:
    """The (sub)parser of the subcommand ``args`` chose: ``freqscoot config show``'s, not the top one."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            name = getattr(args, action.dest, None)
            if name in action.choices:
                return _subcommand_parser(action.choices[name], args)
    return parser


def unrecognized_message(parser: argparse.ArgumentParser, extra) -> str:
    """``unrecognized arguments: …`` with the nearest option of ``parser`` for each unknown one
    (``--fmn`` → ``--fmin``), as the sidecar's unknown keys get one."""
    import difflib

    options = [o for a in parser._actions for o in a.option_strings if o.startswith("--")]
    hints = []
    for arg in extra:
        if arg.startswith("--"):
            near = difflib.get_close_matches(arg.split("=", 1)[0], options, n=1, cutoff=0.6)
            if near:
                hints.append(f"{near[0]} for {arg.split('=', 1)[0]}")
    return f"unrecognized arguments: {' '.join(extra)}" + (f"; did you mean {', '.join(hints)}?" if hints else "")


#: Library fields that a CLI option sets under another name: an error on one of them, where that
#: option was given, names the option the user typed (``--duration``, not ``duration_s``).
OPTION_FIELDS = {"duration_s": "--duration", "fs": "--fs", "lambda_min_m": "--lambda-min",
                 "road_class": "--road-class", "fmin": "--fmin", "fmax": "--fmax", "df": "--df",
                 "resolution_hz": "--resolution", "seed": "--seed"}


def as_typed(exc: FreqscootError, argv) -> FreqscootError:
    """``exc`` with its field named as the option in ``argv`` that set it (:data:`OPTION_FIELDS`)."""
    option = OPTION_FIELDS.get(exc.field)
    if option is None or not any(a == option or a.startswith(option + "=") for a in argv):
        return exc
    return FreqscootError(option, exc.value, exc.allowed)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = build_parser()
    # An unknown option is reported by the subcommand it was given to (its name and its --help,
    # with the nearest option it has), not by the top-level parser, whose help lists no options.
    args, extra = ap.parse_known_args(argv)
    if extra:
        sub = _subcommand_parser(ap, args)
        sub.error(unrecognized_message(sub, extra))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", FreqscootWarning)
            warnings.showwarning = _warning_printer()
            args.func(args)
    except FreqscootError as exc:
        print(f"freqscoot: error: {as_typed(exc, argv)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader went away (`| head`): nothing more to say. Python docs' recipe, so the
        # interpreter's own flush at exit does not raise again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:
        print(f"freqscoot: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        # A path that cannot name a file (too long, or through a file as if a folder) is bad input
        # (exit 2, as a FreqscootError); anything else the system refused is not the user's input.
        return 2 if exc.errno in _BAD_PATH_ERRNOS else 1
    except MemoryError as exc:
        print(f"freqscoot: error: out of memory ({exc or 'allocation failed'}); ask for less "
              "(a shorter --duration, a lower --fs, a smaller sweep or chunk)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("freqscoot: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
