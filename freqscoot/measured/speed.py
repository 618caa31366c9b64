"""Speed that varies: a trace from a column, a CSV (``--speed FILE``) or a GPX track, and its bins.

The road is stationary in *distance*; at speed v its temporal PSD is ``G_d(f/v)/v`` (paper
Eq. 2), so a ride at varying speed is a time-weighted mixture of steady-speed spectra
(:func:`freqscoot.spectra.speed_mixture.speed_mixture_psd`). This module turns a speed
trace into the run's speed at every sample, excludes stretches below ``MIN_SPEED_KMH``
(standing, walking the scooter) and bins the rest into speeds ``v_k`` with time weights
``w_k`` (:func:`speed_bins`).

Sources
-------
* a column of the run mapped to ``speed`` in ``[channels]``, unit ``km/h`` or ``m/s`` from
  ``[units]`` or its header (NaN between GPS fixes is interpolated);
* a text file (:func:`read_speed_file`) read with the run rules
  (:func:`freqscoot.measured.formats.read_text_table`): a time column on the run's own
  clock (``time``, ``Timestamp... [ns]``, ``Time (s)``, ``seconds_elapsed``) and a speed
  column with its unit in the header (``Speed [m/s]``, ``speed_kmh``, ``Velocity (m/s)``);
* a GPX track (``.gpx``, optional ``gpxpy``): point speeds (or distance/time between
  points), aligned with the run by the sidecar's ``start_time`` (ISO 8601, the wall-clock
  time of the run's first sample).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from freqscoot.errors import MISSING, FreqscootError, missing_extra
from freqscoot.files import missing_input
from freqscoot.measured.formats import (SPEED_UNITS, app_layout, base_name, header_unit, read_text_table,
                                        speed_factor, time_factor)

__all__ = ["MIN_SPEED_KMH", "BIN_WIDTH_KMH", "MAX_BINS", "SpeedProfile", "check_speed_trace", "read_speed_file",
           "speed_bins", "speed_statistics", "parse_start_time"]

#: Stretches slower than this are excluded [km/h]: walking pace is 4-6 km/h (assumption:
#: a scooter pushed or standing is not the ridden system the model describes).
MIN_SPEED_KMH = 6.0
#: Width of the speed bins of the mixture [km/h]: the road cut-off v/λ_min moves by
#: 1/3.6/0.1 = 2.8 Hz per km/h at λ_min = 0.1 m, a few Welch bins; finer bins change the
#: mixture by far less than the estimate's scatter.
BIN_WIDTH_KMH = 1.0
#: At most this many bins (wider bins for wide speed ranges): each costs one transfer evaluation.
MAX_BINS = 12

_TIME_NAMES = ("time", "time_s", "t", "seconds_elapsed", "timestamp")
_SPEED_NAMES = ("speed", "velocity", "speed_kmh", "speed_m_s", "v")


#: How far [s] beyond a speed trace's first and last fix a run sample still takes that fix's speed:
#: one fix interval of a 1 Hz GNSS receiver, the common rate (a run starts and ends between fixes).
TRACE_HOLD_S = 1.0


@dataclass(frozen=True, eq=False)
class SpeedProfile:
    """A speed trace on the run's clock.

    ``time_s`` (m,) [s] increasing, ``speed_m_s`` (m,) [m/s] finite and >= 0, ``source`` text;
    ``gnss`` True where the trace is known to come from satellite navigation (a GPX track), whose
    speed has no wheel-size error (the diagnosis then seeks no speedometer error).
    """

    time_s: np.ndarray
    speed_m_s: np.ndarray
    source: str
    gnss: bool = False

    def at(self, t) -> np.ndarray:
        """Speed [m/s] at run times ``t`` [s], linear between fixes, the end fix's within
        :data:`TRACE_HOLD_S` beyond either end, NaN further out."""
        t = np.asarray(t, dtype=float)
        v = np.interp(t, self.time_s, self.speed_m_s)
        return np.where((t < self.time_s[0] - TRACE_HOLD_S) | (t > self.time_s[-1] + TRACE_HOLD_S), np.nan, v)


def check_speed_trace(time_s, speed_m_s, source: str, field: str = "speed", gnss: bool = False) -> SpeedProfile:
    """A :class:`SpeedProfile` from raw samples, or one clear line saying what is wrong.

    NaN speeds (between fixes) are dropped; the rest must be >= 0 with increasing times.
    ``gnss``: as :class:`SpeedProfile`.
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(speed_m_s, dtype=float)
    ok = np.isfinite(v) & np.isfinite(t)
    if not ok.any():
        raise FreqscootError(field, source, "speed trace has no finite value (all NaN/empty)")
    t, v = t[ok], v[ok]
    neg = v < 0
    if neg.any():
        i = int(np.argmax(neg))
        raise FreqscootError(field, f"{v[i]:g} m/s at {t[i]:.6g} s in {source}",
                             f"speed must be >= 0 ({int(neg.sum())} negative value(s); write missing fixes "
                             "as empty fields)")
    from freqscoot.config import SCHEMA

    top_kmh = SCHEMA["speed_kmh"].hi
    fast = v * 3.6 > top_kmh
    if fast.any():
        # The model's speed range: a trace above it failed later as "speed_kmh = 263.7" (a mean the user
        # never wrote) in diagnose and psd, and as "a_w = nan" in metrics --speed-profile.
        i = int(np.argmax(fast))
        raise FreqscootError(field, f"{v[i] * 3.6:g} km/h at {t[i]:.6g} s in {source}",
                             f"speed must be at most {top_kmh:g} km/h, the model's speed_kmh range ({int(fast.sum())} "
                             "value(s) above: a GNSS glitch or a wrong unit in the header; write bad fixes as empty "
                             "fields)")
    back = np.diff(t) <= 0
    if back.any():
        i = int(np.argmax(back)) + 1
        raise FreqscootError(field, f"time {t[i]:.6g} s after {t[i - 1]:.6g} s in {source}",
                             "speed trace times must increase strictly")
    if t.size < 2:
        raise FreqscootError(field, source, "speed trace needs at least 2 fixes")
    return SpeedProfile(t, v, source, gnss)


