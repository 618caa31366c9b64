"""Sweep spaces: parse ``NAME=START:STOP:NUM`` grids and ``NAME=LO:HI`` ranges, build the
design (full grid, Latin hypercube, Sobol'/Saltelli) and describe it as a :class:`SweepSpec`.

A sweep is a full grid (possibly empty) crossed with a table of samples (possibly none):
configuration ``k`` in C order over ``(grid dims..., sample)``. A spec is a plain,
JSON-serialisable value: it carries the base configuration itself (not only its name) so
that a remote Dask worker needs no file, and its hash identifies finished chunks on disk.

Parameters are dotted configuration paths (:data:`freqscoot.config.SCHEMA`) or
``road_class`` (letters; grid only, being categorical). Values outside the schema bounds
are *not* rejected here: those points come back invalid from the evaluator, so that a sweep
that crosses a physical limit still runs and reports how many points were invalid. The one
exception is a Sobol' range: Saltelli's estimator needs every point of the design valid, so a
``--range`` that leaves its parameter's own valid values (:func:`parameter_domain`: the schema
range, and the tire law's pressures for ``tire_pressure_bar``) is refused before any work.
Invalid points that only a combination of values makes (a centre of gravity beyond the
wheelbase, an unstable model) are known only after evaluating; ``freqscoot sweep`` then warns
that the indices are undefined, naming the reasons.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from functools import cached_property

import numpy as np

from ..config import OPTIONAL_SECTIONS, SCHEMA, TEXT_KEYS, Config, load_config, not_numeric_path
from ..errors import FreqscootError
from ..road import ROAD_CLASSES

#: Default configurations per chunk (one unit of work, of resume and of a Dask task).
DEFAULT_CHUNK_SIZE = 4096


@dataclass(frozen=True)
class InputNames:
    """How errors name a sweep's inputs: the Python arguments or the command-line options."""

    grid: str
    range: str
    lhs: str
    sobol: str
    grid_form: str      #: how to give a grid dimension
    range_form: str     #: how to give a sampled range
    lhs_form: str
    sobol_form: str


#: :func:`sweep_spec` / :func:`freqscoot.sweeps.sweep` arguments (the default).
API_NAMES = InputNames("grid", "ranges", "lhs", "sobol", "grid={NAME: values} or grid=['NAME=START:STOP:NUM']",
                       "ranges={NAME: (LO, HI)} or ranges=['NAME=LO:HI']", "lhs=N", "sobol=N")
#: ``freqscoot sweep`` options.
CLI_NAMES = InputNames("--grid", "--range", "--lhs", "--sobol", "--grid NAME=START:STOP:NUM", "--range NAME=LO:HI",
                       "--lhs N", "--sobol N")


def check_parameter(name: str, field_: str = "parameter") -> str:
    """Return ``name`` if it is a sweepable path, else raise naming the closest match."""
    if name == "road_class" or (name in SCHEMA and name not in TEXT_KEYS):
        return name
    raise FreqscootError(field_, name, not_numeric_path(name))


def _split(text: str, field_: str, form: str) -> tuple[str, list[str]]:
    name, sep, rest = str(text).partition("=")
    if not sep or not name.strip():
        raise FreqscootError(field_, text, f"must look like {form}")
    return check_parameter(name.strip(), field_), rest.split(":")


