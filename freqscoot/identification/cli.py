"""``freqscoot calibrate --run RUN.csv [--meta RUN.toml] [--speed FILE] [--config CASE] --free NAME[=LO:HI] … --out NEW.toml [--json OUT.json]``.

The ``--run`` mode of ``freqscoot calibrate`` (without ``--run`` the command fits mode
frequencies to ``--target`` values, :mod:`freqscoot.model.calibrate`). Errors are
:class:`~freqscoot.errors.FreqscootError`: the main CLI prints them as one line, exit 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import FreqscootError, check_positive


def add_arguments(p) -> None:
    """The ``--run`` options of ``freqscoot calibrate`` (added to its parser)."""
    p.add_argument("--run", metavar="RUN.csv", help="measured run (.csv, .mat, .tdms): identify the --free parameters "
                   "from it, with 95 %% intervals (no --target needed)")
    p.add_argument("--meta", metavar="RUN.toml", help="with --run: sidecar (default: RUN with suffix .toml)")
    p.add_argument("--speed", metavar="FILE", help="with --run: speed trace, as for `freqscoot diagnose` (CSV on the "
                   "run's clock or GPX); speed_kmh then optional in the sidecar, stops excluded")
    p.add_argument("--json", metavar="OUT.json", help="with --run: estimates, intervals, error before/after as JSON")
    p.add_argument("--fmin", type=float, metavar="HZ", help="with --run: band low edge (default 1 Hz)")
    p.add_argument("--fmax", type=float, metavar="HZ", help="with --run: band high edge (default 100 Hz, capped at "
                   "0.4·fs and below the model's road cut-off)")
    p.add_argument("--resolution", type=float, metavar="HZ", help="with --run: Welch bin spacing (default 0.5 Hz)")
    p.add_argument("--nuisance", action="append", default=[], metavar="NAME[=LO:HI]",
                   help="with --run: a parameter fitted and profiled out, not reported as a result (repeatable; "
                   "'structural': the diagnosis's calibration parameters and the road exponent)")
    p.add_argument("--discrepancy", action="store_true",
                   help="with --run: add a smooth model-discrepancy term to the intervals (docs/identification.md)")


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def cmd_calibrate_run(args) -> None:
    """Handler of ``freqscoot calibrate --run``: read, identify, write TOML (and JSON), print a table."""
    from ..config import load_config
    from ..files import check_not_input, check_suffix, write_text
    from ..measured import read_run
    from ..diagnosis.cli import run_inputs
    from .identify import BAND_HZ, RESOLUTION_HZ, identify

    if args.target:
        raise FreqscootError("--target", args.target[0], "is not used with --run (the run is the target); drop it")
    run_path = Path(args.run)
    meta = Path(args.meta) if args.meta else run_path.with_suffix(".toml")
    inputs = run_inputs(run_path, meta, args.config, args.speed)
    check_not_input("--out", args.out, inputs)       # its suffix: cli.cmd_calibrate, for both forms
    if args.json is not None:
        check_suffix("--json", args.json, [".json"])
        check_not_input("--json", args.json, inputs + [Path(args.out)])
    if args.config:
        load_config(args.config)                 # unknown case / bad file: one-line error before reading the run
    from ..diagnosis.cli import _check_rate, band_options, run_band
    band = band_options(args, BAND_HZ)
    resolution = RESOLUTION_HZ if args.resolution is None else check_positive("--resolution", args.resolution)
    run = read_run(run_path, meta, speed=args.speed, resolution_hz=resolution)
    # As diagnose: an --fmax above 0.4·fs, or a band too narrow, named by its option (it read "band = (1.0, 300.0)").
    _check_rate(args, run.sample_rate_hz, band, resolution, f"sample rate of {run_path.name}")
    band = run_band(args, band, run.sample_rate_hz)
    res = identify(run, args.config, list(args.free), nuisance=list(args.nuisance), band=band,
                   resolution_hz=resolution, discrepancy=args.discrepancy)
    write_text(args.out, res.config.to_toml(), field="--out")
    doc = res.to_dict()
    if args.json is not None:
        write_text(args.json, json.dumps(doc, indent=2) + "\n", field="--json")
    for note in doc["notes"]:
        print(f"note: {note}", file=sys.stderr)
    for name, p in res.parameters.items():
        if p.identifiable:
            lo, hi = p.interval_95
            print(f"{name:<34} = {_fmt(p.estimate):>10} {p.unit:<8} 95 % [{_fmt(lo)}, {_fmt(hi)}]   "
                  f"(model {_fmt(p.model_value)})")
        else:
            print(f"{name:<34}   unidentifiable: {p.reason}   (kept at model value {_fmt(p.model_value)} {p.unit})")
    for name, p in res.nuisance.items():
        value = f"{_fmt(p.estimate)} {p.unit}, 95 % [{_fmt(p.interval_95[0])}, {_fmt(p.interval_95[1])}]" \
            if p.identifiable else f"unresolved ({p.reason})"
        print(f"  nuisance {name:<25} {value}")
    print(f"error {res.error_db_before:.2f} dB -> {res.error_db_after:.2f} dB over "
          f"{res.band_hz[0]:g}-{res.band_hz[1]:.4g} Hz; road {doc['road']['class']} "
          f"(G_d(n0) = {res.gd_n0:.3g} m³); wrote {args.out}" + (f" and {args.json}" if args.json else ""),
          file=sys.stderr)
