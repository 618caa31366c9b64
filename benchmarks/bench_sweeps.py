"""Benchmark of sweeps (issue #3 part 5-6): batched metrics vs a python-control loop, Dask, a million configurations.

Run:  python benchmarks/bench_sweeps.py                    (Markdown table; ~1 min)
      python benchmarks/bench_sweeps.py --million 1000000  (adds the million-configuration CSV sweep
                                                             on a local Dask cluster; ~10 min on 2 cores)
      python benchmarks/bench_sweeps.py --json

"Full metric set" = what :func:`freqscoot.metrics.evaluate` returns with ``return_psd=True``:
modes, four PSDs at 512 frequencies, Wk/Wh-weighted RMS, A(8), DLC, contact loss, tire
deflection. The reference loop computes the same PSD algebra per configuration from
``control.frequency_response`` (weighted RMS, DLC, deflection and eigenvalues included), in
the same run, and its agreement with the batched result is reported. Single-threaded BLAS
("one core"): the thread variables are set before numpy is imported.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import control  # noqa: E402
import numpy as np  # noqa: E402

import freqscoot as fs  # noqa: E402
from freqscoot.comfort import weighting  # noqa: E402
from freqscoot.metrics import DEFAULT_METRIC_FREQUENCIES, evaluate  # noqa: E402
from freqscoot.road import class_gd_n0  # noqa: E402
from freqscoot.spectra.direct import road_psd_at  # noqa: E402
from freqscoot.sweeps import run_sweep, sweep_spec  # noqa: E402

CASE = "paper-2.5bar-23kmh"
RANGES = {"speed_kmh": (10, 25), "tire_pressure_bar": (1.5, 2.5), "rider_mass_kg": (60, 100),
          "tires.damping_front_Ns_m": (50, 300)}
LOOP_OUTPUTS = ("front_hub", "rear_hub", "deck", "handlebar", "feet", "grip",
                "tire_force_front", "tire_force_rear", "tire_deflection_front", "tire_deflection_rear")


def control_loop(points: dict, f: np.ndarray) -> dict:
    """Per configuration: state space, ``control.frequency_response``, PSDs and the scalar metrics."""
    base = fs.load_config(CASE)
    w = 2 * np.pi * f
    wk2, wh2 = np.abs(weighting("Wk", f)) ** 2, np.abs(weighting("Wh", f)) ** 2
    n = len(next(iter(points.values())))
    out = {k: np.empty(n) for k in ("deck.wk_rms", "handlebar.wh_rms", "front.dlc", "rear.deflection_rms_m")}
    psd = np.empty((n, 4, f.size))
    for k in range(n):
        cfg = base.replace(**{p: float(v[k]) for p, v in points.items()})
        model = fs.linear_model(cfg)
        sys_ = fs.state_space(cfg)
        idx = [list(sys_.output_labels).index(o) for o in LOOP_OUTPUTS]
        H = control.frequency_response(sys_, w).complex[idx]                  # (10, 2, nf) per road velocity
        h = (H[:, 0] + H[:, 1] * np.exp(-1j * w * float(model.delay_s))) * (1j * w)
        G = road_psd_at(f, float(model.speed_m_s), class_gd_n0(cfg["road_class"]), cfg["road_waviness"],
                        cfg["lambda_min_m"], cfg["lambda_max_m"])
        S = np.abs(h) ** 2 * G
        rms = np.sqrt(np.trapezoid(S, f, axis=-1))
        np.linalg.eigvals(sys_.A)                                               # the modes' share of the work
        out["deck.wk_rms"][k] = np.sqrt(np.trapezoid(S[4] * wk2, f))
        out["handlebar.wh_rms"][k] = np.sqrt(np.trapezoid(S[5] * wh2, f))
        out["front.dlc"][k] = rms[6] / float(model.static.load_front_n)
        out["rear.deflection_rms_m"][k] = rms[9]
        psd[k] = S[:4]
    out["psd"] = psd
    return out


def lhs_points(n: int, seed: int = 1) -> dict:
    spec = sweep_spec(CASE, ranges=RANGES, lhs=n, seed=seed)
    return spec.points()


def bench_batched(n: int, repeat: int = 3, chunk: int | None = None, base=CASE,
                  clock=time.perf_counter) -> tuple[float, dict]:
    pts = lhs_points(n)
    kw = {} if chunk is None else {"chunk": chunk}
    evaluate(base, {k: v[:256] for k, v in pts.items()}, return_psd=True, **kw)            # warm-up
    best = np.inf
    for _ in range(repeat):
        t0 = clock()
        r = evaluate(base, pts, return_psd=True, **kw)
        best = min(best, clock() - t0)
    return n / best, r


def bench_enveloping_ab(n: int, rounds: int, chunk: int | None = None) -> dict:
    """Throughput with the tire-enveloping input vs the plain cut-off, interleaved A/B/A/B...

    The VM's speed drifts by tens of per cent over minutes, so the two are alternated and
    each round's ratio is reported; the median ratio is the figure (issue #11: within 20 %).
    Timed in process CPU time (single-threaded BLAS), which other tenants of a loaded machine
    disturb far less than wall-clock time.
    """
    cut = fs.load_config(CASE).replace(short_wavelength="cutoff")
    env = fs.load_config(CASE).replace(short_wavelength="enveloping", lambda_min_m=0.02)
    rows = []
    for _ in range(rounds):
        a, _r = bench_batched(n, repeat=2, chunk=chunk, base=cut, clock=time.process_time)
        b, _r = bench_batched(n, repeat=2, chunk=chunk, base=env, clock=time.process_time)
        rows.append((a, b))
    ratio = [b / a for a, b in rows]
    return {"n": n, "cutoff_configs_per_s": [a for a, _ in rows], "enveloping_configs_per_s": [b for _, b in rows],
            "ratio": ratio, "median_ratio": float(np.median(ratio))}


def bench_dask(n: int, workers: int, chunk: int) -> dict:
    import distributed

    spec = sweep_spec(CASE, ranges=RANGES, lhs=n, seed=2, chunk_size=chunk)
    t0 = time.perf_counter()
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        started = time.perf_counter() - t0
        run_sweep(sweep_spec(CASE, ranges=RANGES, lhs=2 * workers, seed=2, chunk_size=1), client=client)  # warm
        t1 = time.perf_counter()
        ds = run_sweep(spec, client=client, progress=False)
        elapsed = time.perf_counter() - t1
    t2 = time.perf_counter()
    ref = run_sweep(spec, progress=False)
    in_process = time.perf_counter() - t2
    import xarray as xr
    xr.testing.assert_identical(ds, ref)
    return {"n": n, "workers": workers, "chunk": chunk, "cluster_start_s": started,
            "configs_per_s": n / elapsed, "in_process_configs_per_s": n / in_process, "identical": True}


def bench_million(n: int, workers: int) -> dict:
    """A CLI sweep of ``n`` configurations to CSV on a local cluster, in a child process (time, peak RSS)."""
    side = int(round(np.sqrt(n)))
    with tempfile.TemporaryDirectory(dir=os.environ.get("BENCH_TMP")) as tmp:
        out = Path(tmp) / "million.csv"
        cmd = [sys.executable, "-m", "freqscoot", "sweep", "--config", CASE,
               "--grid", f"speed_kmh=5:30:{side}", "--grid", f"rider_mass_kg=50:120:{side}",
               "--dask-local", str(workers), "--no-progress", "--out", str(out)]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        elapsed = time.perf_counter() - t0
        if proc.returncode:
            raise RuntimeError(proc.stderr)
        size = out.stat().st_size
    # ru_maxrss of the children: the largest of the CLI process and its reaped workers [kB on Linux].
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"n": side * side, "workers": workers, "time_s": elapsed, "configs_per_s": side * side / elapsed,
            "peak_rss_largest_process_mb": peak_mb, "csv_gb": size / 1e9, "stderr": proc.stderr.strip()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--batch", type=int, default=8192, help="configurations of the batched run")
    ap.add_argument("--loop", type=int, default=100, help="configurations of the python-control loop")
    ap.add_argument("--dask", type=int, default=32768, help="configurations of the Dask run (0: skip)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--million", type=int, default=0, help="configurations of the streamed CSV sweep (0: skip)")
    ap.add_argument("--chunk", type=int, default=None,
                    help="configurations per batched linear-algebra call (default: evaluate's)")
    ap.add_argument("--enveloping-ab", type=int, default=0, metavar="ROUNDS",
                    help="only: interleaved A/B rounds of cut-off vs tire-enveloping input (throughput ratio)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.enveloping_ab:
        ab = bench_enveloping_ab(args.batch, args.enveloping_ab, args.chunk)
        if args.json:
            print(json.dumps(ab, indent=2))
            return
        print("| round | cut-off [configs/CPU-s] | enveloping [configs/CPU-s] | ratio |")
        print("|---|---|---|---|")
        for i, (a, b, q) in enumerate(zip(ab["cutoff_configs_per_s"], ab["enveloping_configs_per_s"], ab["ratio"])):
            print(f"| {i + 1} | {a:,.0f} | {b:,.0f} | {q:.3f} |")
        print(f"| median | | | {ab['median_ratio']:.3f} |")
        return
    f = DEFAULT_METRIC_FREQUENCIES
    res = {}
    res["batched_configs_per_s"], batched = bench_batched(args.batch, chunk=args.chunk)

    pts = {k: v[:args.loop] for k, v in lhs_points(args.batch).items()}
    t0 = time.perf_counter()
    ref = control_loop(pts, f)
    res["control_loop_configs_per_s"] = args.loop / (time.perf_counter() - t0)
    res["speedup"] = res["batched_configs_per_s"] / res["control_loop_configs_per_s"]
    pos = ref["psd"] > 1e-30 * ref["psd"].max()     # above v/λ_min both are 0
    res["max_rel_diff_vs_control"] = {
        "psd": float(np.max(np.abs(batched["psd"][:args.loop][pos] / ref["psd"][pos] - 1))),
        **{k: float(np.max(np.abs(batched[k][:args.loop] / ref[k] - 1))) for k in ref if k != "psd"}}
    if args.dask:
        res["dask"] = bench_dask(args.dask, args.workers, chunk=4096)
    if args.million:
        res["million"] = bench_million(args.million, args.workers)

    if args.json:
        print(json.dumps(res, indent=2))
        return
    print("| benchmark (full metric set: modes, 4 PSDs × 512 f, Wk/Wh RMS, A(8), DLC, contact loss) | value |")
    print("|---|---|")
    print(f"| batched `evaluate`, {args.batch} LHS configurations, 1 core | {res['batched_configs_per_s']:,.0f} configs/s |")
    print(f"| loop over `control.frequency_response` + same algebra, {args.loop} configurations | "
          f"{res['control_loop_configs_per_s']:,.0f} configs/s ({res['speedup']:.0f}× slower) |")
    d = res["max_rel_diff_vs_control"]
    print("| max rel. difference batched vs control | " + ", ".join(f"{k} {v:.1e}" for k, v in d.items()) + " |")
    if args.dask:
        q = res["dask"]
        print(f"| Dask LocalCluster {q['workers']} workers × 1 thread, {q['n']} configurations, chunks of {q['chunk']} | "
              f"{q['configs_per_s']:,.0f} configs/s (in-process sweep {q['in_process_configs_per_s']:,.0f}; "
              f"cluster start {q['cluster_start_s']:.1f} s; results identical) |")
    if args.million:
        m = res["million"]
        print(f"| CLI sweep of {m['n']:,} configurations to CSV (streamed), Dask {m['workers']} workers | "
              f"{m['time_s']:.0f} s ({m['configs_per_s']:,.0f} configs/s), peak RSS {m['peak_rss_largest_process_mb']:.0f} MB "
              f"(largest process), CSV {m['csv_gb']:.1f} GB |")


if __name__ == "__main__":
    main()
