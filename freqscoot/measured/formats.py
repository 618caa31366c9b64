"""Text data files as people export them: encodings, delimiters, decimal commas, preambles, units.

:func:`read_text_table` reads a delimited text file into numeric columns keyed by the
header's names, and says how it read it (``format`` notes). What it detects:

* **Encoding**: UTF-8 with or without byte-order mark, UTF-16 (LE/BE, with BOM, as
  spreadsheet "Unicode text" exports write it, or without BOM when every other byte is
  NUL), else Windows-1252 / Latin-1 (headers with µ, ° or ² from older loggers). Latin-1
  maps every byte, so decoding never fails.
* **Delimiter and decimal mark**: comma, semicolon or tab; decimal point or, with ``;`` or
  tab, decimal comma -- the combination under which the first data rows all parse as
  numbers with the most columns.
* **Preamble**: any lines before the header (``Sensor: bmi160``, ``Vendor: BOSCH``) are
  skipped; the header is the last non-numeric line before the numeric rows. Blank lines
  and lines starting with ``#`` are skipped.
* **Trailing separator** on every row (``1;2;3;``): the empty last column is dropped.
* **No header** (an IMU logger writing bare rows of numbers, e.g. a Raspberry-Pi BMX055
  logger's ``+1580602055.14,+0006.84,...``): the caller names the columns (``names=``, the
  sidecar's ``columns`` key); the file must then have no header row, and every row as many
  values as there are names.
* **Units in headers**: ``AccX [m/s^2]``, ``Acceleration z (m/s^2)``, ``acc_z [g]``,
  ``a_z/g``, ``TimestampAcc [ns]``, ``Time (s)``, ``time_ms``: :func:`header_unit` and
  :func:`base_name` split a name into its base and its unit.

Phone-app layouts (:func:`app_layout`)
--------------------------------------
* **phyphox** ("Acceleration with g" / "Linear Acceleration", export "CSV (Comma, decimal
  point)", "(Tabulator, ...)", "(Semicolon, decimal comma)", file ``Raw Data.csv``):
  quoted header ``"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)",
  "Acceleration z (m/s^2)","Absolute acceleration (m/s^2)"`` (``Linear Acceleration x
  (m/s^2)`` ... for the gravity-free experiment), values like ``1.006282043E1``. Location
  export: ``"Time (s)","Latitude (°)","Longitude (°)","Height (m)","Velocity (m/s)",...``.
* **Sensor Logger** (zip export, ``Accelerometer.csv`` = gravity removed,
  ``TotalAcceleration.csv`` = with gravity on Android): header ``time,seconds_elapsed,z,y,x``,
  ``time`` in ns since the epoch, ``seconds_elapsed`` [s], axes in m/s². ``Location.csv``:
  ``time,seconds_elapsed,...,speed,...`` with ``speed`` in m/s (negative = invalid).

References: phyphox export formats as written by the app (phyphox.org, "Export"); Sensor
Logger units reference (github.com/tszheichoi/awesome-sensor-logger, UNITS.md).
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from freqscoot.errors import FreqscootError
from freqscoot.measured.notes import Note, note

__all__ = ["TextTable", "decode_bytes", "read_text_table", "base_name", "header_unit", "time_factor",
           "acceleration_factor", "speed_factor", "app_layout", "TIME_UNITS", "SAMPLE_LINES"]

#: Content lines examined to find the delimiter, decimal mark and header.
SAMPLE_LINES = 200

#: Time units by their header spelling, factor to seconds.
TIME_UNITS = {"ns": 1e-9, "nanoseconds": 1e-9, "us": 1e-6, "µs": 1e-6, "μs": 1e-6, "microseconds": 1e-6,
              "ms": 1e-3, "milliseconds": 1e-3, "s": 1.0, "sec": 1.0, "seconds": 1.0}
# Acceleration units by spelling (lower case), factor to m/s^2 (g = 9.80665 m/s^2, CGPM 1901; mg, the
# milli-g of MEMS datasheets and IMU loggers' exports, 9.80665e-3 m/s^2).
ACCEL_UNITS = {"m/s2": 1.0, "m/s^2": 1.0, "m/s**2": 1.0, "m/s²": 1.0, "ms^-2": 1.0, "ms-2": 1.0, "m s^-2": 1.0,
                "g": 9.80665, "mg": 9.80665e-3}
# Speed units by spelling (lower case), factor to m/s.
_SPEED_UNITS = {"m/s": 1.0, "km/h": 1 / 3.6, "kmh": 1 / 3.6, "kph": 1 / 3.6, "mph": 0.44704}
#: The speed-unit spellings :func:`speed_factor` reads (any case, spaces ignored), for messages.
SPEED_UNITS = tuple(_SPEED_UNITS)
# A unit at the end of a name: "x [unit]", "x (unit)", "x/unit", or a suffix "_ms", "_kmh", "_g".
_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\[\]()]*?)\s*[\])]\s*$")
_SLASH = re.compile(r"^(.*?[A-Za-z0-9_])\s*/\s*(g|s|ms|ns|us|µs)$")
_SUFFIXES = {"_ns": "ns", "_us": "us", "_ms": "ms", "_s": "s", "_kmh": "km/h", "_m_s": "m/s", "_g": "g",
             "_m_s2": "m/s2", "_ms2": "m/s2"}


@dataclass
class TextTable:
    """Numeric columns of a text file with what was learnt reading it."""

    columns: dict  #: name as the header writes it -> ndarray (float64, or int64 for integer columns)
    notes: list = field(default_factory=list)
    delimiter: str = ","
    decimal: str = "."
    encoding: str = "utf-8"
    preamble: tuple = ()     #: lines before the header
    #: name -> (line number in the file, 1-based; the cell) of the column's first text cell that is
    #: not a number nor a missing-value spelling (read as NaN: a run's gap; a speed trace refuses it)
    text_cells: dict = field(default_factory=dict)


def decode_bytes(raw: bytes) -> tuple[str, str]:
    """Text of a file's bytes and the encoding used (see module docstring); never raises."""
    if raw.startswith(b"\xef\xbb\xbf"):
        return raw[3:].decode("utf-8", errors="replace"), "utf-8 (BOM)"
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        return raw.decode("utf-16", errors="replace"), "utf-16"
    head = raw[:4096]
    if len(head) >= 4 and head[1::2].count(0) > 0.4 * len(head[1::2]) and head[0::2].count(0) < 0.1 * len(head[0::2]):
        return raw.decode("utf-16-le", errors="replace"), "utf-16-le"
    if len(head) >= 4 and head[0::2].count(0) > 0.4 * len(head[0::2]) and head[1::2].count(0) < 0.1 * len(head[1::2]):
        return raw.decode("utf-16-be", errors="replace"), "utf-16-be"
    try:
        return raw.decode("utf-8"), "utf-8"
    except UnicodeDecodeError:
        pass
    try:
        return raw.decode("cp1252"), "cp1252"
    except UnicodeDecodeError:   # cp1252 leaves 5 bytes undefined; Latin-1 maps them all
        return raw.decode("latin-1"), "latin-1"


