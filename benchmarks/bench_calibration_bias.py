"""A calibration the diagnosis fits, graded against the truth: each ride alone and the rides jointly.

    python benchmarks/bench_calibration_bias.py [--seeds 41:51] [--path tires.damping_front_Ns_m] [--factor 2]

Per seed, two rides of the paper's scooter (``freqscoot.diagnosis.generator.one_scooter_rides``:
15 km/h on a class A road, 23 km/h on class B, 40 s at 1 kHz, the data's road beyond the band)
are diagnosed with a model whose ``--path`` is ``--factor`` times the truth (and the case's own
λ_min = 0.1 m, so the road's end differs too): each ride alone (``diagnose``, the calibration's
final-model 95 % interval, whether named or set apart) and both jointly (``diagnose_rides``, the
shared calibration's interval pooled over the rides). Printed per seed: the estimates over the
truth and whether each interval holds the truth; then the medians and coverage counts.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from freqscoot.diagnosis.generator import one_scooter_rides  # noqa: E402
from freqscoot.diagnosis.joint import diagnose_rides  # noqa: E402


def _estimate(findings, extensions, consistent, path):
    """(value, interval or None) of ``path``'s calibration in a result, named or set apart; None if neither."""
    for f, e in zip(findings, extensions):
        if f["evidence"].get("parameter") == path:
            return e["parameters"][path], f["evidence"].get("interval_95")
    for c in consistent:
        if c["parameter"] == path:
            return c["best_value"], c["interval_95"]
    return None


def _holds(iv, x) -> bool:
    return iv is not None and iv[0] <= x <= iv[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="41:51", help="first:stop (default 41:51)")
    ap.add_argument("--path", default="tires.damping_front_Ns_m", help="the model parameter made wrong")
    ap.add_argument("--factor", type=float, default=2.0, help="the model's value over the truth (default 2)")
    args = ap.parse_args(argv)
    a, b = (int(x) for x in args.seeds.split(":"))
    alone, joint = [], []
    t0 = time.perf_counter()
    print(f"model {args.path} = {args.factor:g} × truth; rides at 15 km/h (A) and 23 km/h (B), 40 s, 1 kHz\n")
    print("| seed | ride 1 alone / truth | holds | ride 2 alone / truth | holds | joint / truth "
          "| pooled interval / truth | holds |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in range(a, b):
        rs = one_scooter_rides(seed, (15.0, 23.0), ("A", "B"))
        cfg = rs[0].config
        truth = float(cfg[args.path])
        j = diagnose_rides([r.run for r in rs], cfg.replace(**{args.path: args.factor * truth}))
        cells = []
        for d in j.alone:
            got = _estimate(d.findings, d.extensions, d.consistent, args.path)
            alone.append(None if got is None else (got[0] / truth, _holds(got[1], truth)))
            cells += ["–", "–"] if got is None else [f"{got[0] / truth:.3f}", "yes" if _holds(got[1], truth) else "no"]
        jd = j.to_dict()
        got = _estimate(jd["findings"], jd["extensions"], jd["consistent_with_model"], args.path)
        joint.append(None if got is None else (got[0] / truth, _holds(got[1], truth)))
        if got is None:
            cells += ["–", "–", "–"]
        else:
            iv = "none" if got[1] is None else f"{got[1][0] / truth:.3f}-{got[1][1] / truth:.3f}"
            cells += [f"{got[0] / truth:.3f}", iv, "yes" if _holds(got[1], truth) else "no"]
        print(f"| {seed} | " + " | ".join(cells) + " |", flush=True)
    for name, rows in (("alone (per ride)", alone), ("joint", joint)):
        found = [r for r in rows if r is not None]
        med = float(np.median([r[0] for r in found])) if found else float("nan")
        print(f"\n{name}: calibrated in {len(found)}/{len(rows)}, median estimate / truth {med:.3f}, "
              f"interval holds the truth in {sum(r[1] for r in found)}/{len(rows)}")
    print(f"\n({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
