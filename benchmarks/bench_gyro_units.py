"""The gyroscope unit check on the public e-scooter rides (escooter_pavements): what it measures.

    python benchmarks/bench_gyro_units.py --data DIR [--every N] [--sessions S ...] [--json OUT.json]

``DIR`` is the ``data/pavement_data`` folder of byu-transpolab/escooter_pavements (as for
``bench_real_rides.py``; nothing of it is copied, this script only reads it; without ``DIR`` it says
so and exits 0). Every ``--every``-th session with a ``_Gyro.csv`` (default all) is read through
:func:`freqscoot.measured.read_run` with ``bench_real_rides``'s sidecar (handlebar, gyro in rad/s as
the headers say) and its GNSS speed trace. Printed per session: the scale ``s`` of
``dĝ/dt = −s·ω×ĝ`` the reader fitted (:func:`freqscoot.measured.gyro.gyro_scale`) with its standard
error and the stretch fitted, any ``gyro_units`` note, and the verdict the same fit would give
with the unit swapped (deg/s read as rad/s: ``s/57.3``, rad/s read as deg/s: ``57.3·s``; the fit
is linear in the rates, so this is exact). Then the summary docs/recording.md quotes.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_real_rides import sidecar  # noqa: E402


def read_session(acc: Path, gnss: Path, gyro: Path) -> dict:
    """One session through the reader: the unit check's fit, its note and the swapped verdicts."""
    import freqscoot.measured.gyro as gm
    from freqscoot.errors import FreqscootError
    from freqscoot.measured import read_run

    fits = []
    original = gm.gyro_scale

    def recording(*a, **k):
        fit = original(*a, **k)
        fits.append(fit)
        return fit

    gm.gyro_scale = recording          # read_run looks it up at call time (gyro_units_note)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            meta = Path(tmp) / "S.toml"
            meta.write_text(sidecar(acc, gyro, 2.5, 75.0))
            run = read_run(acc, meta, speed=gnss)
    except FreqscootError as e:
        return {"error": str(e)}
    finally:
        gm.gyro_scale = original
    out = {"notes": [str(n) for n in run.notes if n.kind == "gyro_units"]}
    fit = fits[0] if fits else None
    if fit is not None:
        k = gm.DEG_PER_RAD
        out.update(scale=fit.scale, se=fit.se, fitted_s=fit.duration_s, rate_rms_rad_s=fit.rate_rms_rad_s,
                   swapped_deg=gm.unit_verdict(gm.GyroScale(fit.scale / k, fit.se / k, 0.0, 0.0)),
                   swapped_rad=gm.unit_verdict(gm.GyroScale(fit.scale * k, fit.se * k, 0.0, 0.0)))
    return out


def summary(results: dict) -> dict:
    fitted = {k: r for k, r in results.items() if "scale" in r}
    s = np.array([r["scale"] for r in fitted.values()])
    out = {"sessions": len(results), "refused": sum("error" in r for r in results.values()), "fitted": len(fitted),
           "notes": sum(len(r.get("notes", ())) for r in results.values()),
           "caught_deg_read_as_rad": sum(r["swapped_deg"] == "deg/s" for r in fitted.values()),
           "caught_rad_read_as_deg": sum(r["swapped_rad"] == "rad/s" for r in fitted.values())}
    if s.size:
        out.update(scale_median=float(np.median(s)), scale_p5=float(np.percentile(s, 5)),
                   scale_p95=float(np.percentile(s, 95)), scale_min=float(s.min()), scale_max=float(s.max()))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="the set's data/pavement_data folder")
    ap.add_argument("--every", type=int, default=1, help="every N-th session (default 1: all)")
    ap.add_argument("--sessions", nargs="*", help="session folder names (default: all with a _Gyro.csv)")
    ap.add_argument("--json", type=Path, help="write all results here")
    args = ap.parse_args(argv)
    if not args.data.is_dir():
        print(f"skip: {args.data} not found (the escooter_pavements data are not shipped; see the docstring)")
        return 0
    found = []
    for d in sorted(p for p in args.data.iterdir() if p.is_dir()):
        if args.sessions and d.name not in args.sessions:
            continue
        files = [d / f"{d.name}_{k}.csv" for k in ("Acc", "GNSS", "Gyro")]
        if all(f.is_file() for f in files):
            found.append((d.name, *files))
    results = {}
    print("| session | s | se | fitted [s] | deg/s read as rad/s | rad/s read as deg/s | note |")
    print("|---|---|---|---|---|---|---|")
    for name, acc, gnss, gyro in found[::max(1, args.every)]:
        r = results[name] = read_session(acc, gnss, gyro)
        if "error" in r:
            print(f"| {name} | refused: {r['error'][:80]} |||||")
        elif "scale" in r:
            print(f"| {name} | {r['scale']:.3f} | {r['se']:.3f} | {r['fitted_s']:.0f} | {r['swapped_deg']} | "
                  f"{r['swapped_rad']} | {'; '.join(r['notes'])} |")
        else:
            print(f"| {name} | no fit (no segment of 2 s) |||||")
    total = summary(results)
    print(json.dumps(total, indent=1))
    if args.json:
        args.json.write_text(json.dumps({"sessions": results, "summary": total}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
