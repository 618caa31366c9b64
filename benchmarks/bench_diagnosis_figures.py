"""The diagnosis figures the documentation quotes that bench_diagnosis.py does not print.

    python benchmarks/bench_diagnosis_figures.py [--seeds N] [--noise-free-seeds N]

1. Noise-free runs: ``freqscoot simulate`` output (60 s at 1 kHz, written and read back as
   the CLI does) diagnosed against its own case, both paper cases: findings and the range of
   the error before any extension [dB].
2. The error after the extension over the band the gain is judged on [dB], per cause that
   falls short of "gain ≥ 3 dB in 9/10 seeds" (sensor_noise, stiffness_mismatch,
   damping_mismatch; the seeds of tests/test_diagnosis_hidden.py): the estimator floor a
   converged fit reaches.
3. How far the generator's tire-stiffness mismatch (one tire's Table 1 law × 0.3-0.5 or
   × 2.2-3.5) moves that wheel's mode, for both paper cases [%] (no diagnosis involved).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import tomli_w  # noqa: E402

from freqscoot.analysis import POINTS  # noqa: E402
from freqscoot.cli import _write_csv  # noqa: E402
from freqscoot.config import CASES  # noqa: E402
from freqscoot.diagnosis import diagnose  # noqa: E402
from freqscoot.diagnosis.scoring import issue_band_errors, run_seed  # noqa: E402
from freqscoot.measured import read_run  # noqa: E402
from freqscoot.metrics import evaluate  # noqa: E402
from freqscoot.simulation import simulate  # noqa: E402

SHORT_CAUSES = ("sensor_noise", "stiffness_mismatch", "damping_mismatch")
#: The generator's stiffness factors (freqscoot.diagnosis.generator, stiffness_mismatch).
STIFFNESS_FACTORS = (0.3, 0.5, 2.2, 3.5)


def noise_free_run(tmp: Path, case: str, seed: int):
    """What ``freqscoot simulate --duration 60 --fs 1000`` writes, read back."""
    res = simulate(case, 60.0, 1000.0, seed)
    csv = tmp / f"{case}-{seed}.csv"
    _write_csv(csv, ["time_s", *POINTS], [res.time_s] + [res.outputs[p] for p in POINTS])
    csv.with_suffix(".toml").write_text(tomli_w.dumps({**res.meta, "contact_loss_fraction": res.contact_loss_fraction}))
    return read_run(csv, csv.with_suffix(".toml"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10, help="seeds per short-of-3-dB cause")
    ap.add_argument("--noise-free-seeds", type=int, default=5, help="noise-free runs per paper case")
    args = ap.parse_args()

    errors, findings = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for case in CASES:
            for seed in range(1, args.noise_free_seeds + 1):
                d = diagnose(noise_free_run(Path(tmp), case, seed), case).to_dict()
                errors.append(d["error_db"]["before"])
                findings += len(d["findings"])
    print(f"noise-free runs ({len(errors)}: {', '.join(CASES)} × seeds 1-{args.noise_free_seeds}): "
          f"{findings} findings, error {min(errors):.2f}-{max(errors):.2f} dB")

    print("\n| cause | seeds | error after the extension, judged band [dB] | gain ≥ 3 dB | error before ≥ 3 dB |")
    print("|---|---|---|---|---|")
    for cause in SHORT_CAUSES:
        judged = [issue_band_errors(cause, run_seed(s, cause)[0][0]) for s in range(args.seeds)]
        after = [j["error_after_db"] for j in judged if j["error_after_db"] is not None]
        gains = sum(j["gain_db"] is not None and j["gain_db"] >= 3.0 for j in judged)
        ceiling = sum(j["error_before_db"] is not None and j["error_before_db"] >= 3.0 for j in judged)
        rng = f"{min(after):.2f}-{max(after):.2f}" if after else "–"
        print(f"| {cause} | {len(judged)} | {rng} | {gains}/{len(judged)} | {ceiling}/{len(judged)} |")

    print("\n| case | tire | mode | " + " | ".join(f"× {k:g}" for k in STIFFNESS_FACTORS) + " |")
    print("|---|---|---|" + "---|" * len(STIFFNESS_FACTORS))
    for case in CASES:
        for end in ("front", "rear"):
            r = evaluate(case, {f"tires.stiffness_scale_{end}": np.array((1.0,) + STIFFNESS_FACTORS)})
            hz = r[f"mode.{end}_wheel_hz"]
            change = 100 * (hz[1:] / hz[0] - 1)
            print(f"| {case} | {end} | {end}_wheel {hz[0]:.1f} Hz | " + " | ".join(f"{c:+.0f} %" for c in change) + " |")


if __name__ == "__main__":
    main()
