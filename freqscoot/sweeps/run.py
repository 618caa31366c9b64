"""Run a sweep chunk by chunk into an :class:`xarray.Dataset`; stream chunks to disk; resume.

Layout of a result (see :func:`to_dataset`): one dimension per grid parameter (its values
as coordinate) and, for LHS/Sobol', a ``sample`` dimension with the sampled parameters as
coordinates along it; every metric of :data:`freqscoot.metrics.METRICS` as a data variable
(``units`` in attrs); ``valid``, ``invalid_reason``, ``deck.comfort``; with ``psd`` the four
PSDs on ``(..., point, frequency)``. :func:`metrics_array` gives the same numbers as one
DataArray ``(..., point, metric)``.

Disk layout with an output path ``OUT``: chunks go to ``OUT.parts/chunk-NNNNNN.npz``
(written atomically) next to a ``manifest.json`` holding the spec hash, so an interrupted
run continues from its finished chunks and a different sweep is never mixed in. When all
chunks are there they are combined into ``OUT`` (atomically) and the parts are removed.

Memory: computing holds one chunk per worker. Combining into CSV streams chunk by chunk
(bounded, any size). NetCDF3 (xarray's dependency-free scipy backend) writes whole
variables, so combining into ``.nc`` holds the result in memory (640 B per configuration
without PSDs, 50 kB with them, measured: :data:`RESULT_BYTES`): use ``.csv`` for sweeps of
millions of configurations. A sweep whose memory or disk (:func:`resource_estimate`) exceeds
what the machine has now is refused before any work (:func:`check_resources`).
"""

from __future__ import annotations

import io
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from ..config import SCHEMA, Config
from ..errors import FreqscootError
from ..files import atomic_open
from ..metrics import DEFAULT_METRIC_FREQUENCIES, METRIC_DESCRIPTIONS, METRICS, evaluate
from .space import SweepSpec

# -- what a configuration costs (measured: python benchmarks/bench_sweep_cost.py) ------------------
#
# Peak resident memory (VmHWM; ru_maxrss until 2026-12-25, the same in a standalone run) and file sizes on the paper case, Linux x86-64, each measurement a
# fresh process: speed_kmh × frame.mass_kg grids whose mass axis is half invalid (frame.mass_kg=-12:12:16,
# reasons of 32 characters; an all-valid grid costs ~13 % less memory), chunks of 1024; memory as the
# slope between two sizes, so that the fixed cost of the imports is not in it.

#: Memory of the whole result while it is combined and written (``.nc``, a Sobol' analysis, or
#: ``run_sweep(load=True)``), by ``psd`` [B per configuration]: 640 B without PSDs, 50.0 kB with
#: (slope between 4096 and 65536 / 32768 configurations: the Dataset's arrays and their copies while
#: NetCDF3 is written; the file itself holds 16.7 kB). Remeasured 2026-12-25 with the 26 metrics
#: (the static loads and sags added): two runs, 634/640 B and 49.5/50.0 kB, the larger kept
#: (22 metrics: 574 B, 49.9 kB).
RESULT_BYTES = {False: 640, True: 49_970}
#: Working memory of evaluating one chunk, its output included, by ``psd`` [B per configuration of the
#: chunk]: 633 B and 33.9 kB (slope of the peak between chunks of 1024 and 8192; two runs, 334/633 B
#: and 33.5/33.9 kB, the larger kept: without PSDs the slope is within the peak's noise).
CHUNK_BYTES = {False: 633, True: 33_859}
#: Disk of the finished chunks in ``OUT.parts/`` (``.npz``), by ``psd`` [B per configuration]: 425 B and 16.8 kB.
PARTS_BYTES = {False: 425, True: 16_809}
#: Disk of the combined output, by (suffix, ``psd``) [B per configuration]: NetCDF 265 B and 16.7 kB, CSV
#: (one row per configuration and metric) 2520 B (the same in a second run; 2145 and 2120 B with 22 metrics).
OUTPUT_BYTES = {(".nc", False): 265, (".nc", True): 16_650, (".csv", False): 2_520}