def parse_start_time(value):
    """``start_time`` of the sidecar as an aware datetime (ISO 8601; naive = UTC)."""
    import datetime as dt

    if isinstance(value, dt.datetime):
        out = value
    elif isinstance(value, str):
        try:
            out = dt.datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
        except ValueError:
            raise FreqscootError("start_time", value, "must be an ISO 8601 date-time, e.g. 2021-07-15T13:19:24Z") from None
    else:
        raise FreqscootError("start_time", value, "must be an ISO 8601 date-time, e.g. 2021-07-15T13:19:24Z")
    return out if out.tzinfo else out.replace(tzinfo=dt.timezone.utc)


def _read_gpx(path: Path, start_time, relative: bool = False) -> SpeedProfile:
    try:
        import gpxpy
    except ImportError:
        raise missing_extra("--speed", "gpxpy", "gpx", value=str(path)) from None
    if start_time is None and not relative:
        raise FreqscootError("start_time", MISSING, f"a GPX speed trace ({path.name}) is aligned by the sidecar's "
                             "start_time (ISO 8601 wall-clock time of the run's first sample); add it")
    from freqscoot.measured.formats import decode_bytes
    try:
        gpx = gpxpy.parse(decode_bytes(path.read_bytes())[0])
    except Exception as exc:  # gpxpy raises GPXXMLSyntaxException, ValueError, ... on bad files
        raise FreqscootError("--speed", str(path), f"cannot be read as GPX ({type(exc).__name__}: "
                             f"{' '.join(str(exc).split())[:150]})") from None
    pts = [p for trk in gpx.tracks for seg in trk.segments for p in seg.points]
    if len(pts) < 2:
        raise FreqscootError("--speed", str(path), "GPX track needs at least 2 points")
    if any(p.time is None for p in pts):
        raise FreqscootError("--speed", str(path), "every GPX track point needs a <time>")
    # A speed profile (no run to align with) starts at the track's first point.
    t0 = parse_start_time(start_time) if start_time is not None else parse_start_time(pts[0].time)
    t = np.array([((p.time if p.time.tzinfo else p.time.replace(tzinfo=t0.tzinfo)) - t0).total_seconds()
                  for p in pts])
    back = np.diff(t) <= 0
    if back.any():
        i = int(np.argmax(back)) + 1
        raise FreqscootError("--speed", f"point {i} at {pts[i].time.isoformat()} in {path.name}",
                             "GPX time must increase strictly from point to point")
    if all(p.speed is not None for p in pts):
        v = np.array([float(p.speed) for p in pts])
    else:
        d = np.array([pts[i].distance_2d(pts[i - 1]) or 0.0 for i in range(1, len(pts))])
        mid = d / np.diff(t)
        v = np.interp(t, 0.5 * (t[1:] + t[:-1]), mid)
    # GPX is the GPS exchange format: its speeds are satellite navigation's, never a speedometer's.
    return check_speed_trace(t, v, path.name, "--speed", gnss=True)


