"""Is the test bench's battery pack a notch the clean bench lacks? (docs/diagnosis.md, "A notch test")

    python benchmarks/bench_mode_notch.py [--seeds 10] [--clean-seeds 20] [--jobs 2] [--json OUT]

For each test-bench run (60 s at 1 kHz; ``unmodelled_mode`` seeds 0.., clean seeds 100..) the
diagnosis is run and, on its final model's residual, the pure-resonance templates (participation
1) of the peak test are read as a dip test: their most negative matched-filter z, with the same
continuum, ripple removal and channel median (:func:`freqscoot.diagnosis.causes.modes._peak_statistic`),
against the peak test's Bonferroni point. Mode seeds report it within ±15 % of the pack's uncoupled
mount frequency, clean seeds anywhere in the band. ``--jobs`` processes (1: in this one).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402


def dip_statistic(seed: int, effects) -> dict:
    from freqscoot.diagnosis import diagnose, resonance
    from freqscoot.diagnosis.causes.modes import _peak_statistic
    from freqscoot.diagnosis.significance import normal_threshold, per_test_alpha
    from freqscoot.testbench import bench_run

    b = bench_run(seed, effects, duration_s=60.0, fs=1000.0)
    d = diagnose(b.run, None, axes=b.axes, intervals=False)
    ctx = d.context
    f0s, zetas, z, _ = _peak_statistic(ctx, d.state_after)
    # resonance.templates lists the templates damping ratio by damping ratio, participation by
    # participation within it, each (ζ, p) on the same f₀ grid (the grid depends on ζ only).
    p = np.concatenate([np.repeat(resonance.PARTICIPATIONS, np.sum(zetas == zz) // len(resonance.PARTICIPATIONS))
                        for zz in resonance.ZETAS])
    sel = p == 1.0
    zd, fd = z[sel], f0s[sel]
    out = {"seed": seed, "effects": list(effects), "threshold": float(normal_threshold(per_test_alpha("unmodelled_mode", z.size))),
           "findings": d.causes}
    if effects:
        fm = b.truth.named[0].parameters["uncoupled_hz"]
        near = np.abs(fd / fm - 1) < 0.15
        zd, fd = zd[near], fd[near]
        out.update(mount_hz=fm, coupled_hz=b.truth.named[0].frequency_hz)
    i, c = np.unravel_index(np.argmin(zd), zd.shape)
    out.update(min_z=float(zd[i, c]), at_hz=float(fd[i]), channel=ctx.channels[c])
    return out


def map_jobs(fn, args, jobs: int) -> list:
    """``[fn(*a) for a in args]``, in ``jobs`` processes where ``jobs`` > 1 (each diagnosis is
    single-threaded: BLAS on one thread above), in this one otherwise."""
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as ex:
            return list(ex.map(fn, *zip(*args)))
    return [fn(*a) for a in args]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--clean-seeds", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    jobs = [(s, ("unmodelled_mode",)) for s in range(a.seeds)] + [(100 + s, ()) for s in range(a.clean_seeds)]
    rows = map_jobs(dip_statistic, jobs, a.jobs)
    print("| run | seed | most negative z | at [Hz] | channel | pack mount / coupled [Hz] |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        pack = f"{r['mount_hz']:.1f} / {r['coupled_hz']:.1f}" if r["effects"] else "–"
        print(f"| {'pack' if r['effects'] else 'clean'} | {r['seed']} | {r['min_z']:.2f} | {r['at_hz']:.1f} | "
              f"{r['channel']} | {pack} |")
    thr = rows[0]["threshold"]
    for kind, sel in (("pack", [r for r in rows if r["effects"]]), ("clean", [r for r in rows if not r["effects"]])):
        if sel:
            zs = [r["min_z"] for r in sel]
            print(f"{kind}: z {min(zs):.2f} to {max(zs):.2f}, {sum(x < -thr for x in zs)}/{len(zs)} below -{thr:.2f}")
    if a.json:
        from freqscoot.files import write_text

        write_text(a.json, json.dumps(rows, indent=1), field="--json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