def base_name(name: str) -> str:
    """A column name without its unit part: ``"AccX [m/s^2]"`` -> ``"AccX"``."""
    m = _BRACKET.match(name) or _SLASH.match(name)
    return m.group(1).strip() if m and m.group(1).strip() else name.strip()


def header_unit(name: str) -> str | None:
    """The unit a column name states, lower case (``"m/s^2"``, ``"ns"``, ``"km/h"``), or None."""
    m = _BRACKET.match(name) or _SLASH.match(name)
    if m and m.group(1).strip():
        return m.group(2).strip().lower() or None
    low = name.strip().lower()
    for suffix, unit in sorted(_SUFFIXES.items(), key=lambda kv: -len(kv[0])):
        if low.endswith(suffix) and len(low) > len(suffix):
            return unit
    return None


def time_factor(name: str) -> float | None:
    """Factor to seconds of a time column by its header unit, or None if it states none."""
    unit = header_unit(name)
    return TIME_UNITS.get(unit) if unit is not None else None


def acceleration_factor(unit: str | None) -> float | None:
    """Factor to m/s² of an acceleration unit spelling, None if unknown or absent."""
    if unit is None:
        return None
    return ACCEL_UNITS.get(unit.strip().lower().replace(" ", ""), ACCEL_UNITS.get(unit.strip().lower()))