#: Points of the PSD output, in :func:`freqscoot.metrics.evaluate` order.
PSD_POINTS = ("front_hub", "rear_hub", "deck", "handlebar")
#: Per-configuration variables besides the metrics.
STATE_VARS = ("valid", "invalid_reason", "deck.comfort")
OUTPUT_SUFFIXES = (".nc", ".csv")


# -- evaluation of one chunk (pure; what a Dask worker runs) --------------------------------

def evaluate_points(base_config: dict, points: dict, *, psd: bool = False, riding_time_h: float = 1.0,
                    base: str = "<sweep>") -> dict[str, np.ndarray]:
    """Evaluate configurations given as ``{path: (b,) array}`` on a base configuration's data.

    Returns compact numpy arrays (strings as fixed-width unicode, so that chunks store
    without pickling): every metric, ``valid``, ``invalid_reason``, ``deck.comfort`` and,
    with ``psd``, ``psd`` (b, 4, nf) [(m/s²)²/Hz].
    """
    r = evaluate(Config(base_config, source=base), points, riding_time_h=riding_time_h, return_psd=psd)
    out = {k: np.asarray(r[k], dtype=float) for k in METRICS}
    out["valid"] = np.asarray(r["valid"], dtype=bool)
    out["invalid_reason"] = np.asarray(r["invalid_reason"], dtype=str)
    out["deck.comfort"] = np.asarray(r["deck.comfort"], dtype=str)
    if psd:
        out["psd"] = np.asarray(r["psd"], dtype=float)
    return out


def evaluate_chunk(spec: SweepSpec, i: int) -> dict[str, np.ndarray]:
    """Evaluate chunk ``i`` of ``spec`` (configurations ``spec.chunk_bounds(i)``)."""
    return evaluate_points(spec.base_config, spec.points(*spec.chunk_bounds(i)), psd=spec.psd,
                           riding_time_h=spec.riding_time_h, base=spec.base)


# -- chunk storage -----------------------------------------------------------------------------

class ChunkStore:
    """Finished chunks of one sweep: on disk in ``directory`` (resumable), or in memory."""

    def __init__(self, spec: SweepSpec, directory: "str | Path | None" = None):
        self.spec = spec
        self.dir = None if directory is None else Path(directory)
        self._mem: dict[int, dict] = {}
        if self.dir is not None:
            self._open()

    def _open(self) -> None:
        manifest = self.dir / "manifest.json"
        if self.dir.exists():
            try:
                old = json.loads(manifest.read_text())["spec_hash"]
            except (OSError, ValueError, KeyError):
                old = None
            if old != self.spec.hash:
                raise FreqscootError("--out", str(self.dir), "holds partial results of a different sweep (or is not a "
                                     "freqscoot parts directory); delete it or choose another --out")
            return
        self.dir.mkdir(parents=True)
        with atomic_open(manifest, "w", encoding="utf-8") as fh:
            json.dump({"spec_hash": self.spec.hash, "n_chunks": self.spec.n_chunks,
                       "spec": json.loads(self.spec.to_json())}, fh, indent=1)

    def path(self, i: int) -> Path:
        return self.dir / f"chunk-{i:06d}.npz"

    def done(self) -> set[int]:
        if self.dir is None:
            return set(self._mem)
        return {i for i in range(self.spec.n_chunks) if self.path(i).exists()}

    def save(self, i: int, arrays: dict) -> None:
        if self.dir is None:
            self._mem[i] = arrays
            return
        buf = io.BytesIO()
        np.savez(buf, **arrays)   # uncompressed: metrics are incompressible doubles, and it is faster
        with atomic_open(self.path(i), "wb") as fh:
            fh.write(buf.getvalue())

    def load(self, i: int) -> dict:
        if self.dir is None:
            return self._mem[i]
        with np.load(self.path(i), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}

    def remove(self) -> None:
        """Delete the parts directory (only the files this store writes)."""
        if self.dir is None or not self.dir.exists():
            return
        for p in list(self.dir.glob("chunk-*.npz")) + [self.dir / "manifest.json"]:
            p.unlink(missing_ok=True)
        try:
            self.dir.rmdir()
        except OSError:
            pass   # something else lives there: leave it