def _number(field_: str, text: str, what: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise FreqscootError(field_, text, f"{what} must be a number") from None
    if not math.isfinite(x):
        raise FreqscootError(field_, text, f"{what} must be finite")
    return x


def _road_classes(field_: str, text: str) -> np.ndarray:
    """``A:C`` (inclusive letter range) or ``A,B,D`` (list)."""
    rest = str(text).partition("=")[2].upper().replace(" ", "")
    ok = lambda c: len(c) == 1 and c in ROAD_CLASSES  # noqa: E731
    if ":" in rest:
        a, _, b = rest.partition(":")
        if not (ok(a) and ok(b)):
            raise FreqscootError(field_, text, "road_class takes letters A-H: road_class=A:C or road_class=A,B,D")
        if a > b:
            raise FreqscootError(field_, text, "reversed road-class range; write e.g. road_class=A:C")
        return np.array([c for c in "ABCDEFGH" if a <= c <= b])
    letters = rest.split(",")
    if not all(ok(c) for c in letters):
        raise FreqscootError(field_, text, "road_class takes letters A-H: road_class=A:C or road_class=A,B,D")
    return np.array(letters)


def parse_grid(text: str, field_: str = "--grid") -> tuple[str, np.ndarray]:
    """Parse ``NAME=START:STOP:NUM`` into ``(name, values)`` (``NUM`` evenly spaced values, ends included).

    ``road_class`` takes letters instead: ``road_class=A:C`` or ``road_class=A,B,D``.
    Errors name ``field_`` (the option or argument the text came with).

    Raises
    ------
    FreqscootError
        Unknown path, malformed text, ``NUM < 1`` or not an integer, ``START > STOP``
        (reversed), ``START == STOP`` with ``NUM > 1`` (empty range).
    """
    form = "NAME=START:STOP:NUM"
    name, parts = _split(text, field_, form)
    if name == "road_class":
        return name, _road_classes(field_, text)
    if len(parts) != 3:
        raise FreqscootError(field_, text, f"must look like {form}")
    start = _number(field_, parts[0], "START")
    stop = _number(field_, parts[1], "STOP")
    try:
        num = int(parts[2])
    except ValueError:
        raise FreqscootError(field_, text, "NUM must be an integer >= 1") from None
    if num < 1:
        raise FreqscootError(field_, text, "NUM must be >= 1")
    if start > stop:
        raise FreqscootError(field_, text, "reversed range: START must be <= STOP")
    if start == stop and num > 1:
        raise FreqscootError(field_, text, "empty range: START == STOP with NUM > 1")
    _check_grid_memory(field_, text, num)
    return name, np.linspace(start, stop, num)


#: Memory of one grid value in a :class:`SweepSpec` [B]: the array, the tuple of floats and the JSON
#: text its hash is made from; 89 B measured (85 MiB for a 10^6-value grid, Linux x86-64).
GRID_VALUE_BYTES = 90


def _check_grid_memory(field_: str, text: str, num: int) -> None:
    """Refuse a NUM whose values alone would not fit in the memory available now (the sweep's own
    size is checked later, :func:`freqscoot.sweeps.run.check_resources`, against its result)."""
    from ..resources import available_memory, format_bytes

    have = available_memory()
    if have is not None and num * GRID_VALUE_BYTES > have[0]:
        raise FreqscootError(field_, text, f"NUM = {num} values alone take ~{format_bytes(num * GRID_VALUE_BYTES)} "
                             f"({GRID_VALUE_BYTES} B each, measured), more than the {format_bytes(have[0])} available "
                             f"({have[1]}); give fewer")


def parse_range(text: str, field_: str = "--range", grid: str = "--grid") -> tuple[str, float, float]:
    """Parse ``NAME=LO:HI`` into ``(name, lo, hi)`` for Latin-hypercube or Sobol' sampling.

    Errors name ``field_``; ``grid`` is what a categorical parameter is pointed to instead.

    Raises
    ------
    FreqscootError
        Unknown path, ``road_class`` (categorical: use a grid), malformed, ``LO >= HI``.
    """
    form = "NAME=LO:HI"
    name, parts = _split(text, field_, form)
    if name == "road_class":
        raise FreqscootError(field_, text, f"road_class is categorical; sweep it with {grid} road_class=A:C")
    if len(parts) != 2:
        raise FreqscootError(field_, text, f"must look like {form}")
    lo = _number(field_, parts[0], "LO")
    hi = _number(field_, parts[1], "HI")
    if lo > hi:
        raise FreqscootError(field_, text, "reversed range: LO must be < HI")
    if lo == hi:
        raise FreqscootError(field_, text, "empty range: LO == HI")
    return name, lo, hi


def _range_item(name, value, o: "InputNames") -> tuple[str, float, float]:
    """One ``ranges={NAME: (LO, HI)}`` entry as :func:`parse_range` gives it, with its one-line
    errors (a categorical ``road_class`` pointed to a grid; anything but two numbers named)."""
    if name == "road_class":
        return parse_range(f"{name}={value}", o.range, o.grid)       # raises: categorical, use a grid
    try:
        lo, hi = value
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise FreqscootError(o.range, {name: value}, f"must be {o.range_form} with two numbers LO < HI") from None
    return parse_range(f"{name}={lo!r}:{hi!r}", o.range, o.grid)


def latin_hypercube(ranges, n: int, seed=0) -> np.ndarray:
    """``n`` Latin-hypercube points (n, d) scaled to ``ranges`` [(lo, hi), ...].

    One point in each of the ``n`` equal strata of every parameter (scipy.stats.qmc,
    seeded, so a spec reproduces its points).
    """
    from scipy.stats import qmc

    lo, hi = np.array(ranges, dtype=float).T
    u = qmc.LatinHypercube(d=len(lo), seed=np.random.default_rng(seed)).random(n)
    return lo + u * (hi - lo)


def sobol_problem(names, ranges) -> dict:
    """SALib problem description for ``names`` with bounds ``ranges``."""
    return {"num_vars": len(names), "names": list(names), "bounds": [list(map(float, r)) for r in ranges]}


def saltelli_sample(names, ranges, n: int, seed=0) -> np.ndarray:
    """Saltelli design for first-order and total Sobol' indices: ``n·(d+2)`` rows (SALib order).

    ``n`` must be a power of two (balance of the Sobol' sequence; SALib's requirement for
    its convergence properties).
    """
    from SALib.sample import sobol as sobol_sample

    return sobol_sample.sample(sobol_problem(names, ranges), n, calc_second_order=False, seed=seed)


def parameter_domain(cfg: Config, path: str) -> tuple[float, bool, float, str]:
    """Values of ``path`` that are valid on their own in ``cfg``: ``(lo, lo_open, hi, text)``.

    The schema range (:data:`freqscoot.config.SCHEMA`) and, for ``tire_pressure_bar``, the
    pressures of the configuration's tire law (paper Table 1: 1.5-2.5 bar); ``text`` states the
    interval with its unit and source. Points outside it are the evaluator's invalid points.
    """
    from ..model import tire

    spec = SCHEMA[path]
    lo, lo_open, hi, src = spec.lo, spec.lo_open, spec.hi, "the parameter's range"
    if path == "tire_pressure_bar":
        law = cfg.flat().get("tires.law")
        rng = tire.pressure_range(law)
        if rng is not None:
            lo, lo_open, hi = max(lo, rng[0]), lo_open and rng[0] <= lo, min(hi, rng[1])
            src = "paper Table 1" if not law else "the [tires.law] pressures"
    text = f"{'(' if lo_open else '['}{lo:g}, {'inf' if math.isinf(hi) else f'{hi:g}'}] {spec.unit} ({src})"
    return lo, lo_open, hi, text


def _check_sobol_ranges(cfg: Config, ritems, o: "InputNames") -> None:
    """Refuse a Sobol' range that leaves its parameter's valid values (its indices would be NaN)."""
    for name, lo, hi in ritems:
        dlo, lo_open, dhi, text = parameter_domain(cfg, name)
        if (lo > dlo if lo_open else lo >= dlo) and hi <= dhi:
            continue
        a, b = max(lo, dlo), min(hi, dhi)
        fix = (f", e.g. {name}={a:g}:{b:g}" if a < b and not (lo_open and a == dlo) else f" into {text.split(' (')[0]}")
        raise FreqscootError(o.range, f"{name}={lo:g}:{hi:g}",
                             f"leaves the valid values {text}; Sobol' indices need every point valid: narrow it{fix}")


def _check_count(field_: str, n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise FreqscootError(field_, n, "must be an integer >= 1")
    return int(n)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep, fully determined (JSON-serialisable; :attr:`hash` identifies it).

    Attributes
    ----------
    base : str
        Name or path of the base configuration (for the record).
    base_config : dict
        The base configuration's data (what is actually evaluated).
    grid : tuple of (path, tuple of values)
        Full-grid dimensions, outermost first.
    ranges : tuple of (path, lo, hi)
        Sampled parameters (LHS or Sobol').
    method : {None, "lhs", "sobol"}
    n : int
        LHS points, or the Sobol' base sample ``N`` (``N·(d+2)`` evaluations).
    seed : int
    psd : bool
        Keep the four PSDs at the metric frequencies.
    riding_time_h : float
        Daily riding time for A(8) [h].
    chunk_size : int
        Configurations per chunk.
    """

    base: str
    base_config: dict
    grid: tuple = ()
    ranges: tuple = ()
    method: str | None = None
    n: int = 0
    seed: int = 0
    psd: bool = False
    riding_time_h: float = 1.0
    chunk_size: int = DEFAULT_CHUNK_SIZE
    version: int = field(default=1)   # bump when the chunk format changes

    # -- identity
    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> "SweepSpec":
        d = json.loads(text)
        d["grid"] = tuple((p, tuple(v)) for p, v in d["grid"])
        d["ranges"] = tuple(tuple(r) for r in d["ranges"])
        return cls(**d)

    @cached_property
    def hash(self) -> str:
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    # -- shape
    @property
    def grid_names(self) -> tuple[str, ...]:
        return tuple(p for p, _ in self.grid)

    @property
    def sample_names(self) -> tuple[str, ...]:
        return tuple(r[0] for r in self.ranges)

    @property
    def parameters(self) -> tuple[str, ...]:
        return self.grid_names + self.sample_names

    @property
    def n_samples(self) -> int:
        if self.method == "lhs":
            return self.n
        if self.method == "sobol":
            return self.n * (len(self.ranges) + 2)
        return 0

    @property
    def shape(self) -> tuple[int, ...]:
        """Result shape: grid sizes, then the sample count (if sampled)."""
        return tuple(len(v) for _, v in self.grid) + ((self.n_samples,) if self.method else ())

    @property
    def dims(self) -> tuple[str, ...]:
        return self.grid_names + (("sample",) if self.method else ())

    @property
    def size(self) -> int:
        # math.prod: exact; np.prod in int64 wrapped round for more than 9.2e18 configurations.
        return math.prod(self.shape)

    @property
    def n_chunks(self) -> int:
        return -(-self.size // self.chunk_size)

    def chunk_bounds(self, i: int) -> tuple[int, int]:
        lo = i * self.chunk_size
        return lo, min(self.size, lo + self.chunk_size)

    # -- points
    def config(self) -> Config:
        return Config(self.base_config, source=self.base)

    @cached_property
    def samples(self) -> np.ndarray:
        """The sample table (n_samples, d), deterministic in the spec."""
        if not self.method:
            return np.empty((0, 0))
        names, bounds = self.sample_names, [r[1:] for r in self.ranges]
        if self.method == "lhs":
            return latin_hypercube(bounds, self.n, self.seed)
        return saltelli_sample(names, bounds, self.n, self.seed)

    def points(self, lo: int = 0, hi: int | None = None) -> dict[str, np.ndarray]:
        """Parameter values of configurations ``lo..hi-1`` (C order over :attr:`shape`)."""
        hi = self.size if hi is None else hi
        k = np.arange(lo, hi, dtype=np.int64)
        idx = np.unravel_index(k, self.shape) if self.shape else ()
        out = {p: np.asarray(v)[i] for (p, v), i in zip(self.grid, idx)}
        if self.method:
            s = self.samples[idx[-1]]
            out.update({p: s[:, j] for j, p in enumerate(self.sample_names)})
        return out


def _section_check(cfg: Config, names) -> None:
    """A swept field of a design option needs that option in the base configuration."""
    for section, fields in OPTIONAL_SECTIONS.items():
        swept = [f for f in fields if f"{section}.{f}" in names]
        if swept and section not in cfg:
            missing = [f"{section}.{f}" for f in fields if f"{section}.{f}" not in names]
            if missing:
                raise FreqscootError(f"{section}.{swept[0]}", "sweep",
                                     f"the base configuration has no [{section}], so {', '.join(missing)} "
                                     f"{'is' if len(missing) == 1 else 'are'} missing; sweep all its fields, or "
                                     "start from a configuration that has the section (e.g. design-suspension-isolation)")


def _grid_values(name: str, values) -> tuple:
    v = np.atleast_1d(np.asarray(values))
    if v.ndim != 1 or v.size == 0:
        raise FreqscootError(name, values, "grid values must be a non-empty 1-D sequence")
    if name == "road_class":
        letters = [str(c).upper() for c in v]
        bad = [c for c in letters if not (len(c) == 1 and c in ROAD_CLASSES)]
        if bad:
            raise FreqscootError("road_class", bad[0], "must be one of A, B, C, D, E, F, G, H")
        return tuple(letters)
    try:
        x = v.astype(float)
    except ValueError:
        raise FreqscootError(name, values, "grid values must be numbers") from None
    if not np.all(np.isfinite(x)):
        raise FreqscootError(name, values, "grid values must be finite")
    return tuple(float(a) for a in x)


def sweep_spec(config, grid=None, *, ranges=None, lhs: int | None = None, sobol: int | None = None, seed: int = 0,
               psd: bool = False, riding_time_h: float = 1.0, chunk_size: int = DEFAULT_CHUNK_SIZE,
               names: InputNames = API_NAMES) -> SweepSpec:
    """Validate and build a :class:`SweepSpec`.

    Parameters
    ----------
    config : str, Path or Config
        Base configuration (case name or TOML path).
    grid : mapping or sequence, optional
        ``{path: values}`` or ``["NAME=START:STOP:NUM", ...]`` (full grid, outer to inner).
    ranges : mapping or sequence, optional
        ``{path: (lo, hi)}`` or ``["NAME=LO:HI", ...]`` for ``lhs`` or ``sobol``.
    lhs : int, optional
        Number of Latin-hypercube points.
    sobol : int, optional
        Sobol' base sample N (power of two); ``N·(d+2)`` evaluations (first-order and total indices).
    seed : int
        Seed of the LHS / Sobol' scrambling.
    psd : bool
        Keep the PSDs (B, 4, 512) in the result (large: 16 kB per configuration).
    riding_time_h : float
        Daily riding time for A(8) [h].
    chunk_size : int
        Configurations per chunk (memory per worker ≈ chunk_size × 34 kB with PSDs, 0.3 kB without:
        :data:`freqscoot.sweeps.run.CHUNK_BYTES`).
    names : InputNames
        How errors name the inputs: :data:`API_NAMES` (``grid``, ``ranges``, ...; default) or
        :data:`CLI_NAMES` (``--grid``, ``--range``, ...; ``freqscoot sweep``).

    Raises
    ------
    FreqscootError
        One line naming the bad input (unknown path, bad range, NUM < 1, missing design-option
        fields, conflicting options).
    """
    from ..errors import check_range

    cfg = load_config(config)
    if isinstance(grid, (str, bytes)):
        grid = [grid]
    if isinstance(ranges, (str, bytes)):
        ranges = [ranges]
    o = names
    gitems = [parse_grid(g, o.grid) for g in grid] if grid is not None and not hasattr(grid, "items") else \
        [(check_parameter(k, o.grid), v) for k, v in (grid or {}).items()]
    gtuple = tuple((p, _grid_values(p, v)) for p, v in gitems)
    if ranges is not None and not hasattr(ranges, "items"):
        ritems = [parse_range(r, o.range, o.grid) for r in ranges]
    else:
        ritems = []
        for k, v in (ranges or {}).items():
            ritems.append(_range_item(k, v, o))
    if lhs is not None and sobol is not None:
        raise FreqscootError(o.sobol, sobol, f"choose one of {o.lhs} and {o.sobol}")
    method = "lhs" if lhs is not None else "sobol" if sobol is not None else None
    n = _check_count(o.lhs if method == "lhs" else o.sobol, lhs if lhs is not None else sobol) if method else 0
    if method == "sobol" and n & (n - 1):
        raise FreqscootError(o.sobol, n, "must be a power of two (e.g. 256, 1024) for a balanced Sobol' sequence")
    if method and not ritems:
        raise FreqscootError(getattr(o, method), n, f"needs at least one range: {o.range_form}")
    if ritems and not method:
        raise FreqscootError(o.range, ritems[0][0], f"needs {o.lhs_form} or {o.sobol_form}")
    if not gtuple and not method:
        raise FreqscootError(f"{o.grid}/{o.lhs}/{o.sobol}", "none given",
                             f"nothing to sweep: give {o.grid_form}, or {o.lhs_form} / {o.sobol_form} with "
                             f"{o.range_form}")
    swept = [p for p, _ in gtuple] + [r[0] for r in ritems]
    dup = sorted({p for p in swept if swept.count(p) > 1})
    if dup:
        where = ([f"{o.grid} {p}={v[0]}..{v[-1]} ({len(v)} values)" for p, v in gtuple if p == dup[0]]
                 + [f"{o.range} {r[0]}={r[1]:g}:{r[2]:g}" for r in ritems if r[0] == dup[0]])
        raise FreqscootError(dup[0], " and ".join(where), "is swept twice; give each parameter once")
    _section_check(cfg, swept)
    if method == "sobol":
        _check_sobol_ranges(cfg, ritems, o)
    check_range("riding_time_h", riding_time_h, 0.0, 24.0, "h")
    chunk_size = _check_count("chunk_size", chunk_size)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        # --seed -1 with --lhs/--sobol ended in NumPy's "expected non-negative integer" traceback.
        raise FreqscootError("seed", seed, "must be a non-negative integer")
    return SweepSpec(base=cfg.source, base_config=cfg.to_dict(), grid=gtuple, ranges=tuple(ritems), method=method,
                     n=n, seed=int(seed), psd=bool(psd), riding_time_h=float(riding_time_h), chunk_size=chunk_size)


def sobol_indices(ds, metrics=None, *, num_resamples: int = 100, conf_level: float = 0.95, seed: int = 0):
    """First-order (S1) and total (ST) Sobol' indices of a ``sobol`` sweep, with confidence half-widths.

    Parameters
    ----------
    ds : xarray.Dataset
        Result of a sweep with ``method == "sobol"`` (sample dimension in SALib order).
    metrics : sequence of str, optional
        Metric variables to analyse (default: all of :data:`freqscoot.metrics.METRICS`).
    num_resamples, conf_level, seed
        Bootstrap of the confidence intervals (SALib).

    Returns
    -------
    xarray.Dataset
        ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` on ``(grid dims..., metric, parameter)``.
        A metric with any invalid point in a group has NaN indices (Saltelli's estimator
        needs every row of the design); ``attrs["n_groups_with_invalid"]`` counts those
        (metric, grid point) groups. A metric the model leaves undefined at valid points (the
        contact length on the cut-off road) is NaN too, but not counted.
    """
    import warnings

    import xarray as xr
    from SALib.analyze import sobol as sobol_analyze

    from ..metrics import METRICS

    spec = SweepSpec.from_json(ds.attrs["sweep_spec"])
    if spec.method != "sobol":
        raise FreqscootError("sweep", spec.method or "grid", "Sobol' indices need a sweep made with "
                             "sweep(..., ranges=..., sobol=N) (freqscoot sweep --sobol N)")
    metrics = list(METRICS) if metrics is None else list(metrics)
    for m in metrics:
        if m not in METRICS:
            raise FreqscootError("metric", m, f"unknown; one of {', '.join(METRICS)}")
    problem = sobol_problem(spec.sample_names, [r[1:] for r in spec.ranges])
    gshape = spec.shape[:-1]
    keys = ("S1", "S1_conf", "ST", "ST_conf")
    res = {k: np.full(gshape + (len(metrics), len(spec.sample_names)), np.nan) for k in keys}
    bad_groups = 0
    valid = ds["valid"].values.reshape(gshape + (-1,))
    for j, m in enumerate(metrics):
        y = ds[m].values.reshape(gshape + (-1,))
        for g in np.ndindex(gshape):
            yy = y[g]
            if not np.all(np.isfinite(yy)):
                bad_groups += int(not valid[g].all())
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")   # constant outputs divide 0/0: NaN is the honest answer
                si = sobol_analyze.analyze(problem, yy, calc_second_order=False, num_resamples=num_resamples,
                                           conf_level=conf_level, seed=seed)
            for k in keys:
                res[k][g + (j,)] = si[k]
    dims = spec.grid_names + ("metric", "parameter")
    coords = {p: (p, np.asarray(v)) for p, v in spec.grid}
    coords.update(metric=("metric", np.array(metrics, dtype=object)),
                  parameter=("parameter", np.array(spec.sample_names, dtype=object)))
    long = {"S1": "first-order Sobol' index", "ST": "total Sobol' index"}
    data = {k: (dims, v, {"units": "-", "long_name": long.get(k, f"{conf_level:.0%} confidence half-width of "
                                                                     f"{k.split('_')[0]}")})
            for k, v in res.items()}
    attrs = {"title": "freqscoot Sobol' indices", "sweep_spec": ds.attrs["sweep_spec"], "n_base_samples": spec.n,
             "conf_level": conf_level, "n_groups_with_invalid": bad_groups}
    return xr.Dataset(data, coords=coords, attrs=attrs)