def speed_factor(unit: str | None) -> float | None:
    """Factor to m/s of a speed unit spelling, None if unknown or absent."""
    if unit is None:
        return None
    return _SPEED_UNITS.get(unit.strip().lower().replace(" ", ""))


def app_layout(names) -> str | None:
    """``"phyphox"``, ``"sensor_logger"`` or None from a file's column names."""
    names = list(names)
    if "Time (s)" in names and any(n.startswith(("Acceleration ", "Linear Acceleration ", "Velocity")) for n in names):
        return "phyphox"
    if {"time", "seconds_elapsed"} <= set(names):
        return "sensor_logger"
    return None


def _fields(line: str, delimiter: str) -> list[str]:
    try:
        row = next(csv.reader([line], delimiter=delimiter, quotechar='"', skipinitialspace=True))
    except (csv.Error, StopIteration):
        return [line]
    row = [f.strip() for f in row]
    if len(row) > 1 and row[-1] == "":       # trailing separator
        row = row[:-1]
    return row


def _is_number(text: str, decimal: str) -> bool:
    if decimal == ",":
        if "." in text:
            return False
        text = text.replace(",", ".")
    try:
        float(text)
    except ValueError:
        return text == ""        # a blank field is a missing sample, still a data row
    return True


def _sniff(lines: list[str]) -> tuple[str, str, int, int] | None:
    """(delimiter, decimal, header index, n data fields) over content lines, or None."""
    best = None
    for delimiter in (",", ";", "\t"):
        rows = [_fields(line, delimiter) for line in lines]
        for decimal in ((".",) if delimiter == "," else (".", ",")):
            # A data line: more than half of its fields are numbers (a stray text cell in a data
            # row is that sample's gap, not a header; a header or preamble line is mostly words).
            numeric = [any(f != "" for f in r) and 2 * sum(_is_number(f, decimal) for f in r) > len(r) for r in rows]
            # Header: the last non-data line before a run of data lines reaching the sample's end.
            # A line with a number, as wide as the data line before it, is a data row with a text
            # cell (a two-column row '1,abc' is half text), not the header.
            tail = len(numeric)
            while tail > 0 and (numeric[tail - 1] or (
                    tail >= 2 and numeric[tail - 2] and len(rows[tail - 1]) == len(rows[tail - 2])
                    and any(f != "" and _is_number(f, decimal) for f in rows[tail - 1]))):
                tail -= 1
            if tail == 0 or tail == len(numeric):
                continue
            header = tail - 1
            counts = [len(r) for r in rows[tail:]]
            width = max(counts)
            score = (min(len(rows[header]), width) > 1, width, decimal == ".")
            if best is None or score > best[0]:
                best = (score, delimiter, decimal, header, width)
    return None if best is None else best[1:]


def _malformed(path: Path, exc: Exception, field_: str = "path") -> FreqscootError:
    detail = " ".join(str(exc).split())[:200]
    return FreqscootError(field_, str(path), f"cannot be read ({type(exc).__name__}: {detail})")


def _no_table(path: Path, lines: list[str], numbers: list[int], what: str, field_: str,
              no_header_hint: str = "") -> FreqscootError:
    """Why no delimiter gives a header followed by rows of numbers, naming the first row at fault."""
    allowed = "values separated by ',', ';' or a tab"
    if len(lines) == 1:
        return FreqscootError(field_, str(path), f"{what} file has a header but no data rows (rows of {allowed})")
    for line, k in zip(lines[1:], numbers[1:]):
        parts = line.split()
        if len(parts) > 1 and all(_is_number(f, ".") for f in parts):
            return FreqscootError(field_, str(path), f"row {k + 1} of the {what} file ({line.strip()[:40]!r}) is "
                                  f"separated by spaces; write {allowed}, as in the header ({lines[0].strip()[:40]!r})")
    if all(not _is_number(f, ".") for f in _fields(lines[-1], ",")):
        return FreqscootError(field_, str(path), f"{what} file has a header but no data rows (rows of numbers, "
                              f"{allowed}; row {numbers[-1] + 1} reads {lines[-1].strip()[:40]!r})")
    return FreqscootError(field_, str(path), f"{what} file needs a header row naming the columns before the "
                          f"numbers{no_header_hint}")