def parts_dir(out: "str | Path") -> Path:
    """Directory of the finished chunks of a sweep written to ``out``."""
    return Path(str(out) + ".parts")


# -- assembling results ------------------------------------------------------------------------

def _param_attrs(path: str) -> dict:
    if path == "road_class":
        return {"units": "-", "long_name": "ISO 8608 road class"}
    p = SCHEMA[path]
    return {"units": p.unit, "long_name": p.description}


def _point_metric(name: str) -> tuple[str, str]:
    point, _, metric = name.partition(".")
    return point, metric


def _summary(valid: np.ndarray, reason: np.ndarray) -> tuple[int, dict]:
    counts = Counter(reason[~valid].tolist())
    return int((~valid).sum()), dict(sorted(counts.items(), key=lambda kv: -kv[1]))


def _attrs(spec: SweepSpec, n_invalid: int, counts: dict) -> dict:
    from .. import __version__

    return {"title": "freqscoot sweep", "base_case": spec.base, "freqscoot_version": __version__,
            "method": spec.method or "grid", "sweep_spec": spec.to_json(), "spec_hash": spec.hash,
            "n_configurations": spec.size, "n_invalid": n_invalid, "invalid_counts": json.dumps(counts),
            "riding_time_h": spec.riding_time_h,
            "short_wavelength": spec.base_config.get("short_wavelength", "enveloping"),
            "lambda_min_m": float(spec.base_config["lambda_min_m"]),
            "conventions": "metric variables are named POINT.METRIC; metrics_array() stacks them as (point, metric)"}


def to_dataset(spec: SweepSpec, arrays: dict):
    """Dataset of a sweep from flat per-configuration ``arrays`` (each (size, ...)).

    Returns
    -------
    xarray.Dataset
        Dims: the grid parameters (coordinate = values), then ``sample`` for LHS/Sobol'
        (sampled parameters as coordinates on it); with PSDs also ``point`` and ``frequency``.
    """
    import xarray as xr

    shape, dims = spec.shape, spec.dims
    coords = {p: (p, np.asarray(v), _param_attrs(p)) for p, v in spec.grid}
    if spec.method:
        coords.update({p: ("sample", spec.samples[:, j], _param_attrs(p)) for j, p in enumerate(spec.sample_names)})
    data = {}
    for k, unit in METRICS.items():
        point, metric = _point_metric(k)
        data[k] = (dims, arrays[k].reshape(shape), {"units": unit, "point": point, "metric": metric,
                                                     "description": METRIC_DESCRIPTIONS[k]})
    data["valid"] = (dims, arrays["valid"].reshape(shape), {"long_name": "configuration physically valid"})
    data["invalid_reason"] = (dims, arrays["invalid_reason"].astype(object).reshape(shape),
                              {"long_name": "why a configuration is invalid (empty if valid)"})
    data["deck.comfort"] = (dims, arrays["deck.comfort"].astype(object).reshape(shape),
                            {"long_name": "ISO 2631-1 Annex C comfort reaction to deck.wk_rms"})
    if "psd" in arrays:
        f = DEFAULT_METRIC_FREQUENCIES
        data["psd"] = (dims + ("point", "frequency"), arrays["psd"].reshape(shape + (len(PSD_POINTS), f.size)),
                       {"units": "(m/s²)²/Hz", "long_name": "acceleration PSD",
                        "description": "vertical acceleration PSD at the frame points (the frame's deck and "
                                       "handlebar, not an isolation plate or grip sleeve)"})
        coords["point"] = ("point", np.array(PSD_POINTS, dtype=object))
        coords["frequency"] = ("frequency", f, {"units": "Hz"})
    n_bad, counts = _summary(arrays["valid"], arrays["invalid_reason"].astype(object))
    attrs = _attrs(spec, n_bad, counts)
    veer = _follow_modes(spec, arrays, data)
    if veer:
        attrs["mode_veering"] = "; ".join(veer)
    return xr.Dataset(data, coords=coords, attrs=attrs)


#: MAC to the base mode below which a followed mode is flagged [-]: Allemang (2003) calls
#: shapes consistent above 0.9; below, the mode has exchanged much of its character with a
#: neighbour inside the swept range (a veering; docs/modes.md).
VEERING_MAC = 0.9


