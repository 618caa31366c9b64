"""``freqscoot diagnose RUN.csv [--meta RUN.toml] [--config CASE] --json OUT.json [--report OUT.pdf]``.

Registered by :func:`add_parser`; the main CLI prints any :class:`FreqscootError` as one
line and exits 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import FreqscootError, check_positive


def cmd_diagnose(args) -> None:
    """Handler: read the run, diagnose, write JSON (and the PDF)."""
    from ..config import CASES, load_config
    from ..files import check_not_input, write_text
    from ..measured import read_run
    from .spectra import BAND_HZ, RESOLUTION_HZ
    from .diagnose import diagnose

    run_path = Path(args.run)
    meta = Path(args.meta) if args.meta else run_path.with_suffix(".toml")
    inputs = [run_path, meta] + ([Path(args.config)] if args.config and args.config not in CASES else []) + \
        ([Path(args.speed)] if args.speed else [])
    if not str(args.json).lower().endswith(".json"):
        raise FreqscootError("--json", args.json, "must end in .json")
    check_not_input("--json", args.json, inputs)
    if args.report:
        if not str(args.report).lower().endswith(".pdf"):
            raise FreqscootError("--report", args.report, "must end in .pdf")
        check_not_input("--report", args.report, inputs + [Path(args.json)])
    if args.config:
        load_config(args.config)                     # unknown case / bad file: one-line error now
    band = (args.fmin if args.fmin is not None else BAND_HZ[0], args.fmax if args.fmax is not None else BAND_HZ[1])
    resolution = RESOLUTION_HZ if args.resolution is None else check_positive("--resolution", args.resolution)
    run = read_run(run_path, meta, speed=args.speed, fs=args.fs, resolution_hz=resolution)
    d = diagnose(run, args.config, band=band, resolution_hz=resolution)
    result = d.to_dict()
    write_text(args.json, json.dumps(result, indent=2) + "\n", field="--json")
    if args.report:
        from .report import write_report
        write_report(d, args.report)
    for note in result["data_notes"]:
        print(f"note: {note}", file=sys.stderr)
    print(f"model: {result['config']} at {result['operating_point']['speed_kmh']:g} km/h, "
          f"{result['operating_point']['tire_pressure_bar']:g} bar, {result['operating_point']['rider_mass_kg']:g} kg; "
          f"band {result['band_hz'][0]:g}-{result['band_hz'][1]:g} Hz", file=sys.stderr)
    for fd in result["findings"]:
        fr = "" if fd["frequency_hz"] is None else f" at {fd['frequency_hz']:.2f} Hz"
        print(f"{fd['cause']}{fr} ({', '.join(fd['channels'])})", file=sys.stderr)
    print(f"error {result['error_db']['before']:.2f} dB -> {result['error_db']['after']:.2f} dB; wrote {args.json}"
          + (f" and {args.report}" if args.report else ""), file=sys.stderr)


def add_parser(subparsers):
    """Register ``diagnose`` on an argparse ``subparsers`` object; returns the parser."""
    p = subparsers.add_parser("diagnose", help="measured run vs model: findings, fitted extensions, error gain")
    p.add_argument("run", metavar="RUN.csv", help="measured run (.csv, .mat, .tdms)")
    p.add_argument("--meta", metavar="RUN.toml", help="sidecar (default: RUN with suffix .toml)")
    p.add_argument("--config", metavar="CASE", help="model case or TOML (default: the paper case nearest in tire pressure)")
    p.add_argument("--json", required=True, metavar="OUT.json", help="diagnosis as JSON")
    p.add_argument("--report", metavar="OUT.pdf", help="PDF report")
    p.add_argument("--resolution", type=float, metavar="HZ", help="Welch bin spacing (default 0.5 Hz)")
    p.add_argument("--fmin", type=float, metavar="HZ", help="trusted band low edge (default 1 Hz)")
    p.add_argument("--fmax", type=float, metavar="HZ", help="trusted band high edge (default 100 Hz, capped at 0.4·fs)")
    p.add_argument("--speed", metavar="FILE", help="speed trace: CSV on the run's clock (time + speed columns, units "
                   "in the header) or GPX (aligned by the sidecar's start_time); speed_kmh then optional")
    p.add_argument("--fs", type=float, metavar="HZ", help="resample the run onto this rate (default: its own mean rate)")
    p.set_defaults(func=cmd_diagnose)
    return p