#: A '#' after data on a line (a spreadsheet's error cell), and a whole-line '#' comment.
_INLINE_HASH = re.compile(r"(?m)^[ \t]*[^#\s][^\n]*#")
_FULL_LINE_COMMENT = re.compile(r"(?m)^[ \t]*#[^\n]*$")


def _commented_header(text: str, first: int, row: str) -> str:
    """The advice when the line before the first content line (0-based line ``first``, the data row
    ``row``) is a '#' comment with as many fields as the row, as ``numpy.savetxt(header=...)`` writes a
    header: remove the '#'. Else ""."""
    if first == 0:
        return ""
    line = text.split("\n", first)[first - 1].strip()
    if not line.startswith("#"):
        return ""
    for delimiter in (",", ";", "\t"):
        names, values = _fields(line.lstrip("#"), delimiter), _fields(row, delimiter)
        if len(names) == len(values) > 1 and not any(_is_number(n, ".") for n in names):
            return f"; line {first} ({line[:40]!r}) would be one, but its '#' makes it a comment: remove the '#'"
    return ""


def _line_numbers(text: str, header_line: int, rows) -> dict:
    """Data row index (0-based, as the parser counts: blank and '#' lines skipped) -> 1-based file line."""
    wanted, out, k = set(rows), {}, -1
    for lineno, line in enumerate(text.split("\n")[header_line + 1:], start=header_line + 2):
        if line.strip() and not line.lstrip().startswith("#"):
            k += 1
            if k in wanted:
                out[k] = lineno
                if len(out) == len(wanted):
                    break
    return out


def _sniff_headerless(lines: list[str]) -> tuple[str, str, int] | None:
    """(delimiter, decimal, n fields) under which every content line is a row of numbers, or None."""
    best = None
    for delimiter in (",", ";", "\t"):
        rows = [_fields(line, delimiter) for line in lines]
        for decimal in ((".",) if delimiter == "," else (".", ",")):
            if not all(any(f != "" for f in r) and 2 * sum(_is_number(f, decimal) for f in r) > len(r) for r in rows):
                continue
            width = max(len(r) for r in rows)
            score = (width, decimal == ".")
            if best is None or score > best[0]:
                best = (score, delimiter, decimal, width)
    return None if best is None else best[1:]


def _check_names(names, field_: str) -> list[str]:
    """The caller's column names of a headerless file: a list of distinct non-empty strings."""
    if not isinstance(names, (list, tuple)) or not names or not all(isinstance(n, str) and n.strip() for n in names):
        raise FreqscootError(field_, names, "must be a list of column names, one non-empty string per column of "
                             'the headerless file, e.g. ["time", "deck_x", "deck_y", "deck_z"]')
    names = [n.strip() for n in names]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise FreqscootError(field_, names, f"must name each column once (found {', '.join(map(repr, duplicated))} "
                             "more than once)")
    return names


