"""``freqscoot sweep``: grid / Latin-hypercube / Sobol' sweeps to NetCDF or CSV, in-process or on Dask."""

from __future__ import annotations

import sys
from pathlib import Path


_CASE_HELP = "case name (paper-2.5bar-23kmh, paper-1.5bar-17kmh, design-suspension-isolation) or TOML file"


def add_parser(sub) -> None:
    """Register the ``sweep`` subcommand on the main CLI's subparsers."""
    p = sub.add_parser("sweep", help="parameter sweeps (grid, LHS, Sobol') to NetCDF or CSV, optionally on Dask",
                       description="Sweep configuration parameters (dotted TOML paths, e.g. frame.mass_kg) and "
                       "operating conditions (speed_kmh, road_class, tire_pressure_bar, rider_mass_kg). Points "
                       "outside the physical bounds are kept as invalid (NaN + reason), not errors.")
    p.add_argument("--config", required=True, metavar="CASE", help=_CASE_HELP)
    p.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:NUM",
                   help="full-grid dimension (repeatable); road_class=A:C or road_class=A,B,D for road classes")
    p.add_argument("--lhs", type=int, metavar="N", help="N Latin-hypercube points over the --range parameters")
    p.add_argument("--sobol", type=int, metavar="N", help="Sobol' indices: N (power of 2) base samples, N·(d+2) "
                   "evaluations; writes OUT.sobol.nc/.csv with S1/ST and confidence")
    p.add_argument("--range", action="append", default=[], metavar="NAME=LO:HI", help="sampled parameter (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="seed of the LHS / Sobol' design (default 0)")
    p.add_argument("--psd", action="store_true", help="keep the four PSDs at 512 frequencies (.nc only; 16.7 kB/config on disk, "
                   "50 kB in memory while written)")
    p.add_argument("--riding-time", type=float, default=1.0, metavar="H", help="daily riding time for A(8) [h]")
    p.add_argument("--chunk-size", type=int, default=None, metavar="K",
                   help="configurations per chunk (unit of resume and of a Dask task; default 4096)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scheduler", metavar="ADDR", help="run on this dask.distributed scheduler (tcp://host:8786)")
    g.add_argument("--dask-local", type=int, metavar="N", help="start a local Dask cluster of N workers")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (default: a bar on a terminal)")
    p.add_argument("--out", required=True, metavar="FILE.nc|FILE.csv",
                   help="result; an interrupted run resumes from FILE.parts/ when re-run with the same arguments")
    p.set_defaults(func=cmd_sweep)


def _sobol_path(out: Path) -> Path:
    return out.with_name(f"{out.stem}.sobol{out.suffix}")


def cmd_sweep(args) -> None:
    from ..files import check_not_input, config_input
    from .run import check_output, check_resources, invalid_summary, run_sweep
    from .space import CLI_NAMES, DEFAULT_CHUNK_SIZE, sobol_indices, sweep_spec

    out = check_output(args.out, psd=args.psd)
    cfg_file = config_input(args.config)
    check_not_input("--out", out, [cfg_file])
    # --chunk-size 0 is checked (and refused) by sweep_spec, not taken for "not given".
    chunk = DEFAULT_CHUNK_SIZE if args.chunk_size is None else args.chunk_size
    spec = sweep_spec(args.config, args.grid, ranges=args.range, lhs=args.lhs, sobol=args.sobol, seed=args.seed,
                      psd=args.psd, riding_time_h=args.riding_time, chunk_size=chunk,
                      names=CLI_NAMES)
    if spec.method == "sobol":
        check_not_input("--out (Sobol' indices)", _sobol_path(out), [cfg_file])
    if args.dask_local is not None:
        from .distributed import check_workers
        check_workers(args.dask_local)
    progress = False if args.no_progress else None
    # Only a Sobol' analysis needs the result in memory; otherwise CSV output streams.
    load = spec.method == "sobol"
    check_resources(spec, out, load=load)      # before a Dask cluster starts (run_sweep checks again)
    shape = " × ".join(str(s) for s in spec.shape)
    print(f"sweep: {spec.size} configurations ({shape}) in {spec.n_chunks} chunk(s)", file=sys.stderr)
    if args.scheduler is not None or args.dask_local is not None:
        from .distributed import dask_client

        with dask_client(args.scheduler, args.dask_local) as client:
            n_workers = len(client.scheduler_info().get("workers", {}))
            print(f"sweep: on Dask, scheduler {client.scheduler.address}, {n_workers} worker(s)", file=sys.stderr)
            ds = run_sweep(spec, out, client=client, progress=progress, load=load)
    else:
        ds = run_sweep(spec, out, progress=progress, load=load)
    print(f"wrote {out}; {invalid_summary(ds)}", file=sys.stderr)
    if "mode_veering" in ds.attrs:
        print(f"note: {ds.attrs['mode_veering']}", file=sys.stderr)
    if spec.method == "sobol":
        si = sobol_indices(ds)
        si_path = _sobol_path(out)
        _save_indices(si, si_path)
        print(f"wrote {si_path} (Sobol' S1, ST with {si.attrs['conf_level']:.0%} confidence)", file=sys.stderr)
        if si.attrs["n_groups_with_invalid"]:
            print(f"warning: {undefined_indices(si, ds)}", file=sys.stderr)
        _print_indices(si, ("deck.wk_rms", "handlebar.wh_rms", "front.dlc", "rear.dlc"))


def undefined_indices(si, ds) -> str:
    """One line: how many of a Sobol' analysis's (metric, grid point) groups have NaN indices, and
    the invalid points that cause it (each reason names the parameter or the combination)."""
    import numpy as np

    from .run import invalid_summary

    groups = int(np.prod([si.sizes[d] for d in si.ST.dims if d != "parameter"]))
    return (f"Sobol' indices undefined (NaN) in {si.attrs['n_groups_with_invalid']} of {groups} (metric, grid "
            f"point) groups: Saltelli's estimator needs every point valid, and {invalid_summary(ds)}; narrow the "
            "--range or --grid the reasons name")


def _save_indices(si, path: Path) -> None:
    from ..files import atomic_open

    if path.suffix.lower() == ".nc":
        with atomic_open(path, "wb") as fh:
            si.to_netcdf(fh, engine="scipy")
        return
    df = si.to_dataframe().reset_index()
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(df.to_csv(index=False, float_format="%.17g", na_rep="nan", lineterminator="\n"))


def _print_indices(si, metrics) -> None:
    """Total indices (grid-averaged if the sweep also has a grid) of the main metrics, one row per parameter."""
    sel = [m for m in metrics if m in si.metric.values]
    st = si.ST.sel(metric=sel)
    extra = [d for d in st.dims if d not in ("metric", "parameter")]
    if extra:
        st = st.mean(extra)
    w = max(len(p) for p in si.parameter.values) + 2
    print(f"{'total Sobol index ST':<{w}}" + "".join(f"{m:>18}" for m in sel))
    for p in si.parameter.values:
        print(f"{p:<{w}}" + "".join(f"{float(st.sel(metric=m, parameter=p)):>18.3f}" for m in sel))


__all__ = ["add_parser", "cmd_sweep"]