def _follow_modes(spec: SweepSpec, arrays: dict, data: dict) -> list[str]:
    """Attrs saying which base mode each ``mode.*_hz`` column follows; veering notes."""
    from ..metrics import FOLLOWED_MODES, reference_modes

    ref = reference_modes(Config(spec.base_config, source=spec.base))
    valid = arrays["valid"]
    notes = []
    for k, character in FOLLOWED_MODES.items():
        m, kmac = ref[k], k.replace("_hz", "_mac")
        data[k][2]["follows"] = ("none: the base design has no such mode" if m is None else
                                 f"the base design's {character} mode ({m.frequency_hz:.2f} Hz), by shape: the mode "
                                 f"with the largest mass-weighted MAC (in {kmac}), one-to-one")
        mac = arrays[kmac][valid]
        if mac.size and np.nanmin(mac) < VEERING_MAC:
            note = (f"{character}: MAC to the base mode down to {np.nanmin(mac):.2f} (< {VEERING_MAC:g} at "
                    f"{int(np.sum(mac < VEERING_MAC))} of {mac.size} valid points): it veers with a neighbour inside "
                    f"the swept range; {k} follows its shape, not its frequency rank or label")
            data[k][2]["veering"] = note
            notes.append(note)
    return notes


def metrics_array(ds):
    """All metrics as one DataArray with dims ``(..., point, metric)`` (NaN where a point has no such metric).

    ``point`` is the part of the metric name before the dot (``deck``, ``handlebar``,
    ``front_hub``, ``rear_hub``, ``front``, ``rear``, ``mode``), ``metric`` the part after.
    Units differ between metrics: see ``ds[name].attrs["units"]``.
    """
    import xarray as xr

    names = [k for k in METRICS if k in ds]
    points = list(dict.fromkeys(_point_metric(k)[0] for k in names))
    metrics = list(dict.fromkeys(_point_metric(k)[1] for k in names))
    template = ds[names[0]]
    out = np.full(template.shape + (len(points), len(metrics)), np.nan)
    for k in names:
        p, m = _point_metric(k)
        out[..., points.index(p), metrics.index(m)] = ds[k].values
    return xr.DataArray(out, dims=template.dims + ("point", "metric"),
                        coords={**{c: v for c, v in template.coords.items()}, "point": points, "metric": metrics},
                        name="metrics")


def invalid_summary(ds_or_attrs) -> str:
    """``"N of M configurations invalid (reason: count; ...)"`` for a sweep result."""
    a = getattr(ds_or_attrs, "attrs", ds_or_attrs)
    counts = json.loads(a["invalid_counts"])
    why = "; ".join(f"{r}: {c}" for r, c in counts.items())
    return f"{a['n_invalid']} of {a['n_configurations']} configurations invalid" + (f" ({why})" if why else "")


# -- CSV (long / tidy: one row per configuration and metric) -----------------------------------

_CSV_MAGIC = "# freqscoot sweep"


def _csv_columns(spec: SweepSpec) -> list[str]:
    return ["config", *spec.grid_names, *(("sample",) if spec.method else ()), *spec.sample_names,
            "valid", "invalid_reason", "comfort", "point", "metric", "unit", "value"]


def _csv_block(spec: SweepSpec, lo: int, hi: int, arrays: dict) -> str:
    """Long-format rows of configurations ``lo..hi-1`` (config-major, metric-minor)."""
    import pandas as pd

    names = list(METRICS)
    m = len(names)
    rep = lambda a: np.repeat(np.asarray(a), m)  # noqa: E731
    cols = {"config": rep(np.arange(lo, hi))}
    pts = spec.points(lo, hi)
    for p in spec.grid_names:
        cols[p] = rep(pts[p])
    if spec.method:
        cols["sample"] = rep(np.unravel_index(np.arange(lo, hi), spec.shape)[-1])
    for p in spec.sample_names:
        cols[p] = rep(pts[p])
    cols["valid"] = rep(arrays["valid"].astype(int))
    cols["invalid_reason"] = rep(arrays["invalid_reason"])
    cols["comfort"] = rep(arrays["deck.comfort"])
    cols["point"] = np.tile([_point_metric(k)[0] for k in names], hi - lo)
    cols["metric"] = np.tile([_point_metric(k)[1] for k in names], hi - lo)
    cols["unit"] = np.tile([METRICS[k] for k in names], hi - lo)
    cols["value"] = np.stack([arrays[k] for k in names], axis=1).reshape(-1)
    # Shortest round-trip repr (pandas default): the CSV gives back the very doubles of the NetCDF.
    return pd.DataFrame(cols).to_csv(index=False, header=False, na_rep="nan",
                                     lineterminator="\n")


