"""Reading measured (or simulated) accelerometer runs.

A *run* is a data file plus a TOML *sidecar* with the operating conditions. The data
file holds a time vector and one acceleration vector per channel:

* **CSV** (``.csv``, ``.txt``): one header row of column names (or, for a logger that writes
  none, the sidecar's ``columns`` list), then one row per sample;
  blank lines and lines starting with ``#`` are skipped. Encoding, delimiter, decimal
  comma, preamble lines, trailing separators and units in the header are detected
  (:mod:`freqscoot.measured.formats`; phyphox and Sensor Logger exports included).
  ``freqscoot simulate`` writes ``RUN.csv`` with header
  ``time_s,front_hub,rear_hub,deck,handlebar`` [s, m/s^2].

* **MATLAB** (``.mat``, v4 to v7; v7.3/HDF5 is not supported): top-level numeric vectors
  (``1 x n`` or ``n x 1``), one named like a time column and one per channel, e.g.
  ``save('RUN.mat', 'time_s', 'deck', 'handlebar', '-v7')``. Variables that are not
  numeric vectors (strings, matrices, structs, scalars) are ignored with a note.
* **NI TDMS** (``.tdms``, optional ``npTDMS`` package, ``pip install 'freqscoot[tdms]'``):
  every channel of every group is a column named after the channel (``group/channel``
  if two groups use the same name). Without a time channel, the channels'
  ``wf_increment`` property [s] gives the sample rate. Timestamp channels are converted
  to seconds from the first sample.

Real recordings (issue #9): non-uniform clocks are resampled and NaN runs or pauses split
the run into segments (:mod:`~freqscoot.measured.clocks`), several columns on one location
form a triaxial sensor projected on the vertical (:mod:`~freqscoot.measured.triaxial`), a
speed trace may come as a column, a file or a GPX track (:mod:`~freqscoot.measured.speed`);
every step leaves a :class:`~freqscoot.measured.notes.Note` with its kind. A record with
one uniform clock and no missing sample is read exactly as before.

The sidecar (default: the data file's path with suffix ``.toml``; ``meta=`` overrides)::

    speed_kmh = 15.0              # required, (0, 200] km/h, unless a speed trace is given
    tire_pressure_bar = 2.5       # required, (0, 20] bar (the tire law's range is checked later)
    rider_mass_kg = 75.0          # required, (20, 200] kg
    sample_rate_hz = 1000.0       # optional; checked against the time column
    time_column = "t_s"           # optional; default time_s, else time, else t
    columns = ["t_s", "acc_z"]    # optional: names of a headerless text file's columns, in order
    units = "g"                   # optional, "m/s2" (default) or "g" for all channels ...
    # [units]                     # ... or per channel (column or location name;
    # acc_z = "g"                 #     "default" for the rest)
    [channels]                    # optional: column name -> location; if absent,
    acc_z = "deck"                #   columns named like a location map to themselves
    bar_z = "handlebar"
    # [gyro]                      # optional: gyroscope columns -> location, :mod:`~freqscoot.measured.gyro`
    # file = "RUN_Gyro.csv"       #   (optional second file on the run's clock)

Locations are ``front_hub``, ``rear_hub``, ``deck`` and ``handlebar`` (any subset). A triaxial
location also yields its two horizontal components and, with a ``[gyro]`` table, its rates in
the levelled frame, in ``MeasuredRun.axes``. Every
other key of the sidecar (``case``, ``road_class``, ``seed``, ...) is kept in
``MeasuredRun.metadata``. Input files are only ever opened for reading.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from collections import Counter
from dataclasses import dataclass, field, replace
from os import PathLike
from pathlib import Path
from typing import Any, Callable, NamedTuple

import numpy as np

from freqscoot.errors import MISSING, FreqscootError, check_positive, missing_extra
from freqscoot.files import decode_text, missing_input
from freqscoot.measured.checks import (
    MAX_CLIPPED_FRACTION,
    MAX_TIMING_JITTER,
    RATE_EXACT,
    STANDARD_GRAVITY,
    check_clipping,
    check_duration,
    check_magnitude,
    check_monotonic_time,
    check_record,
    check_unmapped_columns,
    remove_offset,
)

__all__ = [
    "LOCATIONS",
    "TIME_COLUMNS",
    "REQUIRED_KEYS",
    "MeasuredRun",
    "read_sidecar",
    "read_run",
]

#: Accelerometer locations known to the model.
LOCATIONS = ("front_hub", "rear_hub", "deck", "handlebar")
#: Time column names tried in order when the sidecar gives no ``time_column``.
TIME_COLUMNS = ("time_s", "time", "t")
#: Sidecar keys every run must have (the operating point the model is evaluated at).
REQUIRED_KEYS = ("speed_kmh", "tire_pressure_bar", "rider_mass_kg")
#: Sidecar keys the reader acts on; any other key is kept as metadata, unless it is so close
#: to one of these that it is almost surely a misspelling (``unit`` for ``units``).
READ_KEYS = REQUIRED_KEYS + ("sample_rate_hz", "time_column", "units", "channels", "orientation", "start_time",
                             "gyro", "columns")
#: Added to the "needs a header row" refusal of a CSV run: how to name the columns without editing the file.
NO_HEADER_HINT = ("; or name them, one per column in file order, with the sidecar's columns key: "
                  'columns = ["time", "acc_x", "acc_y", "acc_z"]')

@dataclass(frozen=True, eq=False)
class MeasuredRun:
    """One checked accelerometer run, in SI units.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Timestamps [s], strictly increasing and uniform within each segment (across a segment
        boundary they jump: forward over a gap, back where the logger's clock stepped back).
    sample_rate_hz : float
        Sample rate [Hz].
    channels : dict of str to ndarray, shape (n,)
        Mean-free accelerations [m/s^2] keyed by location, in ``LOCATIONS`` order.
        Arrays are read-only: copy before modifying.
    speed_kmh, tire_pressure_bar, rider_mass_kg : float
        Operating point from the sidecar [km/h], [bar], [kg].
    metadata : dict
        The whole sidecar as parsed.
    source : dict of str to Path
        ``{"data": <data file>, "meta": <sidecar>}``.
    notes : tuple of str
        What the checks found or changed (offsets removed, unit conversions, ignored
        columns, mild clipping, ...); each is a :class:`~freqscoot.measured.notes.Note`
        (a ``str`` with ``kind`` and ``numbers``) when made by the reader.
    segments : tuple of (int, int)
        ``[start, stop)`` ranges of gap-free segments in the arrays; empty = one segment.
        Across a segment boundary ``time_s`` jumps (the gap) and the samples do not join.
    speed_profile : SpeedProfile or None
        The speed trace, on the run's clock.
    speed_samples_m_s : ndarray, shape (n,), or None
        Speed [m/s] at every (used) sample; ``speed_kmh`` is then its mean.
    clock_origin_s : float
        What was subtracted from the file's time column [s] (integer ns/µs/ms clocks start at 0).
    speed_stats : dict or None
        ``{"mean_kmh", "p10_kmh", "p90_kmh", "share_excluded"}`` of the speed trace.
    axes : dict of str to ndarray, shape (n,)
        The run's other axes, on the same samples and segments as ``channels``, mean removed:
        ``"<location>_x"``, ``"<location>_y"`` [m/s²], the horizontal components of a triaxial
        location in its levelled frame (:func:`~freqscoot.measured.triaxial.level_axes`;
        ``_x`` only for a biaxial one), and ``"<location>_gyro_x/_y/_z"`` [rad/s], its
        gyroscope rotated into that frame (``_z`` about the vertical), when the sidecar has a
        ``[gyro]`` table (:mod:`~freqscoot.measured.gyro`). Empty for single-axis channels.
    """

    time_s: np.ndarray
    sample_rate_hz: float
    channels: dict[str, np.ndarray]
    speed_kmh: float
    tire_pressure_bar: float
    rider_mass_kg: float
    metadata: dict[str, Any]
    source: dict[str, Path]
    notes: tuple[str, ...] = ()
    segments: tuple = ()
    speed_profile: Any = None
    speed_samples_m_s: np.ndarray | None = None
    clock_origin_s: float = 0.0
    speed_stats: dict | None = None
    axes: dict = field(default_factory=dict)

    @property
    def segment_ranges(self) -> tuple[tuple[int, int], ...]:
        """``[start, stop)`` sample ranges of the uniform, gap-free segments (one if no gap)."""
        return tuple(self.segments) if self.segments else ((0, self.n_samples),)

    def segment_channels(self) -> list[dict[str, np.ndarray]]:
        """The channels cut into their segments (views), one dict per segment."""
        return [{c: x[a:b] for c, x in self.channels.items()} for a, b in self.segment_ranges]

    @property
    def speed_distribution(self) -> dict | None:
        """``{"mean_kmh", "p10_kmh", "p90_kmh", "share_excluded"}`` of a speed trace, else None."""
        return self.speed_stats

    def speed_bins(self):
        """Speeds ``v_k`` [m/s] and time weights ``w_k`` of the used samples; one bin at ``speed_kmh`` without a trace."""
        from freqscoot.measured.speed import speed_bins

        if self.speed_samples_m_s is None:
            return np.array([self.speed_kmh / 3.6]), np.array([1.0])
        return speed_bins(self.speed_samples_m_s)

    @property
    def n_samples(self) -> int:
        """Number of samples per channel."""
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        """Record length ``n / fs`` [s] (the span a spectral estimate can use)."""
        return self.n_samples / self.sample_rate_hz

    @property
    def locations(self) -> tuple[str, ...]:
        """Locations present, in ``LOCATIONS`` order."""
        return tuple(self.channels)


class _Table(NamedTuple):
    """What a format reader hands to the common assembly."""

    columns: dict[str, np.ndarray]  # numeric 1-D columns in file order
    increments: dict[str, float]  # sampling interval [s] per column, where the file states it
    notes: list[str]
    text_cells: dict | None = None  # column -> (line, cell) of its first text cell, read as NaN (text files)


def _malformed(path: Path, exc: Exception) -> FreqscootError:
    # Parser messages can span lines; the CLI prints errors as one line.
    detail = " ".join(str(exc).split())[:200]
    return FreqscootError("path", str(path), f"cannot be read ({type(exc).__name__}: {detail})")


def read_sidecar(path: str | PathLike) -> dict[str, Any]:
    """Parse a TOML sidecar.

    Parameters
    ----------
    path : path-like
        The ``.toml`` file.

    Returns
    -------
    dict
        Its content.

    Raises
    ------
    FreqscootError
        If the file is missing or is not valid TOML.
    """
    path = Path(path)
    problem = missing_input(path, "sidecar TOML")
    if problem is not None:
        raise FreqscootError(
            "meta", str(path), f"{problem}; write RUN.toml next to the data file "
            "or name it (--meta on the command line, meta= in Python)"
        )
    raw = path.read_bytes()
    try:
        # A UTF-8 byte-order mark (Windows Notepad writes one) is no TOML statement; the data
        # files' reader skips it too, and reads UTF-16 with its mark (Notepad's "Unicode"), as here.
        text = decode_text(raw)
    except UnicodeDecodeError as exc:
        # It read "invalid TOML ('utf-8' codec can't decode byte 0xd5 in position 0: ...)".
        raise FreqscootError("meta", str(path), f"is not text: byte {exc.start} is not UTF-8 (nor is the file "
                             "UTF-16 with a byte-order mark); a sidecar is a TOML text file, saved as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise FreqscootError("meta", str(path), f"invalid TOML ({' '.join(str(exc).split())})"
                             f"{_bare_key_hint(text, str(exc)) or _twice_hint(text, str(exc))}") from None


def _bare_key_hint(text: str, message: str) -> str:
    """What to write when a TOML error is at a key that is a column name with spaces or brackets,
    unquoted (``AccX [m/s^2] = "deck"``, as a header writes it), else ""."""
    at = re.search(r"at line (\d+)", message)
    lines = text.splitlines()
    if at is None or not 0 < int(at.group(1)) <= len(lines):
        return ""
    bare = re.match(r"""^\s*([^"'=#\s\[][^=#"']*?)\s*=(.*)$""", lines[int(at.group(1)) - 1])
    if bare is None or re.fullmatch(r"[A-Za-z0-9_.-]+", bare.group(1)):
        return ""
    return f'; a key that is more than letters, digits, _ and - (a column name): write it in quotes: ' \
        f'"{bare.group(1)}" ={bare.group(2)}'


def _twice_hint(text: str, message: str) -> str:
    """What to write when a TOML error is a key given twice, else "": a value and a table of one
    name (``units = "g"`` and ``[units] time = "ms"``, as the sidecar's comments offer both) or two
    values of one key."""
    at = re.search(r"Cannot overwrite a value \(at line (\d+)", message)
    lines = text.splitlines()
    if at is None or not 0 < int(at.group(1)) <= len(lines):
        return ""
    line = lines[int(at.group(1)) - 1].strip()
    table = re.fullmatch(r"\[\s*([A-Za-z0-9_-]+)\s*\]", line)
    if table is not None:
        name = table.group(1)
        default = ' (for units: its default = "g" in the table)' if name == "units" else ""
        return (f"; {name!r} is both a value and the table [{name}] on line {at.group(1)}: give it once, "
                f"as the table{default}")
    key = re.match(r"""^\s*("[^"]*"|'[^']*'|[A-Za-z0-9_.-]+)\s*=""", line)
    return f"; {key.group(1)} is given twice (line {at.group(1)}): keep one" if key else ""


def sidecar_inputs(meta: str | PathLike) -> list[Path]:
    """The files a sidecar names besides its run (its ``[gyro] file``), resolved as :func:`read_run`
    resolves them: inputs that no output may overwrite (:func:`freqscoot.files.check_not_input`).
    A sidecar that cannot be read names none here; :func:`read_run` then says what is wrong with it."""
    from freqscoot.measured.gyro import gyro_file

    try:
        sidecar = read_sidecar(meta)
    except FreqscootError:
        return []
    path = gyro_file(sidecar, Path(meta))
    return [] if path is None else [path]


def _read_csv(path: Path, names=None) -> _Table:
    from freqscoot.measured.formats import read_text_table

    table = read_text_table(path, names=names, no_header_hint=NO_HEADER_HINT)
    return _Table(table.columns, {}, list(table.notes), dict(table.text_cells))


def _read_mat(path: Path) -> _Table:
    from scipy.io import loadmat

    try:
        raw = loadmat(path, squeeze_me=True)
    except NotImplementedError:
        raise FreqscootError(
            "path", str(path), "MATLAB v7.3 (HDF5) files are not supported; save with save(..., '-v7')"
        ) from None
    except Exception as exc:  # scipy raises a variety of types on corrupt files
        raise _malformed(path, exc) from None
    columns, skipped = {}, []
    for name, value in raw.items():
        if name.startswith("__"):  # __header__, __version__, __globals__
            continue
        arr = np.asarray(value)
        if arr.ndim == 1 and arr.dtype.kind in "biuf":
            columns[name] = arr.astype(float)
        else:
            skipped.append(name)
    notes = [f"ignored MATLAB variable(s) that are not numeric vectors: {', '.join(skipped)}"] if skipped else []
    return _Table(columns, {}, notes)


def _read_tdms(path: Path) -> _Table:
    try:
        from nptdms import TdmsFile
    except ImportError:
        raise missing_extra("path", "npTDMS", "tdms", value=str(path)) from None
    import logging

    class _Collect(logging.Handler):
        def emit(self, record):
            said.append(" ".join(record.getMessage().split()))

    # npTDMS logs its complaints about a damaged file ("Last segment metadata is incomplete") to
    # stderr through logging, lines in its own format next to the CLI's one-line error: keep them
    # as the read's notes instead.
    said: list[str] = []
    handler = _Collect(logging.WARNING)
    loggers = [logging.getLogger(name) for name in list(logging.Logger.manager.loggerDict)
               if name == "nptdms" or name.startswith("nptdms.")]     # each module has its console handler
    saved = [(lg, lg.handlers[:], lg.propagate) for lg in loggers]
    for lg in loggers:
        lg.handlers[:] = [handler]
        lg.propagate = False
    try:
        tdms = TdmsFile.read(path)
    except Exception as exc:  # npTDMS raises plain ValueError/KeyError/struct.error on bad files
        raise _malformed(path, exc) from None
    finally:
        for lg, handlers, propagate in saved:
            lg.handlers[:] = handlers
            lg.propagate = propagate
    found = [(group.name, channel) for group in tdms.groups() for channel in group.channels()]
    counts = Counter(channel.name for _, channel in found)
    columns, increments, skipped = {}, {}, []
    for group, channel in found:
        name = channel.name if counts[channel.name] == 1 else f"{group}/{channel.name}"
        data = np.asarray(channel[:])
        if data.dtype.kind == "M":
            data = (data - data[0]) / np.timedelta64(1, "s")
        elif data.dtype.kind not in "biuf" or data.ndim != 1:
            skipped.append(name)
            continue
        columns[name] = data.astype(float)
        increment = channel.properties.get("wf_increment")
        if increment is not None and float(increment) > 0:
            increments[name] = float(increment)
    notes = [f"ignored non-numeric TDMS channel(s): {', '.join(skipped)}"] if skipped else []
    notes += [f"{path.name}: npTDMS: {m}" for m in dict.fromkeys(said)]
    return _Table(columns, increments, notes)


_READERS: dict[str, Callable[[Path], _Table]] = {".csv": _read_csv, ".mat": _read_mat, ".tdms": _read_tdms,
                                               ".txt": _read_csv}


def _check_misspelt_keys(sidecar: dict, meta_path: Path) -> None:
    import difflib

    for key in sidecar:
        if key in READ_KEYS:
            continue
        close = difflib.get_close_matches(key, READ_KEYS, n=1, cutoff=0.8)
        if close and close[0] not in sidecar:
            raise FreqscootError(key, sidecar[key], f"unknown key in sidecar {meta_path.name} (did you mean '{close[0]}'?)")


def _required_number(sidecar: dict, key: str, meta_path: Path) -> float:
    """The operating-point value ``key``, checked against the model's range for it (> 0 also
    where the schema allows 0: a run at no speed or pressure has nothing to compare)."""
    from freqscoot.config import allowed_range, check_value

    if key not in sidecar:
        # The speed may come from a trace instead (--speed, a speed column or a GPX file).
        others = ", ".join(k for k in REQUIRED_KEYS if k != "speed_kmh")
        what = ("a number within " + allowed_range(key, positive=True) + ", or a speed trace: --speed FILE (CSV on "
                "the run's clock or GPX) or a speed column" if key == "speed_kmh" else
                f"a number within {allowed_range(key, positive=True)}; the sidecar needs {others}, and speed_kmh "
                "or a speed trace")
        raise FreqscootError(key, MISSING, f"missing from sidecar {meta_path.name} (required: {what})")
    return check_value(key, sidecar[key], positive=True)


def _resolve(name: str, columns: dict) -> str | None:
    """The column a sidecar name means: as the header writes it, or without its unit part."""
    from freqscoot.measured.formats import base_name

    if name in columns:
        return name
    hits = [c for c in columns if base_name(c) == name]
    return hits[0] if len(hits) == 1 else None


def mapped_column(field: str, name: str, location: str, columns: dict, source: str, time_name: str | None) -> str:
    """The column a sidecar table entry ``name = location`` means (:func:`_resolve`); one-line errors
    naming ``field`` if it is missing from ``source`` or is the time column."""
    col = _resolve(name, columns)
    if col is None:
        raise FreqscootError(field, location, f"column {name!r} not in {source}; columns: {', '.join(columns)}")
    if col == time_name:
        raise FreqscootError(field, location, f"column {name!r} is the time column")
    return col


def _time_column(sidecar: dict, columns: dict, source: str) -> str | None:
    from freqscoot.measured.formats import app_layout, base_name, header_unit, time_factor

    name = sidecar.get("time_column")
    if name is None:
        layout = app_layout(columns)
        preferred = {"phyphox": ("Time (s)",), "sensor_logger": ("seconds_elapsed",)}.get(layout, ())
        found = next((c for c in (*preferred, *TIME_COLUMNS) if c in columns), None)
        if found is None:   # a time unit in the header: "TimestampAcc [ns]", "Time (s)", "time_ms"
            found = next((c for c in columns if time_factor(c) is not None
                          and base_name(c).lower().startswith(("time", "t_", "timestamp"))), None)
        if found is None:
            # A time column in another case ("TIME") or with a unit not read ("time [min]") was
            # ignored and the clock rebuilt from sample_rate_hz, its gaps and jitter lost.
            def unread_unit(c):
                b = base_name(c).lower()
                return (b.startswith(("time", "timestamp")) and "utc" not in b and header_unit(c) is not None
                        and time_factor(c) is None)
            near = next((c for c in columns if base_name(c).lower() in TIME_COLUMNS or unread_unit(c)), None)
            if near is not None and unread_unit(near):
                raise FreqscootError("time_column", MISSING, f"column {near!r} of {source} looks like the time column "
                                     f"but its unit {header_unit(near)!r} is not one freqscoot reads: write the time "
                                     "in s, ms, us or ns, e.g. 'time_s', 'time [ms]'")
            if near is not None:
                raise FreqscootError("time_column", MISSING, f"column {near!r} of {source} looks like the time column "
                                     f"but is not named {', '.join(TIME_COLUMNS)} (case matters); rename it or set "
                                     f"time_column = {near!r} in the sidecar")
        return found
    col = _resolve(name, columns) if isinstance(name, str) else None
    if col is None:
        raise FreqscootError("time_column", name, f"must be a column of {source}; columns: {', '.join(columns)}")
    unit = header_unit(col)
    if unit is not None and time_factor(col) is None and col.lower() not in TIME_COLUMNS:
        # "time [min]" named here was read as seconds (factor 1).
        raise FreqscootError("time_column", name, f"the unit {unit!r} of column {col!r} is not one freqscoot reads: "
                             "write the time in s, ms, us or ns (also spelt sec, seconds, milliseconds, microseconds, "
                             "nanoseconds)")
    return col


def _check_not_spectrum(columns: dict, time_name: str | None, source: str) -> None:
    """A `freqscoot psd` output (or any spectrum) given as a run: say so, do not 'diagnose' it."""
    from freqscoot.measured.formats import base_name, header_unit

    first = next(iter(columns))
    names = [first] if time_name is None else [time_name]
    for name in names:
        base, unit = base_name(name).lower(), header_unit(name)
        if base in ("frequency_hz", "frequency", "freq", "f", "f_hz") or unit == "hz":
            raise FreqscootError("path", source, f"this is a spectrum, not a time record (first column {name!r} is a "
                                 "frequency); give the accelerometer time record the spectrum was made from")


_SPEED = "speed"


def _channel_map(sidecar: dict, columns: dict, time_name: str | None, source: str) -> dict[str, list[str]]:
    """``{location: [column, ...]}`` in ``LOCATIONS`` order (several columns = a triaxial sensor),
    plus ``"speed": [column]`` when a column is mapped to the speed."""
    table = sidecar.get("channels")
    if table is None:
        mapping = _located_columns(columns, time_name)
        _refuse_misspelt_locations(mapping, columns, time_name)
    elif not isinstance(table, dict):
        raise FreqscootError("channels", table, "must be a table mapping column name = location")
    else:
        mapping: dict[str, list[str]] = {}
        for column, location in table.items():
            field = f"channels.{column}"
            if location not in LOCATIONS and location != _SPEED:
                raise FreqscootError(field, location, f"unknown location; allowed: {', '.join(LOCATIONS)} (or 'speed')")
            col = mapped_column(field, column, location, columns, source, time_name)
            if location == _SPEED and _SPEED in mapping:
                raise FreqscootError(field, location, f"speed already mapped from column {mapping[_SPEED][0]!r}")
            if location in LOCATIONS and (col in mapping.get(location, []) or len(mapping.get(location, [])) == 3):
                # A location is one column or the 2-3 axes of one sensor (the levelled frame is 3-D).
                cols = [*mapping[location], col]
                raise FreqscootError(field, location, f"a location takes one column, or the two or three axes of "
                                     f"one sensor, each once; {location} would get {len(cols)}: "
                                     f"{', '.join(map(repr, cols))}")
            mapping.setdefault(location, []).append(col)
    if not any(loc in mapping for loc in LOCATIONS):
        raise FreqscootError(
            "channels",
            MISSING,
            f"no accelerometer channel in {source}: name columns {', '.join(LOCATIONS)} or add a "
            f"[channels] table to the sidecar; columns: {', '.join(columns)}",
        )
    return {loc: mapping[loc] for loc in (*LOCATIONS, _SPEED) if loc in mapping}


def _located_columns(columns, time_name: str | None) -> dict[str, list[str]]:
    """``{location: [column]}`` without a ``[channels]`` table: a column named as a location, or as
    a location with its unit (``deck [g]``, ``front_hub (m/s^2)``: the header's unit is then read
    as a mapped column's is). Two columns for one location are refused, naming both."""
    from freqscoot.measured.formats import base_name, header_unit

    mapping: dict[str, list[str]] = {}
    for c in columns:
        if c == time_name:
            continue
        name = str(c)
        loc = name if name in LOCATIONS else base_name(name).strip() if header_unit(name) is not None else None
        if loc not in LOCATIONS:
            continue
        if loc in mapping:
            raise FreqscootError("channels", c, f"columns {mapping[loc][0]!r} and {c!r} are both {loc}: keep one, "
                                 "or map them in the sidecar's [channels] table")
        mapping[loc] = [c]
    return mapping


def _refuse_misspelt_locations(mapping: dict, columns, time_name: str | None) -> None:
    """Without a ``[channels]`` table a column is a channel only if it is named as a location (alone or
    with its unit, :func:`_located_columns`). A column whose name is a near miss of a location that has no channel
    (``handlbar``, ``Deck``) is almost surely that channel; ignoring it with a note would
    quietly diagnose one channel fewer, so it is refused with the fix in the message."""
    free = [loc for loc in LOCATIONS if loc not in mapping]
    taken = {c for cols in mapping.values() for c in cols}
    for c in columns:
        if c == time_name or c in taken:
            continue
        # Without its unit part: "deck (m/s²)", "front_hub [mg]" missed the cut-off and read "no
        # accelerometer channel" without the name they resemble.
        from freqscoot.measured.formats import base_name
        key = base_name(str(c)).strip().lower()
        near = difflib.get_close_matches(key, free, n=1, cutoff=0.8)
        if near:
            raise FreqscootError(
                "channels", c, f"column {c!r} is not a location name; did you mean {near[0]!r}? Rename the "
                f"column or map it in the sidecar's [channels] table (locations: {', '.join(LOCATIONS)})")


def _unit_factor(field: str, value: Any) -> float:
    from freqscoot.measured.formats import ACCEL_UNITS, acceleration_factor

    factor = acceleration_factor(value) if isinstance(value, str) else None
    if factor is None:
        raise FreqscootError(field, value, "must be 'm/s2', 'g' or 'mg' (also spelt "
                             f"{', '.join(repr(u) for u in ACCEL_UNITS if u not in ('m/s2', 'g', 'mg'))})")
    return factor


def _unit_spec(sidecar: dict, column: str, location: str):
    """(field, value) of the sidecar's unit for a column, or None."""
    from freqscoot.measured.formats import base_name

    spec = sidecar.get("units")
    if spec is None:
        return None
    if isinstance(spec, str):
        return ("units", spec)
    if not isinstance(spec, dict):
        raise FreqscootError("units", spec, "must be 'm/s2', 'g' or a table of them per column/location")
    for key in (column, base_name(column), location, "default"):
        if key in spec:
            return (f"units.{key}", spec[key])
    return None


def _check_unit_keys(sidecar: dict, columns: dict) -> None:
    from freqscoot.measured.formats import base_name

    spec = sidecar.get("units")
    if isinstance(spec, dict):
        known = set(columns) | {base_name(c) for c in columns} | set(LOCATIONS) | {"default", _SPEED}
        for key in spec:
            if key not in known:
                raise FreqscootError(f"units.{key}", spec[key], "key must be a column, a location or 'default'")
    elif spec is not None and not isinstance(spec, str):
        raise FreqscootError("units", spec, "must be 'm/s2', 'g' or a table of them per column/location")


def _acceleration_factor(sidecar: dict, column: str, location: str) -> float:
    """Factor to m/s² of a column: the sidecar's unit, else the header's, else m/s²."""
    from freqscoot.measured.formats import ACCEL_UNITS, acceleration_factor, header_unit

    given = _unit_spec(sidecar, column, location)
    stated = header_unit(column)
    header_factor = acceleration_factor(stated)
    if given is None:
        if stated is not None and header_factor is None:
            # "deck [mg]" was read as m/s² (1000× off) before mg was known; an unknown unit is not guessed.
            raise FreqscootError(f"units.{column}", stated, f"column {column!r} states a unit freqscoot does not "
                                 f"read as an acceleration (it reads {', '.join(ACCEL_UNITS)}); convert the column "
                                 "or give its unit in the sidecar's [units] table")
        return 1.0 if header_factor is None else header_factor
    factor = _unit_factor(*given)
    if header_factor is not None and header_factor != factor:
        raise FreqscootError(given[0], given[1], f"contradicts the header of column {column!r} ({stated}); "
                             "remove it from the sidecar or fix the header")
    return factor


def _speed_factor(sidecar: dict, column: str) -> float:
    from freqscoot.measured.formats import header_unit, speed_factor

    given = _unit_spec(sidecar, column, _SPEED)
    unit = given[1] if given is not None and given[0] != "units" else header_unit(column)
    factor = speed_factor(unit) if isinstance(unit, str) else None
    if factor is None:
        raise FreqscootError(f"units.{column}", MISSING if unit is None else unit, "a speed column needs its unit, 'km/h' or 'm/s', in [units] "
                             "or in its header")
    return factor


def _time_unit(sidecar: dict, name: str) -> float | None:
    """Factor to seconds [s/unit] that the sidecar's ``[units]`` table gives the time column ``name``,
    or None when it gives none (``[units] time = "ms"`` was accepted and ignored: the clock was read
    in seconds, 1000× slow). A unit that is no time unit, or one the header contradicts, is refused."""
    from freqscoot.measured.formats import TIME_UNITS, base_name, header_unit, time_factor

    spec = sidecar.get("units")
    if not isinstance(spec, dict):
        return None
    key = next((k for k in (name, base_name(name)) if k in spec), None)
    if key is None:
        return None
    value = spec[key]
    factor = TIME_UNITS.get(value.strip().lower()) if isinstance(value, str) else None
    if factor is None:
        raise FreqscootError(f"units.{key}", value, f"is the unit of the time column {name!r}: must be one of "
                             "'s', 'ms', 'us' or 'ns'")
    stated = time_factor(name)
    if stated is not None and stated != factor:
        raise FreqscootError(f"units.{key}", value, f"contradicts the header of the time column {name!r} "
                             f"({header_unit(name)}); remove it from the sidecar or fix the header")
    return factor


def _seconds(column: np.ndarray, name: str, table_increment: bool = False,
             factor: float | None = None) -> tuple[np.ndarray, float, str]:
    """Time [s] of a time column by its header unit (or ``factor`` [s/unit], the sidecar's), the
    origin subtracted [s], and the unit."""
    from freqscoot.measured.formats import header_unit, time_factor

    unit = header_unit(name) if time_factor(name) else "s" if factor is None else "sidecar"
    factor = factor or time_factor(name) or 1.0
    if column.dtype.kind == "i":
        # Integer clocks (ns since boot or epoch): subtract the first in integers, exactly.
        origin = int(column[0])
        return (column - origin).astype(float) * factor, origin * factor, unit
    return column.astype(float) * factor, 0.0, unit


def _speed_trace(sidecar, columns, mapping, time_raw, origin_s, speed_file):
    from freqscoot.measured.speed import check_speed_trace, read_speed_file

    if speed_file is not None:
        try:
            return read_speed_file(speed_file, clock_origin_s=origin_s, start_time=sidecar.get("start_time"))
        except FreqscootError as exc:
            if "no data rows" not in exc.allowed:
                raise
            # A phone's GNSS log of a ride without a fix is a header alone (24 of the public pavement
            # set's 608 sessions); the ride can still be read at a speed the user knows.
            raise FreqscootError(exc.field, exc.value, f"{exc.allowed}: a GNSS log with no fix? Give the speed "
                                 "as speed_kmh in the sidecar and leave --speed out") from None
    if _SPEED in mapping:
        col = mapping[_SPEED][0]
        return check_speed_trace(time_raw, columns[col] * _speed_factor(sidecar, col), f"column {col!r}", "speed")
    return None


#: Fewest samples [-] on each side of a step back for it to be a clock correction: the reader's
#: shortest usable run (4 consecutive samples). Rows out of order step back and on again within
#: a sample or two.
CLOCK_STEP_MIN_RUN = 4


def _check_clock_steps(time_s: np.ndarray, back: np.ndarray, before: np.ndarray, segments, label: str) -> None:
    """Refuse steps back that are rows out of order, not a clock correction: a correction is followed
    (and preceded) by a steady stretch of ``CLOCK_STEP_MIN_RUN`` samples at least; rows swapped step
    back and forward again within a sample or two."""
    length_at = {a: b - a for a, b in segments}
    for i, p in zip(back, before):
        ending = next((b - a for a, b in segments if a <= p < b), 0)
        if length_at.get(int(i), 0) < CLOCK_STEP_MIN_RUN or ending < CLOCK_STEP_MIN_RUN:
            raise FreqscootError(
                label, f"{float(time_s[i]):.9g} s at sample {int(i)} (counted from 0) after {float(time_s[p]):.9g} s",
                f"time must increase strictly (timestamp goes backwards and on again within "
                f"{CLOCK_STEP_MIN_RUN - 1} samples: rows out of order, not a clock correction; {back.size} step(s) back)")


def read_run(
    path: str | PathLike,
    meta: str | PathLike | None = None,
    *,
    resolution_hz: float | None = None,
    max_jitter: float = MAX_TIMING_JITTER,
    max_clipped_fraction: float = MAX_CLIPPED_FRACTION,
    speed: str | PathLike | None = None,
    fs: float | None = None,
) -> MeasuredRun:
    """Read, check and convert one run (CSV, MATLAB or TDMS data + TOML sidecar).

    Parameters
    ----------
    path : path-like
        Data file; the suffix (``.csv``/``.txt``, ``.mat``, ``.tdms``) selects the format.
    meta : path-like, optional
        Sidecar TOML; default ``path`` with suffix ``.toml``.
    resolution_hz : float, optional
        If given, also check that the run is long enough for a Welch PSD at this bin
        spacing [Hz] (:func:`~freqscoot.measured.checks.check_duration`); segments
        shorter than one Welch window are dropped with a note.
    max_jitter, max_clipped_fraction : float, optional
        Timestamps within ``max_jitter`` of an interval from a uniform grid are used as
        they are (no resampling); :func:`~freqscoot.measured.checks.check_clipping`'s limit.
    speed : path-like, optional
        Speed trace (CSV-like on the run's clock, or GPX), :mod:`freqscoot.measured.speed`.
    fs : float, optional
        Resample onto this rate [Hz] (default: the record's own mean rate, when resampling
        is needed at all).

    Returns
    -------
    MeasuredRun
        Channels in m/s² (``g`` and ``mg`` converted with ``checks.STANDARD_GRAVITY`` = 9.80665 m/s²),
        triaxial sensors projected on the vertical, uniform in time, mean removed, cut
        into gap-free segments, with the notes of everything done.

    Raises
    ------
    FreqscootError
        One line naming the field, channel or file: unsupported format, unreadable
        file, missing sidecar or sidecar key, unknown location, mapped column missing,
        nothing usable left, bad timestamps, sample-rate mismatch, heavy clipping,
        record too short, bad speed trace.
    """
    from freqscoot.measured.clocks import (GAP_INTERVALS, KEEP_RATE, MAX_STEPS_BACK, clock_statistics, find_segments,
                                           quantised_clock, resample_segments, steps_back)
    from freqscoot.measured.notes import Note, kind_of, note
    from freqscoot.measured.speed import MIN_SPEED_KMH, TRACE_HOLD_S, speed_statistics
    from freqscoot.measured.gyro import read_gyro

    data_path = Path(path)
    reader = _READERS.get(data_path.suffix.lower())
    if reader is None and not data_path.is_dir():       # a folder is said to be one, whatever its name
        raise FreqscootError("path", str(data_path), f"format must be one of {', '.join(_READERS)}")
    problem = missing_input(data_path, "data file")
    if problem is not None:
        raise FreqscootError("path", str(data_path), problem)
    meta_path = Path(meta) if meta is not None else data_path.with_suffix(".toml")
    sidecar = read_sidecar(meta_path)
    _check_misspelt_keys(sidecar, meta_path)
    operating_point = {key: _required_number(sidecar, key, meta_path) for key in REQUIRED_KEYS
                       if key != "speed_kmh" or key in sidecar}
    declared_rate = sidecar.get("sample_rate_hz")
    if declared_rate is not None:
        if isinstance(declared_rate, bool) or not isinstance(declared_rate, (int, float)):
            # A TOML string ("1000") was read as a number, unlike speed_kmh = "23".
            raise FreqscootError("sample_rate_hz", declared_rate, "must be a number [Hz]")
        declared_rate = check_positive("sample_rate_hz", declared_rate)
    if "start_time" in sidecar:
        # Checked whether or not a GPX trace uses it (a bad one passed unseen until a GPX came).
        from freqscoot.measured.speed import parse_start_time
        parse_start_time(sidecar["start_time"])
    if fs is not None:
        fs = check_positive("--fs", fs)

    names = sidecar.get("columns")
    if names is not None and reader is not _read_csv:
        raise FreqscootError("columns", names, f"names the columns of a text file without a header (.csv, .txt); "
                             f"a {data_path.suffix} file names its own")
    table = _read_csv(data_path, names) if reader is _read_csv else reader(data_path)
    notes = list(table.notes)
    columns = table.columns
    if not columns:
        raise FreqscootError("path", str(data_path), "holds no numeric column")
    time_name = _time_column(sidecar, columns, data_path.name)
    _check_not_spectrum(columns, time_name, data_path.name)
    mapping = _channel_map(sidecar, columns, time_name, data_path.name)
    _check_unit_keys(sidecar, columns)
    used = [c for cols in mapping.values() for c in cols]

    n = columns[used[0]].size
    for col in [time_name, *used]:
        if col is not None and columns[col].size != n:
            raise FreqscootError(col, f"{columns[col].size} samples", f"all channels must have the same length ({n})")

    origin_s = 0.0
    if time_name is not None:
        time_s, origin_s, _ = _seconds(columns[time_name], time_name, factor=_time_unit(sidecar, time_name))
        time_label = time_name
    else:
        stated = {table.increments[c] for c in used if c in table.increments}
        if len(stated) > 1:
            raise FreqscootError("wf_increment", sorted(stated), "mapped channels must share one sampling interval")
        if stated:
            rate, time_label = 1.0 / stated.pop(), "wf_increment"
        elif declared_rate is not None:
            rate, time_label = declared_rate, "sample_rate_hz"
        else:
            raise FreqscootError(
                "time_column",
                MISSING,
                f"{data_path.name} has no time column ({', '.join(TIME_COLUMNS)}) and the sidecar no sample_rate_hz",
            )
        time_s = np.arange(n) / rate
        notes.append(note("rate", f"no time column: time built from {time_label} ({rate:g} Hz)", rate_hz=rate))

    locations = [loc for loc in mapping if loc != _SPEED]
    gyro = read_gyro(sidecar, meta_path, columns, time_s, origin_s, mapping, mapped_column, _time_column, _seconds,
                     run_path=data_path)
    if gyro is not None:
        used += gyro.run_columns
        notes += gyro.notes
    factors = {col: _acceleration_factor(sidecar, col, loc) for loc in locations for col in mapping[loc]}
    for col in factors:
        # A text cell ("abc", "TRUE", "0x1F") is read as a gap; the gap note gives only its sample.
        if col in (table.text_cells or {}):
            line, cell = table.text_cells[col]
            notes.append(note("gap", f"column {col!r}: text {cell!r} at line {line} (the first such cell) read as a "
                              "missing sample", line=line))
    from freqscoot.measured.formats import ACCEL_UNITS

    by_factor: dict[float, list[str]] = {}
    for loc in locations:
        for f in dict.fromkeys(factors[c] for c in mapping[loc] if factors[c] != 1.0):
            by_factor.setdefault(f, []).append(loc if mapping[loc] == [loc] else f"{loc} ({', '.join(mapping[loc])})")
    for f, labels_c in by_factor.items():
        unit = next((u for u in ("g", "mg") if ACCEL_UNITS[u] == f), "the stated unit")
        notes.append(note("units", f"converted from {unit} to m/s² (× {f:g}): {', '.join(labels_c)}"))
    raw = {col: columns[col] * factors[col] for col in factors}
    labels = {loc: loc if mapping[loc] == [loc] else
              f"{loc} (column {mapping[loc][0]!r})" if len(mapping[loc]) == 1 else
              f"{loc} ({', '.join(mapping[loc])})" for loc in locations}

    def labels_of(col):
        loc = _loc_of(mapping, col)
        return labels[loc] if len(mapping[loc]) == 1 else f"{loc} (column {col!r})"

    for col in factors:
        check_magnitude(labels_of(col), raw[col])
    profile = _speed_trace(sidecar, columns, mapping, time_s, origin_s, speed)
    if profile is None and "speed_kmh" not in operating_point:
        _required_number(sidecar, "speed_kmh", meta_path)      # the usual "missing" message

    # --- usable samples: every mapped channel finite, moving, time finite.
    finite_t = np.isfinite(time_s)
    valid = finite_t.copy()
    if gyro is not None:
        raw.update(gyro.samples)
        labels.update({k: f"{k.split()[0]} (column {k.split(' ', 1)[1]!r})" for k in gyro.samples})
    for col in raw:
        valid &= np.isfinite(raw[col])
    n_nonfinite = int(n - valid.sum())
    first_bad = ""
    if n_nonfinite:
        i = int(np.argmax(~valid))
        where = [time_label] if not finite_t[i] else [labels_of(col) if col in factors else labels[col]
                                                       for col in raw if not np.isfinite(raw[col][i])]
        first_bad = f" (first at sample {i}, counted from 0: {', '.join(where)})"
    slow = no_speed = np.zeros(n, dtype=bool)
    if profile is not None:
        # The span of the samples with values: a last row cut off mid-write (a stamp of its first
        # digits, no values) made it "the run's 0--690217 s", and the trace another ride's.
        tt = time_s[valid] if valid.any() else time_s[finite_t]
        if tt.size and (profile.time_s[-1] < tt.min() - TRACE_HOLD_S or profile.time_s[0] > tt.max() + TRACE_HOLD_S):
            # Not "nothing usable": the trace is of another ride or on another clock.
            raise FreqscootError("--speed" if speed is not None else "speed", profile.source,
                                 f"its time span {profile.time_s[0]:.6g}-{profile.time_s[-1]:.6g} s does not overlap "
                                 f"the run's {tt.min():.6g}-{tt.max():.6g} s (on the run's clock): a trace of another "
                                 "ride, or on another clock")
        v_raw = profile.at(np.where(finite_t, time_s, 0.0))
        # Excluded: below walking pace, or without a speed (more than TRACE_HOLD_S outside the trace's span);
        # the second were counted as "below 6 km/h" (a trace cut short).
        slow = valid & ~(v_raw >= MIN_SPEED_KMH / 3.6)
        no_speed = slow & np.isnan(v_raw)
        valid &= ~slow

    back, before = steps_back(time_s, valid) if time_name is not None else (np.empty(0, dtype=int),) * 2
    if back.size and back.size <= MAX_STEPS_BACK * max(1, int(valid.sum()) - 1):
        # A clock stepped back (a logger's NTP correction): the samples go on, their stamps jump.
        # Each side is a stretch of its own; nothing is dropped and nothing joins across the step.
        jumps = time_s[before] - time_s[back]
        worst = int(np.argmax(jumps))
        notes.append(note("clock_step", f"{time_label}: the clock steps back {back.size} time(s), by up to "
                          f"{_duration_text(jumps[worst])} (at sample {int(back[worst])}, counted from 0): a clock correction "
                          "(NTP on a logger without a real-time clock), or recordings joined out of time order "
                          "(clips concatenated by a glob that does not sort by time); the run is split there",
                          n_steps_back=int(back.size), largest_step_back_s=float(jumps[worst])))
    else:
        back = None                   # none, or rows out of order: refused below as before
    qclock = quantised_clock(time_s, valid, name=time_label, breaks=back) if time_name is not None else None
    if qclock is not None:
        # Stamps coarser than the interval (repeated stamps): the instants of a steady sampler, rebuilt.
        time_s = qclock.time_s
        notes.append(_quantised_clock_note(qclock, time_label))
    simple = n_nonfinite == 0 and not slow.any() and fs is None and qclock is None and back is None
    if simple and time_name is not None:
        # The laboratory path: one uniform clock, every sample usable -- checked as before.
        check_monotonic_time(time_s, time_label)
        interval = (time_s[-1] - time_s[0]) / (n - 1)
        off = np.abs(time_s - (time_s[0] + interval * np.arange(n))) / interval
        simple = bool(off.max() <= max_jitter)

    channel_notes: list = []
    if simple:
        segments = [(0, n)]
        verticals, axes, axis_notes = _verticals(mapping, locations, raw, segments,
                                                 n / max(time_s[-1] - time_s[0], 1e-300), sidecar, gyro)
        for col in factors:
            if len(mapping[_loc_of(mapping, col)]) > 1:
                channel_notes += check_clipping(f"{_loc_of(mapping, col)} (column {col!r})", raw[col],
                                                max_fraction=max_clipped_fraction)
        checked = check_record(time_s, verticals, declared_rate_hz=declared_rate, time_name=time_label, labels=labels,
                               max_jitter=max_jitter, max_clipped_fraction=max_clipped_fraction)
        out_t, out_ch, out_seg, rate = checked.time_s, checked.channels, (), checked.sample_rate_hz
        out_axes = {k: x - np.mean(x) for k, x in axes.items()}
        notes += axis_notes + channel_notes + checked.notes
    else:
        if qclock is not None:
            segments, n_gaps, med = qclock.segments, qclock.n_time_gaps, qclock.interval_s
        else:
            segments, n_gaps, med = find_segments(time_s, valid, breaks=back)
        if back is not None:
            _check_clock_steps(time_s, back, before, segments, time_label)
        usable = sum(b - a for a, b in segments)
        longest = max((b - a for a, b in segments), default=0)
        if usable < 4 or longest < 4:
            # Also when the usable samples are scattered (every other one NaN): single samples
            # have no clock, and went on to a rate of NaN and "0 samples = 0 s at ... Hz".
            runs = f", in runs of at most {longest}" if usable >= 4 else ""
            raise FreqscootError("path", str(data_path), f"nothing usable: {usable} of {n} samples are finite, "
                                 f"moving and between gaps{runs} ({n_nonfinite} NaN/Inf/missing{first_bad}, "
                                 f"{_slow_text(slow, no_speed, profile)}); a run needs 4 or more consecutive ones")
        stats = clock_statistics(time_s, segments)
        rate_in = stats.rate_hz
        if fs is not None and fs > rate_in * (1 + RATE_EXACT):
            # Resampling up adds no content: the analysis band (to 0.4·fs) would then reach past what the
            # record holds (a 500 Hz run at --fs 2000 was diagnosed over 1-400 Hz, above its 250 Hz Nyquist).
            raise FreqscootError("--fs", f"{fs:g} Hz", f"is above the record's own rate, {rate_in:.6g} Hz (mean of "
                                 f"its {time_label} clock): resampling up adds nothing the record holds; give at most "
                                 "that rate, or leave --fs out (the record's own rate is used)")
        target = fs or declared_rate or rate_in
        if fs is None and declared_rate is not None:
            mismatch = abs(rate_in / declared_rate - 1)
            if mismatch > 0.01:
                raise FreqscootError("sample_rate_hz", declared_rate,
                                     f"disagrees with the {time_label} column ({rate_in:.6g} Hz mean over the "
                                     f"segments, {mismatch:.2%} off, allowed 1%); leave it out of the sidecar (the "
                                     f"clock gives the rate) or give --fs {_round_up(rate_in, 4, down=True):g} or lower")
        for col in factors:
            sel = np.concatenate([raw[col][a:b] for a, b in segments])
            channel_notes += check_clipping(f"{labels[_loc_of(mapping, col)]}" if len(mapping[_loc_of(mapping, col)]) == 1
                                            else f"{_loc_of(mapping, col)} (column {col!r})", sel,
                                            max_fraction=max_clipped_fraction)
        verticals, axes, axis_notes = _verticals(mapping, locations, raw, segments, rate_in, sidecar, gyro)
        out_t, res_ch, out_seg, m, n_resampled = resample_segments(
            time_s, {**verticals, **axes}, segments, target, rate_in, max_jitter=None if fs else max_jitter,
            keep_rate=KEEP_RATE if qclock is not None else None)
        longest_out = max((b - a for a, b in out_seg), default=0)
        if longest_out < 4:
            # --fs 0.001 on a 30 s run left 0 samples, and went on to NumPy's "Mean of empty slice"
            # warnings, an offset of nan and "0 samples = 0 s at 0.001 Hz".
            stretch = max(float(time_s[b - 1] - time_s[a]) for a, b in segments)
            raise FreqscootError("--fs" if fs is not None else "path", f"{target:g} Hz" if fs is not None else str(data_path),
                                 f"leaves {out_t.size} sample(s), at most {longest_out} in a row, of a record whose "
                                 f"longest gap-free stretch is {stretch:.4g} s; a run needs 4 or more consecutive "
                                 f"samples: give a rate of at least {_round_up(3 / stretch):.3g} Hz" if stretch > 0 else
                                 "leaves fewer than 4 consecutive samples")
        out_axes = {k: res_ch[k] - np.mean(res_ch[k]) for k in axes}
        rate = float(target)
        notes += axis_notes + channel_notes
        n_split = qclock.n_split if qclock is not None else 0
        if n_nonfinite or n_gaps or slow.any() or n_split:
            what = []
            if n_nonfinite:
                what.append(f"{n_nonfinite} NaN/Inf/missing sample(s){first_bad}")
            largest_gap_s = None
            if n_gaps:
                # The largest forward step between usable samples: a gap of days says another day's
                # recording was joined in, which the count alone does not.
                ok = valid & np.isfinite(time_s)
                steps = np.diff(time_s)[ok[1:] & ok[:-1]]
                largest_gap_s = float(steps.max()) if steps.size else None
                what.append(f"{n_gaps} time gap(s) > " + (f"q + {GAP_INTERVALS:g} intervals" if qclock is not None
                                                            else f"{GAP_INTERVALS:g} median intervals")
                            + ("" if largest_gap_s is None else f" (largest {_duration_text(largest_gap_s)})"))
            if n_split:
                what.append(f"{n_split} cut(s) where one steady-rate line did not hold a stretch's quantised stamps "
                            "(a sample dropped unseen, or the logger's clock slewed)")
            if slow.any():
                what.append(_slow_text(slow, no_speed, profile))
            tt = time_s[np.isfinite(time_s)]     # an "inf" time cell made it "of inf s"
            record_s = float(tt.max() - tt.min()) + 1.0 / rate_in
            notes.append(note("gap", f"{', '.join(what)}: run split into {len(out_seg)} segment(s), "
                              f"{out_t.size / rate:.4g} s usable of {record_s:.4g} s",
                              n_segments=len(out_seg), usable_s=out_t.size / rate, record_s=record_s,
                              n_nonfinite=n_nonfinite, n_time_gaps=n_gaps, n_clock_cuts=n_split,
                              **({} if largest_gap_s is None else {"largest_gap_s": largest_gap_s})))
        how = "cubic spline" + (f", anti-alias FIR and decimation by {m}" if m > 1 else "")
        if n_resampled:
            notes.append(note("resampled", f"{time_label}: resampled onto a uniform {rate:.6g} Hz grid ({how}); clock "
                              f"{rate_in:.6g} Hz mean, median interval {stats.median_interval_s:.6g} s, jitter "
                              f"{stats.jitter_rms:.3g} rms / {stats.jitter_max:.3g} max interval(s) off a uniform grid, "
                              f"interval spread {stats.interval_spread:.3g}",
                              rate_in_hz=rate_in, rate_hz=rate, jitter_rms=stats.jitter_rms,
                              jitter_max=stats.jitter_max, interval_spread=stats.interval_spread, decimation=m))
        out_ch = {}
        for loc in locations:
            out_ch[loc], offset_notes = remove_offset(labels[loc], res_ch[loc])
            notes += offset_notes
        out_seg = tuple(out_seg) if len(out_seg) > 1 else ()
    notes = [n_ if isinstance(n_, Note) else Note(n_, kind_of(n_)) for n_ in notes]
    notes = _units_warnings(notes)
    notes += [Note(x, "ignored") for x in check_unmapped_columns(columns, [time_name, *used])]

    speed_samples = dist = None
    if profile is not None:
        speed_samples = profile.at(out_t)
        share = float(slow.sum() / max(1, slow.sum() + valid.sum()))
        dist = speed_statistics(speed_samples, share)
        mean_kmh = dist["mean_kmh"]
        if "speed_kmh" in operating_point:
            notes.append(note("speed", f"speed from the trace ({profile.source}) replaces the sidecar's speed_kmh = "
                              f"{operating_point['speed_kmh']:g}", sidecar_kmh=operating_point["speed_kmh"]))
        operating_point["speed_kmh"] = mean_kmh
        notes.append(note("speed", f"speed trace {profile.source}: mean {mean_kmh:.1f} km/h, 10-90 % "
                          f"{dist['p10_kmh']:.1f}-{dist['p90_kmh']:.1f} km/h; {share:.1%} of the record below "
                          f"{MIN_SPEED_KMH:g} km/h{' or outside the trace' if no_speed.any() else ''} excluded",
                          **dist))
    if rate < 250.0:
        notes.append(note("band", f"sample rate {rate:.6g} Hz: spectra are usable up to 0.4·fs = {0.4 * rate:.4g} Hz",
                          fmax_hz=0.4 * rate, rate_hz=rate))

    for arr in (out_t, *out_ch.values(), *out_axes.values(), *([speed_samples] if speed_samples is not None else [])):
        arr.setflags(write=False)
    run = MeasuredRun(
        time_s=out_t,
        sample_rate_hz=rate,
        channels=out_ch,
        metadata=sidecar,
        source={"data": data_path, "meta": meta_path, **({"speed": Path(speed)} if speed is not None else {})},
        notes=tuple(notes),
        segments=out_seg,
        speed_profile=profile,
        speed_samples_m_s=speed_samples,
        clock_origin_s=origin_s,
        speed_stats=dist,
        axes=out_axes,
        **operating_point,
    )
    if resolution_hz is not None:
        if resolution_hz > rate / 2:
            # It read "resolution_hz = 0.5: must be <= fs/2 = 0.2 Hz" for a clock in ms read as seconds.
            from freqscoot.measured.formats import time_factor
            assumed = time_name is not None and time_factor(time_name) is None and _time_unit(sidecar, time_name) is None
            hint = (f"; the time column {time_name!r} states no unit and was read in seconds: if it is in ms, us or "
                    f"ns, say so in the sidecar ([units] {time_name} = \"ms\") or its header ('{time_name} [ms]')"
                    if assumed else "")
            raise FreqscootError("resolution_hz", resolution_hz, f"must be <= fs/2 = {rate / 2:.4g} Hz for the "
                                 f"{rate:.6g} Hz rate of {data_path.name} (--resolution on the command line){hint}")
        run = _drop_short_segments(run, resolution_hz)
    return run


def _round_up(x: float, digits: int = 3, *, down: bool = False) -> float:
    """``x`` > 0 rounded up (``down``: down) to ``digits`` significant digits: a bound printed as
    it is met ("at least 0.1 Hz" for 0.10001 Hz read as a rate that fails; "197.7 or lower" for a
    clock of 197.767 Hz)."""
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(x)))
    return (math.floor if down else math.ceil)(x * scale) / scale


def _slow_text(slow: np.ndarray, no_speed: np.ndarray, profile) -> str:
    """The samples a speed trace excluded, as a note says them: below walking pace, and (apart)
    those without a speed, outside the trace's time span."""
    from freqscoot.measured.speed import MIN_SPEED_KMH, TRACE_HOLD_S

    below = int(slow.sum() - no_speed.sum())
    parts = [f"{below} sample(s) below {MIN_SPEED_KMH:g} km/h"] if below or not no_speed.any() else []
    if no_speed.any():
        parts.append(f"{int(no_speed.sum())} sample(s) more than {TRACE_HOLD_S:g} s outside the speed trace's "
                     f"time span ({profile.time_s[0]:.6g}-{profile.time_s[-1]:.6g} s on the run's clock; within "
                     f"{TRACE_HOLD_S:g} s of its ends they take the end fix's speed)")
    return ", ".join(parts)


def _loc_of(mapping: dict, column: str) -> str:
    return next(loc for loc, cols in mapping.items() if column in cols)


def _verticals(mapping, locations, raw, segments, rate, sidecar, gyro):
    """One vertical per location (the column itself, or the triaxial projection), and the other
    axes of the multi-axis ones in their levelled frame: ``<loc>_x/_y`` [m/s²], ``<loc>_gyro_x/_y/_z``."""
    from freqscoot.measured.gyro import gyro_units_note
    from freqscoot.measured.triaxial import level_axes

    orientation = sidecar.get("orientation", {})
    if not isinstance(orientation, dict):
        raise FreqscootError("orientation", orientation, "must be a table: location = [gx, gy, gz]")
    out, axes, notes = {}, {}, []
    for loc in locations:
        cols = mapping[loc]
        if len(cols) == 1:
            if loc in orientation:
                raise FreqscootError(f"orientation.{loc}", orientation[loc], "needs a triaxial sensor (several "
                                     "columns mapped to the location)")
            out[loc] = raw[cols[0]]
            continue
        out[loc], horizontal, frame, n_ = level_axes(loc, {c: raw[c] for c in cols}, segments, rate,
                                                     orientation.get(loc))
        axes.update({f"{loc}_{k}": x for k, x in horizontal.items()})
        if gyro is not None and loc in gyro:
            rates = np.stack([raw[k] for k in gyro[loc]])
            W = frame.rotate(rates)
            axes.update({f"{loc}_gyro_{a}": W[i] for i, a in enumerate("xyz")})
            if loc not in orientation and len(cols) == 3:
                # The unit check needs gravity in the record (not a given orientation) and all three axes.
                unit_note = gyro_units_note(loc, np.stack([raw[c] for c in cols]), rates, segments, rate,
                                            gyro.units[loc])
                n_ = n_ + ([unit_note] if unit_note is not None else [])
        notes += n_
    return out, axes, notes


def _quantised_clock_note(qclock, time_label: str):
    """The ``quantised_clock`` note of a rebuilt clock (:class:`~freqscoot.measured.clocks.QuantisedClock`)."""
    from freqscoot.measured.clocks import GAP_INTERVALS, KEEP_RATE
    from freqscoot.measured.notes import note

    q, iv = qclock.quantum_s, qclock.interval_s
    return note("quantised_clock", f"{time_label}: stamps quantised to q = {q:.6g} s ({q / iv:.3g} "
                f"intervals; {qclock.n_repeated} repeated stamp(s)): sample instants rebuilt per gap-free "
                f"stretch from the least-squares line of stamp vs sample index, {qclock.rate_hz:.6g} Hz mean"
                + (f" ({qclock.stretch_rates_hz[0]:.6g}-{qclock.stretch_rates_hz[1]:.6g} Hz in the "
                   f"{qclock.n_own_slope} stretch(es) with a rate of their "
                   "own, long enough for it or not at the pooled rate"
                   + (f", the {len(qclock.segments) - qclock.n_own_slope} other(s) at the pooled "
                      f"{qclock.pooled_rate_hz:.6g} Hz" if len(qclock.segments) > qclock.n_own_slope else "")
                   + f"; a stretch within {KEEP_RATE:.1%} of the mean is kept as recorded on it)"
                   if qclock.n_own_slope and len(qclock.segments) > 1 else "")
                + "; "
                f"stamps {qclock.residual_rms:.3g} rms / {qclock.residual_max:.3g} max interval(s) off the "
                f"line (rounding alone: {q / iv / 12 ** 0.5:.3g} rms, {q / iv / 2:.3g} max); a step over q + "
                f"{GAP_INTERVALS:g} intervals ({qclock.gap_s:.4g} s) is a gap, a dropped sample shorter "
                "than q cannot be seen from such stamps",
                quantum_s=q, rate_hz=qclock.rate_hz, residual_rms=qclock.residual_rms,
                residual_max=qclock.residual_max, n_repeated=qclock.n_repeated, gap_s=qclock.gap_s,
                n_stretches=len(qclock.segments), n_own_rate=qclock.n_own_slope,
                stretch_rate_min_hz=qclock.stretch_rates_hz[0], stretch_rate_max_hz=qclock.stretch_rates_hz[1],
                pooled_rate_hz=qclock.pooled_rate_hz)


def _duration_text(x: float) -> str:
    """A duration [s] as text, with hours beside it from one hour on (a gap of 3.445e+05 s is 95.7 h)."""
    return f"{x:.4g} s" + (f" = {x / 3600:.3g} h" if x >= 3600 else "")


def _units_warnings(notes: list) -> list:
    """A removed offset of ≈ 1 where gravity would be 9.81: the data are in g, read as m/s²."""
    from freqscoot.measured.notes import note

    out = []
    for n_ in notes:
        out.append(n_)
        if n_.kind == "offset" and "sensor offset" in n_:
            try:
                value = abs(float(n_.split("offset of ")[1].split()[0]))
            except (IndexError, ValueError):
                continue
            label = n_.split(": removed")[0]
            if 0.85 <= value <= 1.15 and not any(m.kind == "units" and m.startswith(label) for m in notes):
                out.append(note("units", f"{label}: the removed offset is {value:.3g} where gravity would be "
                                "9.81 m/s² -- the data look like g; set units = \"g\" in the sidecar", offset=value))
            elif abs(value / STANDARD_GRAVITY**2 - 1) <= 0.15 and not any(m.kind == "units" and m.startswith(label)
                                                                           for m in notes):
                # The mirror, the same ±15 % band: m/s² data declared g lose an offset of 9.81·9.81 m/s².
                out.append(note("units", f"{label}: the removed offset is {value:.3g} m/s² after conversion, "
                                f"{value / STANDARD_GRAVITY:.3g} times gravity -- the data look like m/s² read as g; "
                                "set units = \"m/s2\" in the sidecar", offset=value))
    return out


def _drop_short_segments(run: MeasuredRun, resolution_hz: float) -> MeasuredRun:
    """Drop segments shorter than one Welch window at ``resolution_hz`` (noted), then check the duration."""
    from freqscoot.measured.notes import note
    from freqscoot.spectra.welch import segment_length

    ranges = run.segment_ranges
    if len(ranges) == 1:
        extra = [note("resolution", x) for x in check_duration(run, resolution_hz)]
        return replace(run, notes=run.notes + tuple(extra)) if extra else run
    nperseg = segment_length(run.sample_rate_hz, resolution_hz)
    keep = [(a, b) for a, b in ranges if b - a >= nperseg]
    extra = []
    if len(keep) < len(ranges):
        if not keep:
            longest = max(b - a for a, b in ranges) / run.sample_rate_hz
            raise FreqscootError("resolution_hz", resolution_hz,
                                 f"no gap-free segment is as long as one Welch window ({nperseg / run.sample_rate_hz:.4g} s);"
                                 f" the longest is {longest:.4g} s of {run.duration_s:.4g} s usable -- ask for a coarser "
                                 "resolution")
        lost = sum(b - a for a, b in ranges) - sum(b - a for a, b in keep)
        extra.append(note("gap", f"{len(ranges) - len(keep)} segment(s) shorter than one Welch window "
                          f"({nperseg / run.sample_rate_hz:.4g} s) dropped, {lost / run.sample_rate_hz:.4g} s",
                          dropped_segments=len(ranges) - len(keep), dropped_s=lost / run.sample_rate_hz))
    # Pooled Welch: count the windows the kept segments hold.
    from scipy import stats as _stats

    from freqscoot.spectra.welch import welch_dof
    step = nperseg - nperseg // 2
    k = sum((b - a - nperseg // 2) // step for a, b in keep)
    if k < 8:
        nu = welch_dof(1, nperseg) * k
        spread = _stats.chi2.ppf(0.975, nu) / _stats.chi2.ppf(0.025, nu)
        extra.append(note("resolution", f"resolution_hz = {resolution_hz:g}: only {k} Welch segment(s) fit in the "
                          f"gap-free segments (dof ≈ {nu:.3g}); the 95 % interval spans a factor {spread:.3g}",
                          n_windows=k, dof=nu))
    if keep != list(ranges):
        idx = np.concatenate([np.arange(a, b) for a, b in keep])
        pos, new = 0, []
        for a, b in keep:
            new.append((pos, pos + b - a))
            pos += b - a
        chans = {c: x[idx] for c, x in run.channels.items()}
        axes = {c: x[idx] for c, x in run.axes.items()}
        t = run.time_s[idx]
        spd = None if run.speed_samples_m_s is None else run.speed_samples_m_s[idx]
        for arr in (t, *chans.values(), *axes.values(), *([spd] if spd is not None else [])):
            arr.setflags(write=False)
        stats = None
        if spd is not None:
            from freqscoot.measured.speed import speed_statistics
            stats = speed_statistics(spd, run.speed_stats["share_excluded"])
            # The model runs at this mean; the reader's speed note gave the mean before the drop.
            extra.append(note("speed", f"speed of the samples kept: mean {stats['mean_kmh']:.1f} km/h, 10-90 % "
                              f"{stats['p10_kmh']:.1f}-{stats['p90_kmh']:.1f} km/h (the model's operating speed)",
                              mean_kmh=stats["mean_kmh"]))
        run = replace(run, time_s=t, channels=chans, axes=axes, segments=tuple(new) if len(new) > 1 else (),
                      speed_samples_m_s=spd, speed_stats=stats,
                      speed_kmh=run.speed_kmh if stats is None else stats["mean_kmh"])
    return replace(run, notes=run.notes + tuple(extra)) if extra else run
