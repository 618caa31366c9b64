"""Reading measured (or simulated) accelerometer runs.

A *run* is a data file plus a TOML *sidecar* with the operating conditions. The data
file holds a time vector and one acceleration vector per channel:

* **CSV** (``.csv``): comma-separated, one header row of column names, then one row per
  sample; blank lines and lines starting with ``#`` are skipped. This is exactly what
  ``freqscoot simulate`` writes: ``RUN.csv`` with header
  ``time_s,front_hub,rear_hub,deck,handlebar`` [s, m/s^2].
* **MATLAB** (``.mat``, v4 to v7; v7.3/HDF5 is not supported): top-level numeric vectors
  (``1 x n`` or ``n x 1``), one named like a time column and one per channel, e.g.
  ``save('RUN.mat', 'time_s', 'deck', 'handlebar', '-v7')``. Variables that are not
  numeric vectors (strings, matrices, structs, scalars) are ignored with a note.
* **NI TDMS** (``.tdms``, optional ``npTDMS`` package, ``pip install freqscoot[tdms]``):
  every channel of every group is a column named after the channel (``group/channel``
  if two groups use the same name). Without a time channel, the channels'
  ``wf_increment`` property [s] gives the sample rate. Timestamp channels are converted
  to seconds from the first sample.

The sidecar (default: the data file's path with suffix ``.toml``; ``meta=`` overrides)::

    speed_kmh = 15.0              # required, > 0
    tire_pressure_bar = 2.5       # required, > 0
    rider_mass_kg = 75.0          # required, > 0
    sample_rate_hz = 1000.0       # optional; checked against the time column
    time_column = "t_s"           # optional; default time_s, else time, else t
    units = "g"                   # optional, "m/s2" (default) or "g" for all channels ...
    # [units]                     # ... or per channel (column or location name;
    # acc_z = "g"                 #     "default" for the rest)
    [channels]                    # optional: column name -> location; if absent,
    acc_z = "deck"                #   columns named like a location map to themselves
    bar_z = "handlebar"

Locations are ``front_hub``, ``rear_hub``, ``deck`` and ``handlebar`` (any subset). Every
other key of the sidecar (``case``, ``road_class``, ``seed``, ...) is kept in
``MeasuredRun.metadata``. Input files are only ever opened for reading.
"""

from __future__ import annotations

import csv
import tomllib
from collections import Counter
from dataclasses import dataclass, replace
from os import PathLike
from pathlib import Path
from typing import Any, Callable, NamedTuple

import numpy as np