def _write_csv(spec: SweepSpec, out: Path, blocks: Iterable[tuple[int, int, dict]]) -> None:
    with atomic_open(out, "w", encoding="utf-8", newline="") as fh:
        fh.write(f"{_CSV_MAGIC} (long format: one row per configuration and metric; value in unit)\n")
        fh.write(f"# spec: {spec.to_json()}\n")
        fh.write(",".join(_csv_columns(spec)) + "\n")
        for lo, hi, arr in blocks:
            fh.write(_csv_block(spec, lo, hi, arr))


def read_csv(path: "str | Path"):
    """Read a sweep CSV written by :func:`save_sweep` back into the :func:`to_dataset` layout."""
    import pandas as pd

    path = Path(path)
    with open(path, encoding="utf-8") as fh:
        first, spec_line = fh.readline(), fh.readline()
    if not first.startswith(_CSV_MAGIC) or not spec_line.startswith("# spec: "):
        raise FreqscootError("sweep file", str(path), "is not a freqscoot sweep CSV")
    spec = SweepSpec.from_json(spec_line[len("# spec: "):])
    df = pd.read_csv(path, skiprows=2, keep_default_na=False, na_values=[], dtype=str)
    m = len(METRICS)
    if len(df) != spec.size * m:
        raise FreqscootError("sweep file", str(path), f"has {len(df)} rows, expected {spec.size * m}: incomplete")
    first_rows = df.iloc[::m]
    arrays = {k: v for k, v in zip(METRICS, df["value"].astype(float).to_numpy().reshape(spec.size, m).T)}
    arrays["valid"] = first_rows["valid"].astype(int).to_numpy().astype(bool)
    arrays["invalid_reason"] = first_rows["invalid_reason"].to_numpy().astype(str)
    arrays["deck.comfort"] = first_rows["comfort"].to_numpy().astype(str)
    return to_dataset(spec, arrays)


# -- files -------------------------------------------------------------------------------------

def check_output(out: "str | Path", *, psd: bool = False) -> Path:
    """``out`` as a Path if it ends in .nc or .csv (.nc only when it holds PSDs), else a one-line error."""
    out = Path(out)
    if out.suffix.lower() not in OUTPUT_SUFFIXES:
        raise FreqscootError("--out", str(out), "must end in .nc (NetCDF) or .csv (long format)")
    if psd and out.suffix.lower() != ".nc":
        raise FreqscootError("--out", str(out), "PSDs are written to NetCDF only; use a .nc output with --psd")
    return out


def resource_estimate(spec: SweepSpec, out: "str | Path | None" = None, *, load: bool = True) -> dict:
    """What running ``spec`` will take [bytes]: ``{"memory", "disk", "holds_result"}``.

    Memory: one chunk's working memory (``CHUNK_BYTES``), plus the whole result (``RESULT_BYTES``) when
    it is held: without ``out``, for a ``.nc`` output (NetCDF3 writes whole variables), or with
    ``load``. A ``.csv`` output without ``load`` streams chunk by chunk. Disk (with ``out``): the chunks
    still to compute in ``OUT.parts/`` (``PARTS_BYTES``) plus the combined file (``OUTPUT_BYTES``), both
    present at the end. The per-configuration costs are measured (module constants).
    """
    out = None if out is None else Path(out)
    holds = out is None or load or out.suffix.lower() == ".nc"
    memory = min(spec.chunk_size, spec.size) * CHUNK_BYTES[spec.psd] + (spec.size * RESULT_BYTES[spec.psd] if holds else 0)
    disk = 0
    if out is not None:
        parts = parts_dir(out)
        done = len(list(parts.glob("chunk-*.npz"))) if parts.is_dir() else 0
        remaining = max(spec.size - done * spec.chunk_size, 0)
        disk = remaining * PARTS_BYTES[spec.psd] + spec.size * OUTPUT_BYTES[(out.suffix.lower(), spec.psd)]
    return {"memory": memory, "disk": disk, "holds_result": holds}


