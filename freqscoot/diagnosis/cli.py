"""``freqscoot diagnose RUN.csv [RUN2.csv ...] [--meta RUN.toml] [--config CASE] --json OUT.json [--report OUT.pdf] [--spectra OUT.csv]``.

Several runs: rides of one scooter diagnosed jointly (:mod:`.joint`); ``--meta`` and
``--speed`` are then given once per run, in the runs' order, or not at all.

Registered by :func:`add_parser`; the main CLI prints any :class:`FreqscootError` as one
line and exits 2.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..errors import MISSING, FreqscootError, check_positive, check_range
from ..files import check_not_input, check_suffix


def cmd_diagnose(args) -> None:
    """Handler: read the run, diagnose, write JSON (and the PDF)."""
    if args.wheel_tolerance is not None:           # before any run is read
        check_range("--wheel-tolerance", args.wheel_tolerance, 0.01, 0.3)
    if args.speed_tolerance is not None:
        from .causes.calibration import SPEED_TOLERANCE_MAX
        check_range("--speed-tolerance", args.speed_tolerance, 0.0, SPEED_TOLERANCE_MAX)
    if len(args.run) > 1:
        return cmd_diagnose_rides(args)
    args.run, args.meta, args.speed = args.run[0], _one(args.meta, "--meta"), _one(args.speed, "--speed")
    from ..config import load_config
    from ..files import write_text
    from ..measured import read_run
    from .spectra import BAND_HZ, RESOLUTION_HZ
    from .diagnose import diagnose

    run_path = Path(args.run)
    meta = Path(args.meta) if args.meta else run_path.with_suffix(".toml")
    _check_outputs(args, run_inputs(run_path, meta, args.config, args.speed))
    if args.config:
        load_config(args.config)                     # unknown case / bad file: one-line error now
    band = band_options(args, BAND_HZ)
    resolution = RESOLUTION_HZ if args.resolution is None else check_positive("--resolution", args.resolution)
    if args.fs is not None:
        _check_rate(args, check_positive("--fs", args.fs), band, resolution)
    _progress(f"reading {run_path.name}")
    run = read_run(run_path, meta, speed=args.speed, fs=args.fs, resolution_hz=resolution)
    _check_rate(args, run.sample_rate_hz, band, resolution, f"sample rate of {run_path.name}")
    band = run_band(args, band, run.sample_rate_hz)
    for note in getattr(run, "notes", ()):
        print(f"note: {note}", file=sys.stderr, flush=True)
    _progress(f"diagnosing {len(run.channels)} channel(s), {run.duration_s:.0f} s at {run.sample_rate_hz:.4g} Hz")
    d = diagnose(run, args.config, band=band, resolution_hz=resolution, wheel_tolerance=args.wheel_tolerance,
                 speed_tolerance=args.speed_tolerance)
    result = d.to_dict()
    if args.json:
        write_text(args.json, json.dumps(result, indent=2) + "\n", field="--json")
    if args.spectra:
        write_text(args.spectra, d.spectra_csv(), field="--spectra")
    if args.report:
        from .report import write_report
        _progress(f"writing {args.report}")
        write_report(d, args.report, run=run_path.name)
    from .report import finding_summary, frequency_phrase, operating_point_text

    # A speed trace's mean is no steady speed (it read "at 24.2707 km/h"): operating_point_text says so.
    print(f"model: {operating_point_text(result)}; "
          f"band {result['band_hz'][0]:.4g}-{result['band_hz'][1]:.4g} Hz", file=sys.stderr)
    for fd, ex in zip(result["findings"], result["extensions"]):
        fr = frequency_phrase(fd)
        print(f"{fd['cause']}{fr} ({', '.join(fd['channels'])}): {finding_summary(fd, ex, result['operating_point']['speed_kmh'])}",
              file=sys.stderr)
    for c in result["consistent_with_model"]:
        print(f"consistent with the model ({c['cause']}, not a finding): {c['statement']}", file=sys.stderr)
    if result["road"].get("class_note"):
        print(f"road: {result['road']['class_note']}", file=sys.stderr)
    print(f"road class {result['road']['class']}; error {result['error_db']['before']:.2f} dB -> "
          f"{result['error_db']['after']:.2f} dB; wrote {_wrote(args)}", file=sys.stderr)


def run_inputs(run_path: Path, meta: Path, config, speed) -> list[Path]:
    """The files a command on one run reads, which no output may overwrite: the run, its sidecar,
    the files the sidecar names (its gyroscope file), a ``--config`` TOML and a ``--speed`` trace."""
    from ..config import CASES
    from ..measured.io import sidecar_inputs

    return [run_path, meta, *sidecar_inputs(meta)] + ([Path(config)] if config and config not in CASES else []) + \
        ([Path(speed)] if speed else [])


def band_options(args, default) -> tuple[float, float]:
    """The band [Hz] from ``--fmin``/``--fmax`` (``default`` for either not given), each checked
    finite and > 0 and the two in order, naming the option the user gave (a NaN or reversed band
    was reported as the run's sample rate being too low)."""
    lo = default[0] if args.fmin is None else check_positive("--fmin", args.fmin)
    hi = default[1] if args.fmax is None else check_positive("--fmax", args.fmax)
    if lo >= hi:
        if args.fmax is not None:
            given = "--fmin" if args.fmin is not None else "the default low edge"
            raise FreqscootError("--fmax", args.fmax, f"must be above {given} = {lo:g} Hz")
        raise FreqscootError("--fmin", args.fmin, f"must be below the default high edge {hi:g} Hz (or give --fmax)")
    return lo, hi


def _progress(text: str) -> None:
    """A stage of the command on stderr, at once (the diagnosis takes seconds; the user sees where it is)."""
    print(f"freqscoot: {text} ...", file=sys.stderr, flush=True)


def _one(values, field):
    if values and len(values) > 1:
        raise FreqscootError(field, values, "is given once per run (one run here)")
    return values[0] if values else None


def _check_outputs(args, inputs):
    """Every output named, with the right suffix, writable and not an input; at least one given."""
    outs = [(f, getattr(args, a, None), sfx) for f, a, sfx in
            (("--json", "json", ".json"), ("--report", "report", ".pdf"), ("--spectra", "spectra", ".csv"))]
    if not any(path for _, path, _ in outs):
        raise FreqscootError("--json", MISSING, "give at least one output: --json OUT.json, --report OUT.pdf or "
                             "--spectra OUT.csv")
    taken = list(inputs)
    for field, path, sfx in outs:
        if path:
            check_suffix(field, path, [sfx])
            check_not_input(field, path, taken)
            taken.append(Path(path))


def _check_rate(args, fs: float, band, resolution: float, field: str = "--fs") -> None:
    """The sample rate ``fs`` [Hz] must carry the band: an --fmax the user gave above 0.4·fs is
    refused naming --fmax (the default top is capped at 0.4·fs instead, as
    :func:`~freqscoot.diagnosis.spectra.measured_spectra` does), and a band that holds fewer than
    the diagnosis's 16 Welch bins is refused before any fit: naming ``field`` (``--fs`` when the
    user asked for the rate, else the run's own rate) when the rate is what cuts the band short,
    else the option that made the band too narrow for the resolution (``--resolution``, ``--fmax``
    or ``--fmin``; a 400 Hz run at ``--resolution 50`` was said to need a rate of 2 kHz, which
    would not have helped: the band ends at 100 Hz whatever the rate)."""
    from ..spectra.welch import segment_length
    from .spectra import MIN_BAND_BINS, USABLE_FS_FRACTION

    fmax = getattr(args, "fmax", None)
    top = USABLE_FS_FRACTION * float(fs)
    if fmax is not None and fmax > top:
        raise FreqscootError("--fmax", fmax, f"must be at most 0.4·fs = {top:.4g} Hz for this run (above it "
                             "the anti-alias filter and the clock jitter shape the spectrum)")
    lo, hi = float(band[0]), min(float(band[1]), top)
    df = float(fs) / segment_length(fs, resolution) if resolution <= fs / 2 else np.inf
    n_bins = int(np.floor(hi / df) - np.ceil(lo / df) + 1) if hi > lo and np.isfinite(df) else 0
    if n_bins >= MIN_BAND_BINS:
        return
    if float(band[1]) > top and lo + MIN_BAND_BINS * resolution <= float(band[1]):
        # The rate cuts the band short: a faster record would hold the bins.
        need = (lo + MIN_BAND_BINS * resolution) / USABLE_FS_FRACTION
        raise FreqscootError(field, f"{fs:g} Hz", f"is too low for the band from {lo:g} Hz: up to 0.4·fs = {top:.3g} Hz "
                             f"it holds {max(n_bins, 0)} of the {MIN_BAND_BINS} Welch bins the diagnosis needs ({need:.3g} Hz or "
                             "more gives them; or lower --fmin or --resolution)")
    # The band itself is too narrow for the resolution, at any rate.
    given = [(opt, getattr(args, attr, None)) for opt, attr in
             (("--resolution", "resolution"), ("--fmax", "fmax"), ("--fmin", "fmin"))]
    opt, value = next(((o, v) for o, v in given if v is not None), ("--resolution", resolution))
    spacing = f"{df:.3g} Hz bins" if np.isfinite(df) else f"a bin spacing above fs/2 = {fs / 2:g} Hz"
    raise FreqscootError(opt, value, f"the band {lo:g}-{hi:.4g} Hz holds {max(n_bins, 0)} of the {MIN_BAND_BINS} Welch "
                         f"bins the diagnosis needs at this resolution ({spacing}): give --resolution "
                         f"{(hi - lo) / MIN_BAND_BINS:.3g} or finer, or widen the band (--fmin, --fmax)")


def run_band(args, band, fs: float) -> tuple[float, float]:
    """The band [Hz] to diagnose a run at ``fs`` [Hz] over: ``band`` with the default top capped at
    0.4·fs when --fmin was given without --fmax, as the --fmax help says (``--fmin 5`` on a 100 Hz
    run was refused as a band to 100 Hz the user never asked for, while no --fmin was capped).
    The default band itself is left as it is: :func:`~freqscoot.diagnosis.spectra.measured_spectra`
    caps it."""
    from .spectra import BAND_HZ, USABLE_FS_FRACTION

    top = USABLE_FS_FRACTION * float(fs)
    if getattr(args, "fmax", None) is None and tuple(band) != BAND_HZ and band[1] > top:
        return float(band[0]), top
    return tuple(band)


def _wrote(args) -> str:
    return ", ".join(str(p) for p in (args.json, getattr(args, "spectra", None), args.report) if p)


def cmd_diagnose_rides(args) -> None:
    """Handler for several runs: read every ride first (one-line errors before any fit), diagnose jointly."""
    from ..config import load_config
    from ..files import write_text
    from ..measured import read_run
    from .joint import diagnose_rides, interval_clause, other_parameter_clause, write_joint_report
    from .spectra import BAND_HZ, RESOLUTION_HZ

    runs = [Path(r) for r in args.run]
    n = len(runs)
    if args.spectra:
        raise FreqscootError("--spectra", args.spectra, "is for one run; diagnose the rides one at a time for "
                             "their spectra")
    if len({r.resolve() for r in runs}) < n:
        raise FreqscootError("RUN", [str(r) for r in runs], "each ride once")
    for field, given in (("--meta", args.meta), ("--speed", args.speed)):
        if given and len(given) != n:
            raise FreqscootError(field, given, f"is given once per run ({n} runs) or not at all")
    metas = [Path(m) for m in args.meta] if args.meta else [r.with_suffix(".toml") for r in runs]
    speeds = list(args.speed) if args.speed else [None] * n
    _check_outputs(args, [p for r, m, s in zip(runs, metas, speeds) for p in run_inputs(r, m, args.config, s)])
    if args.config:
        load_config(args.config)
    band = band_options(args, BAND_HZ)
    resolution = RESOLUTION_HZ if args.resolution is None else check_positive("--resolution", args.resolution)
    if args.fs is not None:
        _check_rate(args, check_positive("--fs", args.fs), band, resolution)
    rides = []
    for k, (r, m, s) in enumerate(zip(runs, metas, speeds), 1):
        _progress(f"reading ride {k} of {n}, {r.name}")
        rides.append(read_run(r, m, speed=s, fs=args.fs, resolution_hz=resolution))
        _check_rate(args, rides[-1].sample_rate_hz, band, resolution, f"sample rate of {r.name}")
    capped = {run_band(args, band, ride.sample_rate_hz) for ride in rides}
    if len(capped) > 1:
        # One band serves every ride: the default top capped at 0.4·fs differs between their rates.
        k = min(range(n), key=lambda i: rides[i].sample_rate_hz)
        raise FreqscootError("--fmax", MISSING, f"is needed with --fmin for rides of different rates: the default top "
                             f"{band[1]:g} Hz is above 0.4·fs = {0.4 * rides[k].sample_rate_hz:.4g} Hz of {runs[k].name}; give "
                             "--fmax at most that, or leave --fmin out (the default band is capped per ride)")
    band = capped.pop()
    j = diagnose_rides(rides, args.config, names=[str(r) for r in runs], band=band, resolution_hz=resolution,
                       wheel_tolerance=args.wheel_tolerance, speed_tolerance=args.speed_tolerance,
                       progress=_progress)
    result = j.to_dict()
    if args.json:
        write_text(args.json, json.dumps(result, indent=2) + "\n", field="--json")
    if args.report:
        _progress(f"writing {args.report}")
        write_joint_report(j, args.report)
    for ride in result["rides"]:
        for note in ride["data_notes"]:
            print(f"note: {ride['run']}: {note}", file=sys.stderr)
        op = ride["operating_point"]
        print(f"{ride['run']}: {op['speed_kmh']:g} km/h, road class {ride['road']['class']}, error "
              f"{ride['error_db']['before']:.2f} dB -> {ride['error_db']['after']:.2f} dB", file=sys.stderr)
        if ride["road"].get("class_note"):
            print(f"{ride['run']}: road: {ride['road']['class_note']}", file=sys.stderr)
    from .report import _value

    for fd, ex in zip(result["findings"], result["extensions"]):
        fr = "" if fd["frequency_hz"] is None else f" at {fd['frequency_hz']:.2f} Hz"
        params = "; ".join(f"{p} = {_value(v)}" for p, v in ex["parameters"].items()
                           if not p.endswith("_per_ride") and v is not None and not isinstance(v, bool))
        gains = ", ".join(f"{g:.2f}" for g in fd["evidence"].get("gain_db_per_ride", []))
        print(f"shared: {fd['cause']}{fr} ({', '.join(fd['channels'])}): {params}{interval_clause(fd)}; found alone in "
              f"{len(fd['rides_found_alone'])} of {len(result['rides'])} rides"
              f"{other_parameter_clause(fd, lambda r: ', '.join(Path(result['rides'][i]['run']).name for i in r))}; "
              f"mean |dB| error gain per ride {gains} dB (accepted on the chi-square, which it lowers in every "
              "ride; the |dB| error weighs the bins otherwise and can rise a little)",
              file=sys.stderr)
    for c in result["consistent_with_model"]:
        print(f"shared, consistent with the model ({c['cause']}, not a finding): {c['statement']}", file=sys.stderr)
    for ns in result["not_shared"]:
        print(f"not shared: {ns['cause']} (rides {', '.join(str(i + 1) for i in ns['rides'])}): {ns['reason']}",
              file=sys.stderr)
    print(f"joint error {result['error_db']['before']:.2f} dB -> {result['error_db']['after']:.2f} dB; wrote {_wrote(args)}",
          file=sys.stderr)


def add_parser(subparsers):
    """Register ``diagnose`` on an argparse ``subparsers`` object; returns the parser."""
    p = subparsers.add_parser("diagnose", help="measured run vs model: findings, fitted extensions, error gain")
    p.add_argument("run", metavar="RUN.csv", nargs="+",
                   help="measured run (.csv, .mat, .tdms); several: rides of one scooter diagnosed jointly")
    p.add_argument("--meta", metavar="RUN.toml", action="append",
                   help="sidecar (default: RUN with suffix .toml); once per run")
    p.add_argument("--config", metavar="CASE", help="model case or TOML (default: the paper case nearest in tire pressure)")
    p.add_argument("--json", metavar="OUT.json", help="diagnosis as JSON (at least one of --json, --report, --spectra)")
    p.add_argument("--report", metavar="OUT.pdf", help="PDF report")
    p.add_argument("--spectra", metavar="OUT.csv", help="one run: the measured PSD (with its 95 %% interval) and the "
                   "model before/after per channel, as CSV [(m/s²)²/Hz]")
    p.add_argument("--resolution", type=float, metavar="HZ", help="Welch bin spacing (default 0.5 Hz)")
    p.add_argument("--fmin", type=float, metavar="HZ", help="trusted band low edge (default 1 Hz)")
    p.add_argument("--fmax", type=float, metavar="HZ",
                   help="trusted band high edge (default 100 Hz, capped at 0.4·fs; a larger value is refused)")
    p.add_argument("--speed", metavar="FILE", action="append",
                   help="speed trace (once per run): CSV on the run's clock (time + speed columns, units "
                   "in the header) or GPX (aligned by the sidecar's start_time); speed_kmh then optional")
    p.add_argument("--fs", type=float, metavar="HZ", help="resample the run onto this rate, at most its own (default: its own mean rate)")
    p.add_argument("--wheel-tolerance", type=float, metavar="FRACTION",
                   help="relative uncertainty of the wheel rotation frequency about v/(πD) searched for wheel lines "
                   "(default 0.06: speed and wheel size known; up to 0.3 when the wheel size is not known)")
    p.add_argument("--speed-tolerance", type=float, metavar="FRACTION",
                   help="relative error the logged speed may have, searched for a speed error (default 0.25: a "
                   "speedometer set for the wrong wheel size; about 0.03 for a GNSS speed, below the 5 %% "
                   "named: no speed error is then sought)")
    p.set_defaults(func=cmd_diagnose)
    return p
