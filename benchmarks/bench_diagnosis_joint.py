"""Benchmark of the joint diagnosis of several rides (issue #9 item 5).

    python benchmarks/bench_diagnosis_joint.py [--seeds N] [--skip-table]

1. Time (CPU seconds of this process, BLAS threads pinned to 1, best of 3) of the joint
   diagnosis of 3 rides of one scooter (60 s, 1 kHz, four channels; 15, 19 and 23 km/h on
   class A, B, A roads; a 66 Hz handlebar mode), split into the three single-ride
   diagnoses and the joint stage.
2. Per scenario over N seeds (default 5), 3 rides at 15/19/23 km/h, 40 s, 1 kHz, road
   classes drawn A/B: a handlebar mode at f_n drawn log-uniform in 25-90 Hz (≥ 10 % from
   every model mode; ζ 0.02-0.06, participation 0.5-1), an out-of-round front wheel
   (run-out 0.5-2 mm), and no effect. Columns: rides whose own diagnosis names the
   effect, the median frequency error of those, whether the joint diagnosis shares it and
   its frequency error (for lines: of the fundamental, median over rides), the other
   shared findings, the joint error before → after [dB].
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from bench_diagnosis import _cpu  # noqa: E402  (CPU time, best of n; benchmarks/ is the script's path)
from freqscoot.diagnosis import diagnose  # noqa: E402
from freqscoot.diagnosis.generator import one_scooter_rides  # noqa: E402
from freqscoot.diagnosis.joint import diagnose_rides  # noqa: E402
from freqscoot.model.assembly import assemble  # noqa: E402
from freqscoot.model.modes import mode_list  # noqa: E402

SPEEDS = (15.0, 19.0, 23.0)


def timing():
    rs = one_scooter_rides(1, SPEEDS, ("A", "B", "A"), mode_hz=66.0, duration_s=60.0)
    runs = [r.run for r in rs]
    t_alone, _ = _cpu(lambda: [diagnose(r) for r in runs])
    t_joint, j = _cpu(lambda: diagnose_rides(runs))
    d = j.to_dict()
    print("| 3 rides (60 s, 4 channels, 1 kHz; 15/19/23 km/h) | CPU time, best of 3 [s] |\n|---|---|")
    print(f"| three single-ride diagnoses | {t_alone:.2f} |")
    print(f"| joint diagnosis (the three + the joint stage) | {t_joint:.2f} |")
    print(f"| joint stage alone | {t_joint - t_alone:.2f} |")
    print(f"\nshared: {', '.join(f['cause'] for f in d['findings']) or '–'}; "
          f"joint error {d['error_db']['before']:.2f} -> {d['error_db']['after']:.2f} dB\n")


def _draw(scenario, seed):
    rng = np.random.default_rng(1000 + seed)
    classes = tuple("AB"[int(i)] for i in rng.integers(2, size=len(SPEEDS)))
    if scenario == "unmodelled_mode":
        from freqscoot.config import CASES, load_config

        model = [m.frequency_hz for m in mode_list(assemble(load_config(CASES[0]).flat()))]
        for _ in range(100):
            fn = float(np.exp(rng.uniform(np.log(25.0), np.log(90.0))))
            if all(abs(fn / f - 1) >= 0.10 for f in model):
                break
        return one_scooter_rides(seed, SPEEDS, classes, mode_hz=fn, mode_damping=float(rng.uniform(0.02, 0.06)),
                                 mode_participation=float(rng.uniform(0.5, 1.0)))
    if scenario == "periodic_excitation":
        return one_scooter_rides(seed, SPEEDS, classes, runout_m=1e-3 * float(rng.uniform(0.5, 2.0)))
    return one_scooter_rides(seed, SPEEDS, classes)


def table(seeds):
    print("| scenario | seed | truth [Hz] | found alone (rides) | alone freq. error [%] | shared | joint freq. error [%] "
          "| other shared findings | joint error before → after [dB] | time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scenario in ("unmodelled_mode", "periodic_excitation", "none"):
        for seed in range(seeds):
            rs = _draw(scenario, seed)
            t = time.process_time()
            j = diagnose_rides([r.run for r in rs], [r.config for r in rs][0].replace(lambda_min_m=0.02)).to_dict()
            dt = time.process_time() - t
            truth = [next((x["frequency_hz"] for x in r.truth if x["cause"] == scenario), None) for r in rs]
            alone = [next((f["frequency_hz"] for f in r["alone"]["findings"] if f["cause"] == scenario), None)
                     for r in j["rides"]]
            err_alone = [100 * abs(a / t_ - 1) for a, t_ in zip(alone, truth) if a is not None and t_]
            shared = next((f for f in j["findings"] if f["cause"] == scenario), None)
            err_joint = ("–" if shared is None or truth[0] is None else
                         f"{100 * np.median([abs(f / t_ - 1) for f, t_ in zip(shared['frequency_hz_per_ride'], truth)]):.2f}")
            others = [f["cause"] for f in j["findings"] if f["cause"] != scenario]
            print(f"| {scenario} | {seed} | {'–' if truth[0] is None else f'{truth[0]:.2f}'} | "
                  f"{sum(a is not None for a in alone)}/{len(rs)} | "
                  f"{f'{np.median(err_alone):.2f}' if err_alone else '–'} | {'yes' if shared else 'no'} | {err_joint} | "
                  f"{', '.join(others) or '–'} | {j['error_db']['before']:.2f} → {j['error_db']['after']:.2f} | {dt:.1f} |")
    print("\n(model configuration: paper-2.5bar-23kmh at each ride's speed, λ_min = 0.02 m as the data's road; "
          "lines: truth = the first ride's wheel frequency, error = median over rides)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--skip-table", action="store_true")
    a = ap.parse_args()
    timing()
    if not a.skip_table:
        table(a.seeds)