def check_resources(spec: SweepSpec, out: "str | Path | None" = None, *, load: bool = True) -> dict:
    """Refuse, before any work, a sweep whose :func:`resource_estimate` exceeds the memory available
    now or the free disk of the output's folder (:mod:`freqscoot.resources`; where the system tells
    neither, that check is not made). Returns the estimate.

    Raises
    ------
    FreqscootError
        One line: the configuration count, the estimate against what is available, and what to change.
    """
    from ..resources import available_memory, format_bytes, free_disk

    est = resource_estimate(spec, out, load=load)
    shape = " × ".join(str(n) for n in spec.shape)
    what = f"{spec.size} configurations ({shape})"
    psd = "with --psd" if spec.psd else "without --psd"
    have = available_memory()
    if have is not None and est["memory"] > have[0]:
        if est["holds_result"]:
            held = ("a .nc result is held in memory while written" if out is not None and Path(out).suffix.lower() == ".nc"
                    else "the result is held in memory")
            need = (f"{held}: ~{format_bytes(est['memory'])} ({format_bytes(RESULT_BYTES[spec.psd])} per "
                    f"configuration {psd}, measured)")
            fix = "sweep fewer configurations" + ("" if spec.psd or spec.method == "sobol" else
                                                  ", or write .csv (streamed chunk by chunk)")
        else:
            need = (f"a chunk of {spec.chunk_size} takes ~{format_bytes(est['memory'])} "
                    f"({format_bytes(CHUNK_BYTES[spec.psd])} per configuration {psd}, measured)")
            fix = "give a smaller --chunk-size"
        raise FreqscootError("sweep", what, f"{need}, more than the {format_bytes(have[0])} available "
                             f"({have[1]}); {fix}")
    free = None if out is None else free_disk(out)
    if free is not None and est["disk"] > free:
        raise FreqscootError("sweep", what, f"needs ~{format_bytes(est['disk'])} of disk for {Path(out).name} and its "
                             f"chunks in {parts_dir(out).name}/ ({format_bytes(PARTS_BYTES[spec.psd])} + "
                             f"{format_bytes(OUTPUT_BYTES[(Path(out).suffix.lower(), spec.psd)])} per configuration "
                             f"{psd}, measured), more than the {format_bytes(free)} free there; sweep fewer "
                             "configurations or write elsewhere")
    return est


def save_sweep(ds, out: "str | Path") -> Path:
    """Write a sweep Dataset to ``.nc`` (NetCDF3, scipy backend) or ``.csv`` (long format), atomically."""
    out = check_output(out, psd="psd" in ds)
    if out.suffix.lower() == ".nc":
        with atomic_open(out, "wb") as fh:
            ds.to_netcdf(fh, engine="scipy")
        return out
    spec = SweepSpec.from_json(ds.attrs["sweep_spec"])
    flat = {k: ds[k].values.reshape(-1) for k in (*METRICS, *STATE_VARS)}
    flat["invalid_reason"] = flat["invalid_reason"].astype(str)
    flat["deck.comfort"] = flat["deck.comfort"].astype(str)
    step = spec.chunk_size
    blocks = ((lo, min(spec.size, lo + step), {k: v[lo:lo + step] for k, v in flat.items()})
              for lo in range(0, spec.size, step))
    _write_csv(spec, out, blocks)
    return out


def load_sweep(path: "str | Path"):
    """Read a sweep result (``.nc`` or ``.csv``) as an :class:`xarray.Dataset`."""
    import xarray as xr

    path = check_output(path)
    if path.suffix.lower() == ".csv":
        return read_csv(path)
    return xr.load_dataset(path, engine="scipy")


# -- driver ------------------------------------------------------------------------------------