def read_text_table(path: str | Path, *, what: str = "CSV", field: str = "path", names=None,
                    names_field: str = "columns", no_header_hint: str = "") -> TextTable:
    """Read a delimited text file (module docstring) into numeric columns.

    Parameters
    ----------
    path : path-like
        The file; only opened for reading.
    what : str
        Word used in messages ("CSV", "speed file").
    field : str
        What the messages call the file (the option it came with, e.g. ``--speed``).
    names : list of str, optional
        Names of the columns of a file *without* a header row, one per column, in file order
        (the sidecar's ``columns`` key). The file must then hold only rows of numbers, each
        with as many values as there are names.
    names_field : str
        What the messages call ``names`` (the sidecar key).
    no_header_hint : str
        Appended to the "needs a header row" message (how to name the columns instead).

    Returns
    -------
    TextTable
        ``columns`` keyed by the header's names (stripped), in file order; non-numeric
        fields are NaN (the run's gap handling decides what that means) and the first text
        cell of each column is in ``text_cells``.

    Raises
    ------
    FreqscootError
        Empty file, no header, a name used twice, rows longer than the header (with what
        to change when a decimal comma meets a comma delimiter), unparseable rows; with
        ``names``: names not a list of distinct strings, a file that has a header row, rows
        with another number of values than names.
    """
    import pandas as pd

    path = Path(path)
    raw = path.read_bytes()
    text, encoding = decode_bytes(raw)
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    notes: list[Note] = []
    if encoding not in ("utf-8", "utf-8 (BOM)"):
        notes.append(note("format", f"{path.name}: decoded as {encoding}", ))
    # Content lines of the head, with their physical line numbers (what pandas counts).
    head_lines, numbers, start, lineno = [], [], 0, 0
    while len(head_lines) < SAMPLE_LINES and start < len(text):
        end = text.find("\n", start)
        end = len(text) if end < 0 else end
        line = text[start:end]
        if line.strip() and not line.lstrip().startswith("#"):
            head_lines.append(line)
            numbers.append(lineno)
        start, lineno = end + 1, lineno + 1
    if names is not None:
        names = _check_names(names, names_field)
    if not head_lines:
        raise FreqscootError(field, str(path), f"{what} file is empty (needs a header row and data rows)")
    if names is not None:
        headerless = _sniff_headerless(head_lines)
        if headerless is None:
            sniffed = _sniff(head_lines)
            if sniffed is not None:
                raise FreqscootError(names_field, names, f"names the columns of a file without a header, but "
                                     f"{path.name} has one (line {numbers[sniffed[2]] + 1}: "
                                     f"{head_lines[sniffed[2]].strip()[:60]!r}); remove the key or the header row")
            raise _no_table(path, head_lines, numbers, what, field)
        delimiter, decimal, width = headerless
        header, skip = -1, 0
        counts = [len(_fields(line, delimiter)) for line in head_lines]
        if width != len(names):
            raise FreqscootError(names_field, names, f"gives {len(names)} name(s) but the rows of {path.name} have "
                                 f"{width} values: one name per column")
    else:
        sniffed = _sniff(head_lines)
        if sniffed is None:
            raise _no_table(path, head_lines, numbers, what, field,
                            _commented_header(text, numbers[0], head_lines[0]) + no_header_hint)
        delimiter, decimal, header, width = sniffed
        names = _fields(head_lines[header], delimiter)
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated or "" in names:
            bad = ", ".join(map(repr, duplicated)) if duplicated else "an empty name"
            raise FreqscootError(field, str(path), f"{what} header must name each column once (found {bad})")
        counts = [len(_fields(line, delimiter)) for line in head_lines[header + 1:]]
        skip = numbers[header] + 1
    header_line = numbers[header] if header >= 0 else -1      # 0-based line of the header (-1: none)
    if width > len(names):
        hint = ""
        if delimiter == "," and width >= 2 * len(names) - 1 and min(counts) > len(names):
            # Also when whole numbers lost their decimals ("0" for 0,000): rows of n+1 to 2n fields,
            # every one longer than the header (a row of the header's width is a stray separator's).
            hint = ("; the values look like decimal commas in a comma-separated file: export with ';' or a tab as "
                    "separator, or with a decimal point")
        widths = f"{min(counts)} to {width}" if min(counts) < width else f"{width}"
        raise FreqscootError(field, str(path),
                             f"{what} rows have {widths} values but the header names {len(names)} columns{hint}")
    preamble = tuple(head_lines[:max(header, 0)])
    named = "the header names" if header >= 0 else f"the sidecar's {names_field} names"
    # The parser's comment character ends a line wherever it stands, so a cell such as Excel's
    # '#N/A' or '#DIV/0!' silently took the rest of its row with it ('t,1.0,#DIV/0!,3.0' lost
    # the 3.0). Where a '#' follows data on a line, whole-line comments are blanked instead (the
    # line count stays, for skiprows and the messages' line numbers) and the cell is read as text:
    # a gap the notes name, like any text cell.
    inline_hash = "#" in text and _INLINE_HASH.search(text) is not None
    try:
        # The parser reads the bytes (decoding them itself) when they are UTF-8: a StringIO of
        # the decoded text would be encoded back first, a third of the read time.
        if inline_hash:
            source = io.StringIO(_FULL_LINE_COMMENT.sub("", text))
        else:
            source = (io.BytesIO(raw[3:] if encoding == "utf-8 (BOM)" else raw) if encoding.startswith("utf-8")
                      else io.StringIO(text))
        frame = pd.read_csv(source, sep=delimiter, decimal=decimal, header=None,
                            skiprows=skip, comment=None if inline_hash else "#", skip_blank_lines=True, quotechar='"',
                            skipinitialspace=True, index_col=False, names=range(len(names) + 1),
                            low_memory=False)
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError, OverflowError) as exc:
        # A row past the sampled head with too many fields read "cannot be read (ParserError: Error
        # tokenizing data. C error: Expected 6 fields in line 5001, saw 7)": the parser's own count (one
        # more than the header's) and words. Said as the row-width errors of the head are.
        long_row = re.search(r"Expected \d+ fields in line (\d+), saw (\d+)", str(exc))
        if long_row is not None:
            raise FreqscootError(field, str(path), f"{what} row at line {long_row.group(1)} has {long_row.group(2)} "
                                 f"values but {named} {len(names)} columns (rows joined, or a stray separator): fix "
                                 "or delete that row") from None
        raise _malformed(path, exc, field) from None
    del text, raw, source
    extra = frame.iloc[:, len(names)]
    if extra.notna().any():
        row = int(np.argmax(extra.notna().to_numpy()))
        raise FreqscootError(field, str(path), f"{what} data row {row + 1} (counted from 1, after the header, "
                             f"comments and blank lines) has more values than the {len(names)} columns {named}: "
                             "fix or delete that row")
    if width < len(names) or frame.shape[0] == 0:
        if frame.shape[0] == 0:
            raise FreqscootError(field, str(path), f"{what} file has a header but no data rows")
        # A last column empty in every row ("0,") reads as a trailing separator: say that it may be.
        empty = f"; is the column {names[width]!r} empty in every row?" if width == len(names) - 1 else ""
        raise FreqscootError(field, str(path),
                             f"{what} rows have {width} values but the header names {len(names)} columns{empty}")
    columns, text_cells = {}, {}
    for j, name in enumerate(names):
        col = frame.iloc[:, j]
        if col.dtype.kind in "iu":
            columns[name] = col.to_numpy(dtype=np.int64)
        elif col.dtype.kind == "f":
            columns[name] = col.to_numpy(dtype=float)
        else:
            num = pd.to_numeric(col, errors="coerce")
            is_text = (num.isna() & col.notna()).to_numpy()     # the parser read missing-value spellings as NaN
            if is_text.any():
                i = int(np.argmax(is_text))
                text_cells[name] = (i, str(col.iloc[i]).strip())
            columns[name] = num.to_numpy(dtype=float)
    if text_cells:          # rare: the file again, for the line numbers the messages give
        lines = _line_numbers(decode_bytes(path.read_bytes())[0].replace("\r\n", "\n").replace("\r", "\n"),
                              header_line, [i for i, _ in text_cells.values()])
        text_cells = {k: (lines.get(i, i + header_line + 2), c) for k, (i, c) in text_cells.items()}
    first_row = head_lines[min(header + 1, len(head_lines) - 1)]
    if delimiter != "," or decimal != "." or preamble or first_row.rstrip().endswith(delimiter) or header < 0:
        parts = [f"delimiter {'tab' if delimiter == chr(9) else repr(delimiter)}", f"decimal {decimal!r}"]
        if preamble:
            parts.append(f"{len(preamble)} preamble line(s) skipped")
        if first_row.rstrip().endswith(delimiter):
            parts.append("trailing separator ignored")
        if header < 0:
            parts.append(f"no header row, columns named by the sidecar's {names_field}: {', '.join(names)}")
        notes.append(note("format", f"{path.name}: read with " + ", ".join(parts), preamble_lines=len(preamble)))
    return TextTable(columns, notes, delimiter, decimal, encoding, preamble, text_cells)
