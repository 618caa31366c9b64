"""``freqscoot inspect RUN.csv [--meta RUN.toml] [--speed FILE] [--fs HZ]``: what would be read.

Prints the file's columns (with the units their headers state), how it was parsed, then
-- if the sidecar allows -- the mapping, rate, jitter, gaps, tilt and speed statistics,
i.e. every data note, so a sidecar can be fixed before diagnosing; and the other axes kept
for the diagnosis (``MeasuredRun.axes``: horizontal components, gyroscope rates). Registered by
:func:`add_parser` (the main CLI's plug-in loop).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import missing_input


def _layout_lines(path: Path, meta: str | None = None) -> list[str]:
    from .formats import app_layout, read_text_table
    from .io import NO_HEADER_HINT, read_sidecar

    if path.suffix.lower() not in (".csv", ".txt"):
        return []
    # A headerless file's column names are the sidecar's (read_run reports a bad sidecar itself).
    meta_path = Path(meta) if meta is not None else path.with_suffix(".toml")
    sidecar = read_sidecar(meta_path) if missing_input(meta_path, "sidecar") is None else {}
    names = sidecar.get("columns")
    table = read_text_table(path, names=names, no_header_hint=NO_HEADER_HINT)
    rows = len(next(iter(table.columns.values())))
    delim = "tab" if table.delimiter == "\t" else repr(table.delimiter)
    head = f"file: {path.name}: {rows} rows, encoding {table.encoding}, delimiter {delim}, decimal {table.decimal!r}"
    lines = [head + (f", {len(table.preamble)} preamble line(s)" if table.preamble else "")]
    layout = app_layout(table.columns)
    if layout:
        lines.append(f"layout: {layout}")
    time_name = _time_name(sidecar, table.columns, path)
    for name, col in table.columns.items():
        finite = col[col == col] if col.dtype.kind == "f" else col
        rng = _range_text(float(finite.min()), float(finite.max())) if finite.size else "no finite value"
        role = " (time column)" if name == time_name else ""
        lines.append(f"  column {name!r}{role}: unit {_unit_text(sidecar, meta_path, path, name, bool(role))}, {rng}")
    return lines


def _time_name(sidecar: dict, columns: dict, path: Path) -> str | None:
    """The column the reader takes as the run's clock, or None (none, or one it refuses: reading
    the run then says why)."""
    from ..errors import FreqscootError
    from .io import _time_column

    try:
        return _time_column(sidecar, columns, path.name)
    except FreqscootError:
        return None


def _unit_text(sidecar: dict, meta_path: Path, path: Path, name: str, is_time: bool) -> str:
    """The unit a column is read in, as the reader decides it, with where it comes from: the
    header's; for the time column the sidecar's ``[units]`` entry or seconds (the default); for a
    column whose header states no unit, or one that is no acceleration unit where the sidecar gives
    the channel's (which the reader then uses), :func:`_sidecar_unit`."""
    from .formats import acceleration_factor, base_name, header_unit, time_factor
    from .io import _time_unit

    stated = header_unit(name)
    if is_time:
        if time_factor(name) is not None:
            return stated
        spec = sidecar.get("units")
        key = next((k for k in (name, base_name(name)) if isinstance(spec, dict) and k in spec), None)
        if key is not None and _time_unit(sidecar, name) is not None:
            return f"{spec[key]} (sidecar units.{key})"
        return "s (default)"
    if stated is None:
        return _sidecar_unit(sidecar, meta_path, path, name)
    if acceleration_factor(stated) is None:
        given = _sidecar_unit(sidecar, meta_path, path, name)
        if "(sidecar " in given:
            return f"{given}; the header's {stated!r} is not read"
    return stated