from freqscoot.errors import FreqscootError, check_positive
from freqscoot.measured.checks import (
    MAX_CLIPPED_FRACTION,
    MAX_TIMING_JITTER,
    STANDARD_GRAVITY,
    check_duration,
    check_record,
    check_unmapped_columns,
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
READ_KEYS = REQUIRED_KEYS + ("sample_rate_hz", "time_column", "units", "channels")

# Spellings accepted for the two supported units, with their factor to m/s^2.
_UNIT_FACTORS = {"m/s2": 1.0, "m/s^2": 1.0, "m/s**2": 1.0, "m/s²": 1.0, "g": STANDARD_GRAVITY}


@dataclass(frozen=True, eq=False)
class MeasuredRun:
    """One checked accelerometer run, in SI units.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Timestamps [s], strictly increasing and uniform.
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
        columns, mild clipping, ...).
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
    if not path.is_file():
        raise FreqscootError(
            "meta", str(path), "sidecar TOML not found; write RUN.toml next to the data file "
            "or name it (--meta on the command line, meta= in Python)"
        )
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise FreqscootError("meta", str(path), f"invalid TOML ({' '.join(str(exc).split())})") from None


def _is_content(line: str) -> bool:
    stripped = line.strip()
    return bool(stripped) and not stripped.startswith("#")


def _read_csv(path: Path) -> _Table:
    # utf-8-sig drops the byte-order mark that spreadsheet exports put before the header.
    lines = [line for line in path.read_text(encoding="utf-8-sig").splitlines() if _is_content(line)]
    if not lines:
        raise FreqscootError("path", str(path), "CSV file is empty (needs a header row and data rows)")
    names = [name.strip() for name in next(csv.reader(lines[:1]))]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated or "" in names:
        bad = ", ".join(map(repr, duplicated)) if duplicated else "an empty name"
        raise FreqscootError("path", str(path), f"CSV header must name each column once (found {bad})")
    if len(lines) < 2:
        raise FreqscootError("path", str(path), "CSV file has a header but no data rows")
    try:
        data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    except ValueError:
        # The fast parser refuses blanks and text; genfromtxt turns them into NaN so the
        # finite-sample check can name the channel and sample instead of a parser error.
        try:
            data = np.genfromtxt(lines[1:], delimiter=",", dtype=float, ndmin=2)
        except ValueError as exc:
            raise _malformed(path, exc) from None
    if data.shape[1] != len(names):
        raise FreqscootError(
            "path", str(path), f"CSV rows have {data.shape[1]} values but the header names {len(names)} columns"
        )
    return _Table({name: data[:, j] for j, name in enumerate(names)}, {}, [])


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
        raise FreqscootError(
            "path", str(path), "reading .tdms files needs the optional npTDMS package: pip install freqscoot[tdms]"
        ) from None
    try:
        tdms = TdmsFile.read(path)
    except Exception as exc:  # npTDMS raises plain ValueError/KeyError/struct.error on bad files
        raise _malformed(path, exc) from None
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
    return _Table(columns, increments, notes)


_READERS: dict[str, Callable[[Path], _Table]] = {".csv": _read_csv, ".mat": _read_mat, ".tdms": _read_tdms}


def _check_misspelt_keys(sidecar: dict, meta_path: Path) -> None:
    import difflib

    for key in sidecar:
        if key in READ_KEYS:
            continue
        close = difflib.get_close_matches(key, READ_KEYS, n=1, cutoff=0.8)
        if close and close[0] not in sidecar:
            raise FreqscootError(key, sidecar[key], f"unknown key in sidecar {meta_path.name} (did you mean '{close[0]}'?)")


def _required_number(sidecar: dict, key: str, meta_path: Path) -> float:
    if key not in sidecar:
        raise FreqscootError(key, None, f"missing from sidecar {meta_path.name}; required keys: {', '.join(REQUIRED_KEYS)}")
    return check_positive(key, sidecar[key])


def _time_column(sidecar: dict, columns: dict, source: str) -> str | None:
    name = sidecar.get("time_column")
    if name is None:
        return next((c for c in TIME_COLUMNS if c in columns), None)
    if not isinstance(name, str) or name not in columns:
        raise FreqscootError("time_column", name, f"must be a column of {source}; columns: {', '.join(columns)}")
    return name


def _channel_map(sidecar: dict, columns: dict, time_name: str | None, source: str) -> dict[str, str]:
    """``{location: column}`` in ``LOCATIONS`` order."""
    table = sidecar.get("channels")
    if table is None:
        mapping = {c: c for c in columns if c in LOCATIONS}
    elif not isinstance(table, dict):
        raise FreqscootError("channels", table, "must be a table mapping column name = location")
    else:
        mapping = {}
        for column, location in table.items():
            field = f"channels.{column}"
            if location not in LOCATIONS:
                raise FreqscootError(field, location, f"unknown location; allowed: {', '.join(LOCATIONS)}")
            if location in mapping:
                raise FreqscootError(field, location, f"location already mapped from column {mapping[location]!r}")
            if column not in columns:
                raise FreqscootError(field, location, f"column {column!r} not in {source}; columns: {', '.join(columns)}")
            if column == time_name:
                raise FreqscootError(field, location, f"column {column!r} is the time column")
            mapping[location] = column
    if not mapping:
        raise FreqscootError(
            "channels",
            None,
            f"no accelerometer channel in {source}: name columns {', '.join(LOCATIONS)} or add a "
            f"[channels] table to the sidecar; columns: {', '.join(columns)}",
        )
    return {loc: mapping[loc] for loc in LOCATIONS if loc in mapping}


def _unit_factor(field: str, value: Any) -> float:
    key = value.strip().lower() if isinstance(value, str) else None
    if key not in _UNIT_FACTORS:
        raise FreqscootError(field, value, "must be 'm/s2' or 'g'")
    return _UNIT_FACTORS[key]


def _unit_factors(sidecar: dict, mapping: dict[str, str], columns: dict) -> dict[str, float]:
    """Factor to m/s^2 per location."""
    spec = sidecar.get("units", "m/s2")
    if isinstance(spec, str):
        factor = _unit_factor("units", spec)
        return {loc: factor for loc in mapping}
    if not isinstance(spec, dict):
        raise FreqscootError("units", spec, "must be 'm/s2', 'g' or a table of them per column/location")
    for key in spec:
        if key != "default" and key not in columns and key not in LOCATIONS:
            raise FreqscootError(f"units.{key}", spec[key], "key must be a column, a location or 'default'")
    default = _unit_factor("units.default", spec["default"]) if "default" in spec else 1.0
    factors = {}
    for loc, col in mapping.items():
        # The column name wins over the location: it is what the logger wrote.
        key = col if col in spec else loc if loc in spec else None
        factors[loc] = default if key is None else _unit_factor(f"units.{key}", spec[key])
    return factors


def read_run(
    path: str | PathLike,
    meta: str | PathLike | None = None,
    *,
    resolution_hz: float | None = None,
    max_jitter: float = MAX_TIMING_JITTER,
    max_clipped_fraction: float = MAX_CLIPPED_FRACTION,
) -> MeasuredRun:
    """Read, check and convert one run (CSV, MATLAB or TDMS data + TOML sidecar).

    Parameters
    ----------
    path : path-like
        Data file; the suffix (``.csv``, ``.mat``, ``.tdms``) selects the format.
    meta : path-like, optional
        Sidecar TOML; default ``path`` with suffix ``.toml``.
    resolution_hz : float, optional
        If given, also check that the run is long enough for a Welch PSD at this bin
        spacing [Hz] (:func:`~freqscoot.measured.checks.check_duration`).
    max_jitter, max_clipped_fraction : float, optional
        Thresholds of :func:`~freqscoot.measured.checks.check_uniform_sampling` and
        :func:`~freqscoot.measured.checks.check_clipping`.

    Returns
    -------
    MeasuredRun
        Channels in m/s^2 (``g`` converted with ``STANDARD_GRAVITY`` = 9.80665 m/s^2),
        mean removed, with the checks' notes.

    Raises
    ------
    FreqscootError
        One line naming the field, channel or file: unsupported format, unreadable
        file, missing sidecar or sidecar key, unknown location, mapped column missing,
        NaN/Inf samples, bad timestamps, sample-rate mismatch, heavy clipping, record
        too short.
    """
    data_path = Path(path)
    reader = _READERS.get(data_path.suffix.lower())
    if reader is None:
        raise FreqscootError("path", str(data_path), f"format must be one of {', '.join(_READERS)}")
    if not data_path.is_file():
        raise FreqscootError("path", str(data_path), "data file not found")
    meta_path = Path(meta) if meta is not None else data_path.with_suffix(".toml")
    sidecar = read_sidecar(meta_path)
    _check_misspelt_keys(sidecar, meta_path)
    operating_point = {key: _required_number(sidecar, key, meta_path) for key in REQUIRED_KEYS}
    declared_rate = sidecar.get("sample_rate_hz")
    if declared_rate is not None:
        declared_rate = check_positive("sample_rate_hz", declared_rate)

    table = reader(data_path)
    notes = list(table.notes)
    columns = table.columns
    time_name = _time_column(sidecar, columns, data_path.name)
    mapping = _channel_map(sidecar, columns, time_name, data_path.name)

    n = columns[next(iter(mapping.values()))].size
    for col in [time_name, *mapping.values()]:
        if col is not None and columns[col].size != n:
            raise FreqscootError(col, f"{columns[col].size} samples", f"all channels must have the same length ({n})")

    if time_name is not None:
        time_s, time_label = columns[time_name], time_name
    else:
        stated = {table.increments[c] for c in mapping.values() if c in table.increments}
        if len(stated) > 1:
            raise FreqscootError("wf_increment", sorted(stated), "mapped channels must share one sampling interval")
        if stated:
            rate, time_label = 1.0 / stated.pop(), "wf_increment"
        elif declared_rate is not None:
            rate, time_label = declared_rate, "sample_rate_hz"
        else:
            raise FreqscootError(
                "time_column",
                None,
                f"{data_path.name} has no time column ({', '.join(TIME_COLUMNS)}) and the sidecar no sample_rate_hz",
            )
        time_s = np.arange(n) / rate
        notes.append(f"no time column: time built from {time_label} ({rate:g} Hz)")

    factors = _unit_factors(sidecar, mapping, columns)
    converted = [loc for loc, f in factors.items() if f != 1.0]
    if converted:
        notes.append(f"converted from g to m/s² (× {STANDARD_GRAVITY}): {', '.join(converted)}")
    labels = {loc: loc if col == loc else f"{loc} (column {col!r})" for loc, col in mapping.items()}
    checked = check_record(
        time_s,
        {loc: columns[col] * factors[loc] for loc, col in mapping.items()},
        declared_rate_hz=declared_rate,
        time_name=time_label,
        labels=labels,
        max_jitter=max_jitter,
        max_clipped_fraction=max_clipped_fraction,
    )
    notes += checked.notes
    notes += check_unmapped_columns(columns, [time_name, *mapping.values()])

    for arr in (checked.time_s, *checked.channels.values()):
        arr.setflags(write=False)
    run = MeasuredRun(
        time_s=checked.time_s,
        sample_rate_hz=checked.sample_rate_hz,
        channels=checked.channels,
        metadata=sidecar,
        source={"data": data_path, "meta": meta_path},
        notes=tuple(notes),
        **operating_point,
    )
    if resolution_hz is not None:
        extra = check_duration(run, resolution_hz)
        if extra:
            run = replace(run, notes=run.notes + tuple(extra))
    return run