def _pick(names, wanted, what: str, path: Path, exclude=("acc",)) -> str:
    for n in names:
        b = base_name(n).lower()
        if (b in wanted or any(b.startswith(w) for w in wanted if len(w) > 2)) and not any(e in b for e in exclude):
            return n
    raise FreqscootError("--speed", str(path), f"no {what} column; columns: {', '.join(names)}")


def read_speed_file(path, *, clock_origin_s: float = 0.0, start_time=None, relative: bool = False) -> SpeedProfile:
    """Read a speed trace (CSV-like or GPX) onto the run's clock.

    Parameters
    ----------
    path : path-like
        Text file (same delimiter/preamble/unit rules as runs) or ``.gpx``.
    clock_origin_s : float
        What the run subtracted from its own time column [s] (so a trace on the same clock lines up).
    start_time : str or datetime, optional
        The sidecar's ``start_time`` (GPX only).
    relative : bool
        No run to align with (a speed profile): a GPX track starts at its first point.
    """
    path = Path(path)
    problem = missing_input(path, "speed file")
    if problem is not None:
        raise FreqscootError("--speed", str(path), problem)
    if path.suffix.lower() == ".gpx":
        return _read_gpx(path, start_time, relative)
    table = read_text_table(path, what="speed", field="--speed")
    names = list(table.columns)
    layout = app_layout(names)
    tname = "seconds_elapsed" if layout == "sensor_logger" else _pick(names, _TIME_NAMES, "time", path,
                                                                        exclude=("utc",))
    sname = _pick(names, _SPEED_NAMES, "speed", path)
    tf = time_factor(tname) or 1.0
    unit = header_unit(sname) or {"speed_kmh": "km/h", "speed_m_s": "m/s"}.get(base_name(sname).lower()) or \
        ("m/s" if layout == "sensor_logger" else None)       # Sensor Logger: speed in m/s (UNITS.md)
    factor = speed_factor(unit)
    if factor is None and unit is not None:
        # "speed [knots]" was told it "needs its unit in the header": it has one, not one read.
        raise FreqscootError("--speed", sname, f"speed column of {path.name}: {unit!r} is not a speed unit freqscoot "
                             f"reads (it reads {', '.join(SPEED_UNITS)}); convert the column and its header")
    if factor is None:
        raise FreqscootError("--speed", sname, f"speed column of {path.name} needs its unit in the header, e.g. "
                             "'Speed [m/s]', 'speed (km/h)' or 'speed_kmh'")
    for col in (tname, sname):
        if col in table.text_cells:
            line, cell = table.text_cells[col]
            raise FreqscootError("--speed", str(path), f"row {line}, column {col!r}: {cell!r} is not a number; times "
                                 "and speeds must be numbers (write a missing fix as an empty field)")
    traw = table.columns[tname]
    # Integer clocks (ns since boot/epoch) are shifted in integers first: float64 cannot hold them exactly.
    t = (traw - int(round(clock_origin_s / tf))) * tf if traw.dtype.kind == "i" else traw * tf - clock_origin_s
    v = table.columns[sname] * factor
    if layout == "sensor_logger":
        v = np.where(v < 0, np.nan, v)      # Sensor Logger writes a negative speed for an invalid fix
    return check_speed_trace(t, v, path.name, "--speed")


def speed_bins(speed_m_s: np.ndarray, *, width_kmh: float = BIN_WIDTH_KMH, max_bins: int = MAX_BINS):
    """Speed bins of the used samples: speeds ``v_k`` [m/s] (bin means) and time weights ``w_k`` (sum 1)."""
    v = np.asarray(speed_m_s, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise FreqscootError("speed", "no sample", "no usable sample has a speed")
    kmh = v * 3.6
    lo, hi = float(kmh.min()), float(kmh.max())
    width = max(width_kmh, (hi - lo) / max_bins)
    n = max(1, int(math.ceil((hi - lo) / width + 1e-9)))
    k = np.minimum(((kmh - lo) / width).astype(int), n - 1)
    counts = np.bincount(k, minlength=n)
    sums = np.bincount(k, weights=v, minlength=n)
    keep = counts > 0
    return sums[keep] / counts[keep], counts[keep] / counts.sum()


def speed_statistics(speed_m_s: np.ndarray, share_excluded: float) -> dict:
    """``{"mean_kmh", "p10_kmh", "p90_kmh", "share_excluded"}`` of the used samples' speeds."""
    kmh = np.asarray(speed_m_s, dtype=float) * 3.6
    kmh = kmh[np.isfinite(kmh)]
    return {"mean_kmh": float(kmh.mean()), "p10_kmh": float(np.percentile(kmh, 10)),
            "p90_kmh": float(np.percentile(kmh, 90)), "share_excluded": float(share_excluded)}