def _sidecar_unit(sidecar: dict, meta_path: Path, path: Path, name: str) -> str:
    """The unit the sidecar gives a column whose header states none, with where it comes from
    (``deg/s ([gyro] units)``), or ``-``: a gyroscope column of the run's own file read in the
    ``[gyro]`` table's ``units`` (default rad/s); a channel mapped in ``[channels]``, the ``units``
    entry that applies to it, else m/s² (the reader's default)."""
    from .formats import base_name
    from .gyro import DEFAULT_RATE_UNIT, gyro_file
    from .io import LOCATIONS, _unit_spec

    gyro = sidecar.get("gyro") if isinstance(sidecar.get("gyro"), dict) else {}
    other = gyro_file(sidecar, meta_path)          # as read_gyro: a [gyro] file naming the run is the run
    own_file = other is None or other.resolve() == path.resolve()
    if own_file and (name in gyro or base_name(name) in gyro):
        return f"{gyro['units']} ([gyro] units)" if "units" in gyro else f"{DEFAULT_RATE_UNIT} ([gyro] default)"
    channels = sidecar.get("channels") if isinstance(sidecar.get("channels"), dict) else {}
    location = channels.get(name, channels.get(base_name(name)))
    if not channels and base_name(name) in LOCATIONS:
        location = base_name(name)    # without [channels] a column named as a location is its channel
    if not isinstance(location, str):
        return "-"                    # the sidecar's acceleration units apply to the channels only
    given = _unit_spec(sidecar, name, location)
    return f"{given[1]} (sidecar {given[0]})" if given is not None else "m/s² (default)"


def _range_text(lo: float, hi: float) -> str:
    """``lo .. hi`` to 6 significant digits, or as many more as it takes for two different values
    to print differently (a unix-time column read "1.58095e+09 .. 1.58095e+09")."""
    digits = 6
    if lo != hi and np.isfinite(lo) and np.isfinite(hi):
        digits = max(6, min(17, 6 + int(np.ceil(np.log10(max(abs(lo), abs(hi)) / (hi - lo))))))
    return f"{lo:.{digits}g} .. {hi:.{digits}g}"


def cmd_inspect(args) -> None:
    """Handler: print the layout, then the read run's summary and notes."""
    from . import read_run

    path = Path(args.run)
    problem = missing_input(path, "data file")
    if problem is not None:
        from ..errors import FreqscootError
        raise FreqscootError("path", str(path), problem)
    for line in _layout_lines(path, args.meta):
        print(line)
    run = read_run(path, args.meta, speed=args.speed, fs=args.fs)
    mapping = run.metadata.get("channels")
    print(f"channels: {', '.join(run.locations)}" + (f" (from [channels] {dict(mapping)})" if mapping else ""))
    if run.axes:
        print("axes (levelled frame, same samples as the channels): " + ", ".join(
            f"{k} {float(np.std(x)):.3g} {'rad/s' if '_gyro_' in k else 'm/s²'} rms" for k, x in run.axes.items()))
    ranges = run.segment_ranges
    print(f"rate: {run.sample_rate_hz:.6g} Hz; {run.n_samples} samples = {run.duration_s:.4g} s usable in "
          f"{len(ranges)} segment(s) (longest {max(b - a for a, b in ranges) / run.sample_rate_hz:.4g} s)")
    dist = run.speed_distribution
    if dist:
        gnss = getattr(run.speed_profile, "gnss", False)
        print(f"speed: mean {dist['mean_kmh']:.1f} km/h, p10 {dist['p10_kmh']:.1f}, p90 {dist['p90_kmh']:.1f}, "
              f"{dist['share_excluded']:.1%} excluded"
              + ("; a GNSS track: diagnose takes it as known (no speedometer error sought; --speed-tolerance)"
                 if gnss else ""))
    else:
        print(f"speed: {run.speed_kmh:g} km/h (sidecar)")
    print(f"operating point: {run.tire_pressure_bar:g} bar, {run.rider_mass_kg:g} kg")
    for n in run.notes:
        print(f"note [{getattr(n, 'kind', 'format')}]: {n}")


def add_parser(subparsers):
    """Register ``inspect`` on an argparse ``subparsers`` object; returns the parser."""
    p = subparsers.add_parser("inspect", help="what would be read from a run: columns, mapping, rate, jitter, gaps, "
                              "tilt, speed")
    p.add_argument("run", metavar="RUN.csv", help="measured run (.csv, .txt, .mat, .tdms)")
    p.add_argument("--meta", metavar="RUN.toml", help="sidecar (default: RUN with suffix .toml)")
    p.add_argument("--speed", metavar="FILE", help="speed trace: CSV on the run's clock, or GPX (sidecar start_time)")
    p.add_argument("--fs", type=float, metavar="HZ", help="resample onto this rate (default: the record's own)")
    p.set_defaults(func=cmd_inspect)
    return p


