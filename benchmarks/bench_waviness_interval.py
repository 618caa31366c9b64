"""The road exponent named, or set apart as consistent with the model (docs/diagnosis.md, "The road
exponent is judged the same way").

    python benchmarks/bench_waviness_interval.py [--clean-seeds 20] [--bench-seeds 10] [--own-seeds 16]
        [--duration 60] [--fs 1000] [--jobs 2] [--json OUT]

Runs: test-bench runs without a named effect (seeds 100..; their road has w = 2 exactly), test-bench
runs with the ``road_waviness`` effect (a two-slope road, seeds 1..; a seed whose nonlinear tire does
not converge is reported and skipped), both ``--duration`` s at ``--fs``, and own-model runs with a
hidden road exponent (:func:`freqscoot.diagnosis.generator.hidden_effect_run`, seeds 0.., 60 s at
1 kHz). Each is diagnosed with the final model's intervals. *Named before* counts the runs whose
exponent the information criterion accepted (named now, or set apart: the set-apart rule acts after
the acceptance loop, so that is what the diagnosis named before it); *named now* those still named;
the true w (the bench's exponent above its break, the generator's w) beside the fitted profiled
parameter (w, or a long-wave break's extra exponent Δw_L) and its 95 % interval. ``--jobs`` processes (1: in this one).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_mode_notch import map_jobs  # noqa: E402


def one_run(kind: str, seed: int, duration_s: float, fs: float) -> dict:
    """Diagnose one run; its road exponent's fate (named / set apart / none) and numbers."""
    from freqscoot.diagnosis import diagnose
    from freqscoot.errors import FreqscootError

    out = {"kind": kind, "seed": seed}
    try:
        if kind == "own":
            from freqscoot.diagnosis.generator import hidden_effect_run

            sr = hidden_effect_run(seed, "road_waviness")
            d = diagnose(sr.run, sr.config).to_dict()
            out["true_w"] = float(sr.truth[0]["waviness"])
        else:
            from freqscoot.testbench import bench_run

            b = bench_run(seed, ("road_waviness",) if kind == "bench_waviness" else (), duration_s=duration_s, fs=fs)
            d = diagnose(b.run, None, axes=b.axes).to_dict()
            out["true_w"] = (float(b.truth.named[0].parameters["waviness_high"]) if b.truth.named else 2.0)
    except FreqscootError as e:
        return {**out, "skipped": str(e)}
    named = [(f, e) for f, e in zip(d["findings"], d["extensions"]) if f["cause"] == "road_waviness"]
    apart = [c for c in d["consistent_with_model"] if c["cause"] == "road_waviness"]
    if named:
        f, e = named[0]
        name = f["evidence"].get("road_parameter", "waviness")
        out.update(fate="named", form=e["name"], parameter=name, value=e["parameters"][name],
                   w=e["parameters"]["waviness"], interval_95=f["evidence"].get("interval_95"),
                   interval_scale=f["evidence"].get("interval_scale"))
    elif apart:
        c = apart[0]
        brk = c["parameter"] == "longwave_slope"
        out.update(fate="set apart", form="road_exponent_break" if brk else "road_exponent",
                   parameter="longwave_slope" if brk else "waviness", value=c["best_value"],
                   interval_95=c["interval_95"], interval_scale=c["interval_scale"])
    else:
        out.update(fate="none")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clean-seeds", type=int, default=20)
    ap.add_argument("--bench-seeds", type=int, default=10)
    ap.add_argument("--own-seeds", type=int, default=16)
    ap.add_argument("--duration", type=float, default=60.0, help="test-bench record length [s]")
    ap.add_argument("--fs", type=float, default=1000.0, help="test-bench sample rate [Hz]")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    jobs = ([("clean", 100 + s) for s in range(a.clean_seeds)] + [("bench_waviness", 1 + s) for s in range(a.bench_seeds)]
            + [("own", s) for s in range(a.own_seeds)])
    rows = map_jobs(one_run, [(k, s, a.duration, a.fs) for k, s in jobs], a.jobs)
    print("| run | seed | true w | fate | form | parameter | fitted | 95 % interval | λ |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "skipped" in r:
            print(f"| {r['kind']} | {r['seed']} | – | skipped: {r['skipped']} | | | | | |")
            continue
        iv = r.get("interval_95")
        ivt = "–" if r["fate"] == "none" else ("covers the range / none" if iv is None else f"{iv[0]:.3f}-{iv[1]:.3f}")
        lam = r.get("interval_scale")
        print(f"| {r['kind']} | {r['seed']} | {r['true_w']:.3f} | {r['fate']} | {r.get('form', '–')} | "
              f"{r['parameter']} | {r['value']:.3f} | {ivt} | {'–' if lam is None else f'{lam:.3g}'} |"
              if r["fate"] != "none" else f"| {r['kind']} | {r['seed']} | {r['true_w']:.3f} | none | – | – | – | – | – |")
    print()
    for kind in ("clean", "bench_waviness", "own"):
        sel = [r for r in rows if r["kind"] == kind and "skipped" not in r]
        if not sel:
            continue
        now = sum(r["fate"] == "named" for r in sel)
        before = now + sum(r["fate"] == "set apart" for r in sel)
        cov = [r for r in sel if r["fate"] == "named" and r.get("interval_95") and r["parameter"] == "waviness"]
        held = sum(r["interval_95"][0] <= r["true_w"] <= r["interval_95"][1] for r in cov)
        print(f"{kind}: named before {before}/{len(sel)}, named now {now}/{len(sel)}, set apart "
              f"{before - now}; named with an interval holding the true w: {held}/{len(cov)}")
    if a.json:
        from freqscoot.files import write_text

        write_text(a.json, json.dumps(rows, indent=1), field="--json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