def _interactive(stream) -> bool:
    """Whether someone watches ``stream``: a terminal, or a Jupyter cell's output (ipykernel's
    ``OutStream``, where the plain tqdm bar redraws in place; it is not a tty)."""
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty()) or type(stream).__module__.startswith("ipykernel")


def _progress_bar(total: int, initial: int, progress):
    from tqdm import tqdm   # the plain bar: tqdm.auto warns in notebooks without ipywidgets

    if progress is None:      # automatic: a bar on a terminal or in a Jupyter notebook, if there is more than a chunk
        progress = _interactive(sys.stderr) and total > 1
    return tqdm(total=total, initial=initial, disable=not progress, unit="chunk", desc="sweep", file=sys.stderr)


def run_sweep(spec: SweepSpec, out: "str | Path | None" = None, *, client=None, progress=None,
              on_chunk: Callable[[int], None] | None = None, load: bool = True, keep_parts: bool = False):
    """Evaluate every configuration of ``spec``, chunk by chunk; optionally write ``out``.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`freqscoot.sweeps.sweep_spec`.
    out : str or Path, optional
        ``.nc`` or ``.csv``. Chunks are kept in ``OUT.parts/`` until the end, so that an
        interrupted run resumes from its finished chunks.
    client : dask.distributed.Client, optional
        Run the chunks on this cluster (same results as in-process).
    progress : bool, optional
        tqdm bar over chunks; default: on a terminal or in a Jupyter notebook, with more than one chunk.
    on_chunk : callable, optional
        Called with the chunk index after each chunk is stored (e.g. to log or interrupt).
    load : bool
        Return the Dataset. ``False`` (for sweeps too large for memory, with ``out`` a .csv)
        returns a Dataset with only the attributes (counts of invalid points).
    keep_parts : bool
        Keep ``OUT.parts/`` after combining.

    Returns
    -------
    xarray.Dataset
        See :func:`to_dataset`; ``attrs["n_invalid"]``, ``attrs["invalid_counts"]``.
    """
    import xarray as xr

    out = None if out is None else check_output(out, psd=spec.psd)
    check_resources(spec, out, load=load)
    store = ChunkStore(spec, None if out is None else parts_dir(out))
    done = store.done()
    todo = [i for i in range(spec.n_chunks) if i not in done]
    bar = _progress_bar(spec.n_chunks, len(done), progress)

    def finished(i: int, arrays: dict) -> None:
        store.save(i, arrays)
        bar.update(1)
        if on_chunk is not None:
            on_chunk(i)

    try:
        if client is not None:
            from .distributed import run_chunks
            run_chunks(client, spec, todo, finished)
        else:
            for i in todo:
                finished(i, evaluate_chunk(spec, i))
    finally:
        bar.close()

    ds = None
    if out is not None and out.suffix.lower() == ".csv":
        tally = {"valid": [], "reason": Counter()}

        def blocks():
            for i in range(spec.n_chunks):
                a = store.load(i)
                n_bad, counts = _summary(a["valid"], a["invalid_reason"].astype(object))
                tally["valid"].append(n_bad)
                tally["reason"].update(counts)
                yield (*spec.chunk_bounds(i), a)

        def attrs():
            counts = dict(sorted(tally["reason"].items(), key=lambda kv: -kv[1]))
            return _attrs(spec, sum(tally["valid"]), counts)

        _write_csv(spec, out, blocks())
        ds = xr.Dataset(attrs={k: v for k, v in attrs().items()})
        if load:
            ds = _combine(spec, store)
    else:
        ds = _combine(spec, store)
        if out is not None:
            save_sweep(ds, out)
    if not keep_parts:
        store.remove()
    return ds


def _combine(spec: SweepSpec, store: ChunkStore):
    """All chunks into one Dataset (holds the whole result in memory)."""
    first = store.load(0)
    full = {}
    for k, v in first.items():
        dtype = object if v.dtype.kind == "U" else v.dtype
        full[k] = np.empty((spec.size,) + v.shape[1:], dtype=dtype)
    for i in range(spec.n_chunks):
        lo, hi = spec.chunk_bounds(i)
        for k, v in (first if i == 0 else store.load(i)).items():
            full[k][lo:hi] = v
    return to_dataset(spec, full)
