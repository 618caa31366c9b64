"""Diagnose the public e-scooter rides (escooter_pavements) one by one and check the answers agree.

    python benchmarks/bench_real_rides.py --data DIR [--sessions S ...] [--all-rates]
        [--pressure 2.5] [--mass 75] [--sensitivity 2] [--json OUT.json]

``DIR`` is the ``data/pavement_data`` folder of the repository byu-transpolab/escooter_pavements
(one folder per session with ``<S>_Acc.csv``, ``<S>_GNSS.csv`` and maybe ``<S>_Gyro.csv``). The set
has no license: nothing of it is copied anywhere; this script only reads it. Without ``DIR``
the script says so and exits 0 (CI has no data).

Per session (default: every session whose accelerometer runs at > 150 Hz, i.e. the 23 at
≈ 198 Hz), a sidecar is written into a temporary folder and

    freqscoot diagnose S_Acc.csv --meta S.toml --speed S_GNSS.csv --json S.json

is run as a user would (a fresh process). The sidecar gives what the set does not:

* ``tire_pressure_bar`` and ``rider_mass_kg`` (``--pressure``, ``--mass``): the set records
  neither. Assumption: 2.5 bar (the paper's nominal case) and 75 kg (an adult rider); the
  sensitivity of the conclusions to both is measured on ``--sensitivity`` sessions by rerunning
  at 1.5/2.0 bar (the tire law's measured range ends at 2.5 bar) and 60/90 kg.
* the mount: the three accelerometer axes as one triaxial sensor at ``handlebar`` (the set says
  "handlebar or stem", not which; the model's handlebar point is the nearest of its four), and
  the gyroscope file, when present, in a ``[gyro]`` table (its rates are rotated into the
  levelled frame and given to the ``orientation_leak`` detector as ``MeasuredRun.axes``).

Printed: a table (session, rate, duration used, speed mean/p10/p90, road class, error before →
after, findings as cause @ frequency [channels] and their parameters), then the consistency
summary across rides: which causes recur; whether each recurring cause's frequency is within
±5 % of its median over the rides (and, for speed-scaled causes, the speed-free parameter);
whether calibration estimates of one parameter lie inside each other's 95 % intervals; and
the fitted sensor-noise floors against the data sheet of the phone's accelerometer (the
file's preamble names it; Bosch BMI160: 180 µg/√Hz output noise density, data sheet
BST-BMI160-DS000, Table 2, normal mode) and against the lowest level the measured PSD itself
reaches in the band (a white floor cannot lie above the data). Independently of the diagnosis,
the low-band (1 Hz to 1.5 × the model's pitch mode) Welch coherence of the projected vertical
with the horizontals and gyro rates, against its H0 threshold, says whether the data show
gravity leakage at all.

Everything docs/real-rides.md states is printed here, so rerunning the script on new code
checks the document.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

# The sessions' speed is each phone's GNSS trace (a CSV, which the reader cannot tell from a
# speedometer's log): passed as --speed-tolerance with the diagnosis's figure for a GNSS speed.
from freqscoot.diagnosis.causes.calibration import GNSS_SPEED_TOLERANCE  # noqa: E402
from freqscoot.diagnosis.joint import interval_clause  # noqa: E402

#: Accelerometer output noise density [m/s²/√Hz] by the part the file's preamble names.
#: BMI160: 180 µg/√Hz (Bosch BST-BMI160-DS000, Table 2, normal mode); LSM6DSx class phones:
#: 90-130 µg/√Hz (ST DS11036 LSM6DSL: 90 µg/√Hz at ±2 g). Unknown parts: the BMI160 figure.
DATASHEET_NOISE = {"bmi160": (180e-6 * 9.80665, "Bosch BMI160 data sheet BST-BMI160-DS000, Table 2: 180 µg/√Hz"),
                   "lsm6dsl": (90e-6 * 9.80665, "ST LSM6DSL data sheet DS11036: 90 µg/√Hz")}
DEFAULT_PART = "bmi160"
#: Agreement of a recurring frequency across rides (issue #8 item 7).
FREQ_TOL = 0.05
#: The sensitivity variants (assumption check): pressure [bar] within the tire law's measured
#: range (1.5-2.5 bar, paper Table 1; the model refuses others without a [tires.law]), rider mass [kg].
VARIANTS = (("pressure", 1.5), ("pressure", 2.0), ("mass", 60.0), ("mass", 90.0))
#: Causes whose frequency scales with speed (compare their speed-free parameter instead;
#: ``road_waviness`` has a frequency only in its long-wave break form, v·n_b).
SPEED_SCALED = {"road_cutoff": "lambda_min_m", "periodic_excitation": None, "tire_enveloping": None,
                "road_waviness": "break_n_cycles_m"}


def _rate(acc: Path, lines: int = 2000) -> float:
    """Mean sample rate [Hz] of the first ``lines`` rows of an ``_Acc.csv`` (ns clock, first field)."""
    t = []
    with acc.open(encoding="utf-8", errors="replace") as fh:
        for line in fh:
            head = line.split(";")[0].strip()
            if head.isdigit():
                t.append(int(head))
                if len(t) >= lines:
                    break
    return (len(t) - 1) / ((t[-1] - t[0]) * 1e-9) if len(t) > 2 else float("nan")


def _part(acc: Path) -> str:
    with acc.open(encoding="utf-8", errors="replace") as fh:
        first = fh.readline().lower()
    return next((p for p in DATASHEET_NOISE if p in first), "unknown")


def sessions_in(data: Path, wanted=None, all_rates=False):
    """``[(session, acc, gnss, gyro or None, rate_hz)]`` of the sessions to diagnose."""
    out = []
    for d in sorted(p for p in data.iterdir() if p.is_dir()):
        if wanted and d.name not in wanted:
            continue
        acc, gnss, gyro = (d / f"{d.name}_{k}.csv" for k in ("Acc", "GNSS", "Gyro"))
        if not (acc.is_file() and gnss.is_file()):
            continue
        rate = _rate(acc)
        if all_rates or wanted or rate > 150.0:
            out.append((d.name, acc, gnss, gyro if gyro.is_file() else None, rate))
    return out


def sidecar(acc: Path, gyro: Path | None, pressure: float, mass: float) -> str:
    """The sidecar text for one session (module docstring: what is assumed)."""
    import tomli_w

    meta = {"tire_pressure_bar": pressure, "rider_mass_kg": mass, "time_column": "TimestampAcc [ns]",
            "channels": {"AccX": "handlebar", "AccY": "handlebar", "AccZ": "handlebar"}}
    if gyro is not None:
        meta["gyro"] = {"file": str(gyro), "GyroX": "handlebar", "GyroY": "handlebar", "GyroZ": "handlebar"}
    return tomli_w.dumps(meta)


def diagnose_cli(acc, gnss, meta, out: Path, wheel_tolerance=None, config=None, speed_tolerance=None):
    """``freqscoot diagnose`` in a fresh process: (JSON dict or None, error line, seconds). ``acc``,
    ``gnss`` and ``meta`` are one ride's files, or lists of several rides' (the joint diagnosis);
    ``gnss`` None: no speed trace (the sidecar's ``speed_kmh``). ``speed_tolerance`` is passed as
    ``--speed-tolerance`` where a speed trace is given (it describes that trace)."""
    accs, gnsss, metas = ([x] if isinstance(x, (str, Path)) or x is None else list(x) for x in (acc, gnss, meta))
    cmd = [sys.executable, "-m", "freqscoot", "diagnose", *map(str, accs)]
    for m, g in zip(metas, gnsss * len(metas) if gnsss == [None] else gnsss):
        cmd += ["--meta", str(m)] + ([] if g is None else ["--speed", str(g)])
    cmd += ["--json", str(out)] + ([] if wheel_tolerance is None else ["--wheel-tolerance", str(wheel_tolerance)]) \
        + ([] if config is None else ["--config", str(config)]) \
        + ([] if speed_tolerance is None or gnsss == [None] else ["--speed-tolerance", str(speed_tolerance)])
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        err = [ln for ln in p.stderr.splitlines() if ln.strip()]
        return None, err[-1] if err else f"exit {p.returncode}", dt
    return json.loads(out.read_text()), "", dt


def data_checks(acc, gnss, meta: Path, pitch_hz: float):
    """What the data show by themselves: duration used, lowest PSD level, low-band coherence with the axes."""
    from freqscoot.measured import read_run
    from freqscoot.spectra.welch import coherence, pooled_welch_psd

    run = read_run(acc, meta, speed=gnss, resolution_hz=0.5)
    fs = run.sample_rate_hz
    x = run.channels["handlebar"]
    w = pooled_welch_psd([x[a:b][None, :] for a, b in run.segment_ranges], fs, resolution_hz=0.5)
    f, S = np.asarray(w.frequency_hz), np.asarray(w.psd)[0]
    band = (f >= 1.0) & (f <= 0.4 * fs)
    floor_bound = float(np.sqrt(np.min(S[band])))                    # [m/s²/√Hz]
    a, b = max(run.segment_ranges, key=lambda r: r[1] - r[0])
    coh, top = {}, 1.5 * pitch_hz
    n_bins = 0
    for k, y in run.axes.items():
        fc, g = coherence(x[a:b], y[a:b], fs, resolution_hz=0.5)
        sel = (fc >= 1.0) & (fc <= top)
        n_bins += int(sel.sum())
        coh[k] = (float(np.max(g[sel])), float(fc[sel][np.argmax(g[sel])]))
    # H0 (no coherence): P(γ̂² > x) = (1 − x)^(n_d − 1), n_d independent segments (Bendat & Piersol
    # 2010, sec. 9.2.3); 50 %-overlapped Hann windows count as ≈ half their number; Bonferroni
    # over bins × axes at 5 %.
    nper = int(2 ** np.ceil(np.log2(fs / 0.5)))
    n_d = max(2.0, ((b - a) - nper // 2) // (nper // 2) / 2.0)
    alpha = 0.05 / max(n_bins, 1)
    thr = float(1.0 - alpha ** (1.0 / (n_d - 1.0)))
    leak = predicted_leak(run, (a, b), (1.0, top)) if "handlebar_gyro_x" in run.axes else None
    return {"leak": leak, "duration_s": run.duration_s, "rate_hz": fs, "n_segments": len(run.segment_ranges),
            "psd_floor_bound_m_s2_rthz": floor_bound, "coherence": coh, "coherence_threshold": thr,
            "coherence_band_hz": [1.0, top], "axes": list(run.axes), "speed": run.speed_distribution,
            "tilt": [n.numbers.get("tilt_deg") for n in run.notes if n.kind == "tilt"],
            "moving_deg": [n.numbers.get("moving_deg") for n in run.notes if n.kind == "tilt"]}


def predicted_leak(run, seg, band):
    """Gravity leakage into the projected vertical predicted from the gyroscope, against the data.

    The vertical is the projection on the record's mean gravity direction ĝ; a sensor tilting by
    θ(t) from its mean attitude reads ``g·cos θ`` there, a leak ``g·(1 − cos θ) ≈ g·θ²/2``, second
    order in the angle (the first-order ``g·sin θ`` goes into the horizontals). θ from the
    integrated rates: :func:`freqscoot.diagnosis.causes.rider.leak_bound_psd` (an upper bound:
    all three rates count). Returned: the rms tilt [deg] (the two levelled horizontal rates), and
    the bound's PSD over the measured vertical's, median and maximum over ``band`` [dB]
    (0.5 Hz Welch on segment ``seg``); None if the diagnosis has no such bound.
    """
    from types import SimpleNamespace

    from scipy.integrate import cumulative_trapezoid
    from scipy.signal import detrend

    from freqscoot.spectra.welch import welch_psd
    try:
        from freqscoot.diagnosis.causes.rider import leak_bound_psd
    except ImportError:
        return None
    fs = run.sample_rate_hz
    a, b = seg
    x = np.asarray(run.channels["handlebar"][a:b])
    wv = welch_psd(x, fs, resolution_hz=0.5)
    f = np.asarray(wv.frequency_hz)
    sel = (f >= band[0]) & (f <= band[1])
    rec = SimpleNamespace(axes={k: v[a:b] for k, v in run.axes.items()}, sample_rate_hz=fs, segment_ranges=((0, b - a),))
    ctx = SimpleNamespace(record=rec, f=f[sel], df=float(f[1] - f[0]))
    bound = leak_bound_psd(ctx, "handlebar")
    theta = [detrend(cumulative_trapezoid(run.axes[f"handlebar_gyro_{k}"][a:b], dx=1 / fs, initial=0.0)) for k in "xy"]
    ratio_db = 10 * np.log10(bound / np.asarray(wv.psd)[sel])
    return {"theta_rms_deg": float(np.degrees(np.sqrt(np.mean(theta[0] ** 2 + theta[1] ** 2)))),
            "leak_over_vertical_db_median": float(np.median(ratio_db)), "leak_over_vertical_db_max": float(ratio_db.max())}


def _wheel_diameter(case: str) -> float:
    """The model case's wheel diameter [m]."""
    from freqscoot.config import load_config
    from freqscoot.errors import FreqscootError

    try:
        return float(load_config(case)["wheel_diameter_m"])
    except (FreqscootError, OSError):
        return float("nan")


def _fmt_value(x) -> str:
    """A number, or a list of numbers (a finding's orders, its line variances), short."""
    if isinstance(x, (list, tuple)):
        return "[" + ",".join(_fmt_value(y) for y in x) + "]"
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def _fmt_params(p: dict) -> str:
    out = []
    for k, v in p.items():
        if k.startswith("model_"):
            continue
        if isinstance(v, dict):
            out.append(f"{k}=" + "/".join(_fmt_value(x) for x in v.values()))
        elif isinstance(v, (int, float, list)):
            out.append(f"{k}={_fmt_value(v)}")
    return ", ".join(out)


def findings_of(d: dict) -> list[dict]:
    """Findings with their extension's parameters and interval (when the finding has one)."""
    ext = {e["cause"]: e for e in d.get("extensions", [])}
    out = []
    for fd in d["findings"]:
        e = ext.get(fd["cause"], {})
        ev = fd.get("evidence", {})
        out.append({"cause": fd["cause"], "frequency_hz": fd.get("frequency_hz"), "channels": fd.get("channels", []),
                    "parameters": e.get("parameters", {}), "interval_95": ev.get("interval_95"),
                    "parameter": ev.get("parameter"), "at_acceptance": ev.get("estimate_at_acceptance"),
                    "model_value": e.get("parameters", {}).get("model_value"),
                    "statement": ev.get("statement"), "density_ug": ev.get("density_ug_per_rthz"),
                    "gain_criterion_met": ev.get("gain_criterion_met"), "model_mode_hz": ev.get("model_mode_hz"),
                    "split_robust": ev.get("split_robust"),
                    "mode": ev.get("mode"), "model_cutoff_hz": ev.get("model_cutoff_hz"),
                    "equivalent": [e["parameter"] for e in ev.get("equivalent_parameters") or []],
                    "leak_bound": {c: v.get("term_over_gyro_bound") for c, v in (ev.get("gyro_leak_bound") or {}).items()},
                    "rider_force": {c: (v["rms_N"], v["at"]) for c, v in (ev.get("rider_force") or {}).items()},
                    "rider_force_bound_N": ev.get("rider_force_bound_N"),
                    "corner_interval_95_hz": ev.get("corner_interval_95_hz")})
    return out


def _finding_text(f: dict) -> str:
    at = f" @ {f['frequency_hz']:.2f} Hz" if f["frequency_hz"] else ""
    iv = (f" 95% [{f['interval_95'][0]:.4g}, {f['interval_95'][1]:.4g}]" if f.get("interval_95")
          else " unidentified: no estimate" if f.get("parameter") else "")
    mode = f" [{f['mode']} mode, model {f['model_mode_hz']:.1f} Hz]" if f.get("model_mode_hz") else ""
    crit = "" if f.get("gain_criterion_met") is not False else " (gain criterion not met)"
    if f.get("leak_bound"):
        crit += " [fitted term / gyro leak bound: " + ", ".join(f"{v:.3g}" for v in f["leak_bound"].values() if v) + "]"
    if f.get("rider_force"):
        crit += " [rider force needed: " + ", ".join(f"{n:.0f} N rms at the {at}" for n, at in f["rider_force"].values()) \
            + f", bound {f['rider_force_bound_N']:.0f} N]"
    eq = f" [equally explained by {', '.join(f['equivalent'])}]" if f.get("equivalent") else ""
    marginal = " (marginal: not confirmed at the 40 %/60 % splits)" if f.get("split_robust") is False else ""
    return f"{f['cause']}{at}{mode} ({_fmt_params(f['parameters'])}{iv}){eq}{crit}{marginal}"


def _pitch_hz(case: str) -> float:
    from freqscoot.config import load_config
    from freqscoot.model.assembly import assemble
    from freqscoot.model.modes import mode_list

    return next((m.frequency_hz for m in mode_list(assemble(load_config(case).flat())) if m.label == "pitch"), 4.5)


def run_all(args) -> dict:
    found = sessions_in(args.data, args.sessions, args.all_rates)
    if not found:
        print(f"no session found in {args.data}")
        return {}
    pitch = _pitch_hz("paper-2.5bar-23kmh")
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, acc, gnss, gyro, rate in found:
            meta = tmp / f"{name}.toml"
            meta.write_text(sidecar(acc, gyro, args.pressure, args.mass))
            r = {"rate_file_hz": rate, "gyro": gyro is not None, "part": _part(acc)}
            try:
                r["data"] = data_checks(acc, gnss, meta, pitch)
            except Exception as exc:        # a reader failure is itself a result (and a bug to fix)
                r["read_error"] = " ".join(str(exc).split())
            d, err, dt = diagnose_cli(acc, gnss, meta, tmp / f"{name}.json", args.wheel_tolerance, args.config,
                                      args.speed_tolerance)
            r["seconds"] = dt
            if d is None:
                r["error"] = err
            else:
                r.update(road=d["road"], error_db=d["error_db"], gain_db=d["gain_db"], band_hz=d["band_hz"],
                         config=d["config"] if isinstance(d["config"], str) else d["config"].get("name"),
                         speed=d["operating_point"].get("speed_distribution"), findings=findings_of(d),
                         speed_tolerance=d["operating_point"].get("speed_tolerance"),
                         consistent=d.get("consistent_with_model", []))
            results[name] = r
            print(f"  diagnosed {name} in {dt:.1f} s" + (f": {err}" if d is None else ""), file=sys.stderr)
        ok = [n for n in results if "findings" in results[n]]
        joint = None
        if args.joint and len(ok) > 1:
            files = [next(s for s in found if s[0] == n) for n in ok]
            d, err, dt = diagnose_cli([f[1] for f in files], [f[2] for f in files], [tmp / f"{n}.toml" for n in ok],
                                      tmp / "joint.json", args.wheel_tolerance, args.config, args.speed_tolerance)
            joint = {"error": err, "seconds": dt} if d is None else {**d, "seconds": dt}
            print(f"  joint diagnosis of {len(ok)} rides in {dt:.1f} s" + (f": {err}" if d is None else ""),
                  file=sys.stderr)
        sens = {}
        for name in ok[:args.sensitivity]:
            _, acc, gnss, gyro, _ = next(s for s in found if s[0] == name)
            sens[name] = {}
            for what, value in VARIANTS:
                p, m = (value, args.mass) if what == "pressure" else (args.pressure, value)
                meta = tmp / f"{name}_{what}{value:g}.toml"
                meta.write_text(sidecar(acc, gyro, p, m))
                d, err, dt = diagnose_cli(acc, gnss, meta, tmp / f"{name}_{what}{value:g}.json", args.wheel_tolerance,
                                          args.config, args.speed_tolerance)
                sens[name][f"{what}={value:g}"] = ({"error": err} if d is None else
                                                  {"road": d["road"], "error_db": d["error_db"],
                                                   "findings": findings_of(d)})
                print(f"  sensitivity {name} {what}={value:g} in {dt:.1f} s", file=sys.stderr)
    return {"sessions": results, "sensitivity": sens, "joint": joint, "assumptions": {"pressure_bar": args.pressure,
                                                                        "rider_mass_kg": args.mass,
                                                                        "location": "handlebar"}}


def print_joint(res: dict) -> None:
    """The joint diagnosis (``--joint``): shared findings with their parameters, the causes not shared, and
    the per-cause consistency of the rides' own values (docs/diagnosis-joint.md)."""
    j = res.get("joint")
    if not j:
        return
    print(f"\n## All rides diagnosed jointly ({j['seconds']:.0f} s)\n")
    if "findings" not in j:
        print(f"FAILED: {j['error']}")
        return
    print(f"error before → after (mean over the rides): {j['error_db']['before']:.2f} → {j['error_db']['after']:.2f} dB\n")
    ext = {e["cause"]: e for e in j["extensions"]}
    print("Shared findings:")
    for f in j["findings"]:
        par = _fmt_params({k: v for k, v in ext.get(f["cause"], {}).get("parameters", {}).items()
                           if not k.endswith("_per_ride")})
        ev = f.get("evidence", {})
        print(f"  {f['cause']}" + (f" @ {f['frequency_hz']:.2f} Hz" if f.get("frequency_hz") else "")
              + f" ({par}); found alone in {len(f.get('rides_found_alone', []))}/{len(j['rides'])} rides"
              + (f" (+{len(f['rides_found_other_parameter'])} on another parameter)"
                 if f.get("rides_found_other_parameter") else "") + interval_clause(f) + "; "
              f"BIC gain {ev.get('bic_gain', float('nan')):.1f}")
    for c in j.get("consistent_with_model", []):
        print(f"  shared, consistent with the model: {c['statement']}")
    for ns in j.get("not_shared", []):
        print(f"  not shared: {ns['cause']} ({len(ns.get('rides', []))} rides): {ns.get('reason')}")
    for c in j.get("consistency", []):
        print(f"  consistency {c['cause']} ({c['quantity']}, {c['rule']}): agree {c['agree']}, spread {c['spread']}")


def print_table(res: dict) -> None:
    print("\n## Per ride\n")
    print("| session | fs [Hz] | used [s] | v mean/p10/p90 [km/h] | road | error [dB] before → after | findings |")
    print("|---|---|---|---|---|---|---|")
    for name, r in res["sessions"].items():
        if "findings" not in r:
            print(f"| {name} | {r['rate_file_hz']:.1f} | - | - | - | - | FAILED: {r.get('error') or r.get('read_error')} |")
            continue
        v = r["speed"] or {}
        dur = r.get("data", {}).get("duration_s", float("nan"))
        fnd = "; ".join(_finding_text(f) for f in r["findings"]) or "none"
        print(f"| {name} | {r['data']['rate_hz'] if 'data' in r else r['rate_file_hz']:.1f} | {dur:.0f} | "
              f"{v.get('mean_kmh', float('nan')):.1f}/{v.get('p10_kmh', float('nan')):.1f}/"
              f"{v.get('p90_kmh', float('nan')):.1f} | {r['road']['class']} | {r['error_db']['before']:.2f} → "
              f"{r['error_db']['after']:.2f} | {fnd} |")


def _consistent_pairs(rows) -> tuple:
    """``(good, pairs, common)`` over ``rows`` of (estimate, 95 % interval or None): pairs of rides with
    intervals, those where each estimate lies inside the other's interval, and whether one value lies
    inside all intervals."""
    pairs = good = 0
    for i in range(len(rows)):
        for j in range(i + 1, len(rows)):
            (ei, ivi), (ej, ivj) = rows[i], rows[j]
            if ivi and ivj:
                pairs += 1
                good += ivj[0] <= ei <= ivj[1] and ivi[0] <= ej <= ivi[1]
    ivs = [iv for _, iv in rows if iv]
    return good, pairs, bool(ivs) and max(iv[0] for iv in ivs) <= min(iv[1] for iv in ivs)


def consistency(res: dict) -> dict:
    """The cross-ride summary (printed and returned)."""
    ok = {n: r for n, r in res["sessions"].items() if "findings" in r}
    n = len(ok)
    out = {"n_rides": n, "causes": {}, "frequencies": {}, "calibration": {}, "noise": {}, "coherence": {}}
    print(f"\n## Consistency over {n} rides\n")
    if not n:
        return out
    counts = {}
    for r in ok.values():
        for c in {f["cause"] for f in r["findings"]}:
            counts[c] = counts.get(c, 0) + 1
    print("Causes named (rides naming it / rides): " + ", ".join(f"{c} {k}/{n}" for c, k in
                                                                 sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))))
    out["causes"] = counts
    def tally(key):
        """``{cause: [findings whose key is True, findings]}`` over the rides."""
        out_ = {}
        for r in ok.values():
            for f in r["findings"]:
                m = out_.setdefault(f["cause"], [0, 0])
                m[0] += f.get(key) is True
                m[1] += 1
        return out_

    met = tally("gain_criterion_met")
    print("Findings meeting the gain criterion (issue #8 item 5; accepted by the information criterion and the "
          "held-out half regardless): " + ", ".join(f"{c} {k}/{n_}" for c, (k, n_) in sorted(met.items())))
    out["gain_criterion_met"] = met
    robust = tally("split_robust")
    print("Findings confirmed at the 40 % and 60 % splits as well as at halves (split_robust; the others are "
          "marginal): " + ", ".join(f"{c} {k}/{n_}" for c, (k, n_) in sorted(robust.items()))
          + f"; all {sum(k for k, _ in robust.values())}/{sum(n_ for _, n_ in robust.values())}")
    out["split_robust"] = robust
    # Calibrations the diagnosis set apart: accepted, but their final-model interval holds the model's value.
    set_apart = {}
    for r in ok.values():
        for c in r.get("consistent", []):
            set_apart[c["cause"]] = set_apart.get(c["cause"], 0) + 1
    print("Calibrations consistent with the model (accepted, then set apart: the 95 % interval holds the model's "
          f"value; kept in the final model, not findings): {sum(set_apart.values())} in {sum(bool(r.get('consistent')) for r in ok.values())} "
          "rides (" + (", ".join(f"{c} {k}" for c, k in sorted(set_apart.items())) or "none") + ")")
    out["consistent_with_model"] = set_apart
    never = [c for c in ("rider_input", "orientation_leak", "sensor_noise", "unmodelled_mode", "periodic_excitation")
             if c not in counts]
    if never:
        print("Never named: " + ", ".join(never))
    # Frequencies of recurring causes.
    print("\nFrequencies (cause: median, spread = max |f/median − 1|, within ±5 %?):")
    for c in sorted(counts):
        fs_ = [(name, f["frequency_hz"], f) for name, r in ok.items() for f in r["findings"]
               if f["cause"] == c and f["frequency_hz"]]
        if len(fs_) < 2:
            continue
        vals = np.array([x[1] for x in fs_])
        med = float(np.median(vals))
        spread = float(np.max(np.abs(vals / med - 1)))
        inside = int(np.sum(np.abs(vals / med - 1) <= FREQ_TOL))
        line = (f"  {c}: {len(vals)} rides, median {med:.2f} Hz, range {vals.min():.2f}-{vals.max():.2f} Hz, "
                f"spread {spread:.1%}, {inside}/{len(vals)} within ±5 %")
        key = SPEED_SCALED.get(c)
        if key:
            lam = np.array([x[2]["parameters"].get(key, np.nan) for x in fs_])
            lm = float(np.nanmedian(lam))
            line += (f"; speed-scaled: {key} median {lm:.4g}, spread {float(np.nanmax(np.abs(lam / lm - 1))):.1%}, "
                     f"{int(np.sum(np.abs(lam / lm - 1) <= FREQ_TOL))}/{len(lam)} within ±5 %")
        if fs_[0][2].get("corner_interval_95_hz"):
            # A low-band term's corner with its 95 % profile interval (per channel; the finding's median).
            rows = [(x[1], next(iter(x[2]["corner_interval_95_hz"].values()))) for x in fs_]
            good, pairs, common = _consistent_pairs(rows)
            line += ("; corners [95 % interval]: " + ", ".join(f"{e:.2f} [{iv[0]:.2f}, {iv[1]:.2f}]" for e, iv in rows)
                     + f"; consistent pairs {good}/{pairs}; one value inside all intervals: {'yes' if common else 'no'}")
        if c == "periodic_excitation":
            # Speed-free: the rolling diameter the fundamental gives at the ride's mean speed,
            # D = v̄/(π f_w) (the line test's fundamental is at the mean speed, order tracking).
            dia = np.array([ok[x[0]]["speed"]["mean_kmh"] / 3.6 / (np.pi * x[1]) for x in fs_])
            dm = float(np.median(dia))
            line += (f"; speed-free: rolling diameter v_mean/(π f_w) median {dm:.4f} m, range {dia.min():.4f}-"
                     f"{dia.max():.4f} m, {int(np.sum(np.abs(dia / dm - 1) <= FREQ_TOL))}/{dia.size} within ±5 % "
                     f"(model case: {_wheel_diameter(ok[fs_[0][0]]['config']):g} m)")
        if c == "road_cutoff":
            same = sum(1 for x in fs_ if x[2].get("model_cutoff_hz") and abs(x[1] / x[2]["model_cutoff_hz"] - 1) < 1e-9)
            line += f"; reported frequency = the model's own v/λ_min in {same}/{len(fs_)}"
            # The reported frequency is the model's v/λ_min; the fitted cut-off is v/λ_min,fit.
            fit = np.array([ok[x[0]]["speed"]["mean_kmh"] / 3.6 / x[2]["parameters"]["lambda_min_m"] for x in fs_])
            top = np.array([ok[x[0]]["band_hz"][1] for x in fs_])
            line += (f"; fitted cut-off v_mean/λ_min,fit {np.min(fit):.0f}-{np.max(fit):.0f} Hz, above the band's top "
                     f"({top.min():.0f} Hz) in {int(np.sum(fit > top))}/{fit.size} rides")
        print(line)
        out["frequencies"][c] = {"median_hz": med, "spread": spread, "within": inside, "n": len(vals),
                                 "values_hz": vals.tolist()}
    out["mode_speed_trend"] = mode_speed_trend(ok)
    out["ripple"] = ripple_summary(ok)
    # Calibration parameters: estimates inside each other's intervals.
    print("\nCalibration estimates (parameter: estimate [95 % interval] per ride; pairs where each estimate lies "
          "inside the other's interval):")
    by_param = {}
    # Per calibration cause: rides whose named parameter had an equally good alternative (the
    # finding's evidence ``equivalent_parameters``): there the choice of parameter is not evidence.
    ties = {}
    for name, r in ok.items():
        for f in r["findings"]:
            if f.get("parameter"):
                ties.setdefault(f["cause"], [0, 0])
                ties[f["cause"]][0] += bool(f.get("equivalent"))
                ties[f["cause"]][1] += 1
    print("  rides whose named parameter another of the cause's parameters explains as well (quasi-likelihood "
          "ratio < χ²₁ 95 %): " + ", ".join(f"{c} {a}/{n}" for c, (a, n) in sorted(ties.items())))
    out["equally_explained"] = ties
    for name, r in ok.items():
        for f in r["findings"]:
            if f.get("parameter"):
                est = f["parameters"].get(f["parameter"])
                by_param.setdefault(f["parameter"], []).append((name, est, f.get("interval_95"), f["cause"],
                                                                 f.get("model_value"), f.get("split_robust")))
    for p, rows in sorted(by_param.items()):
        # A calibration without an interval is one the final model does not identify: its value is
        # no estimate, so it is listed as such and kept out of the median (the pairs need intervals).
        txt = ", ".join(f"{e:.4g}" + (f" [{iv[0]:.4g}, {iv[1]:.4g}]" if iv else " [unidentified]") for _, e, iv, *_ in rows)
        good, pairs, common = _consistent_pairs([(e, iv) for _, e, iv, *_ in rows])
        ivs = [iv for _, _, iv, *_ in rows if iv]
        outside = [name for name, e, iv, *_ in rows if iv and not iv[0] <= e <= iv[1]]
        model = rows[0][4]
        covers_model = sum(1 for _, _, iv, _, m, _ in rows if iv and m is not None and iv[0] <= m <= iv[1])
        ests = np.array([e for _, e, iv, *_ in rows if iv], dtype=float)
        med = float(np.median(ests)) if ests.size else None
        print(f"  {p} ({rows[0][3]}, {len(rows)} rides; model {model if model is None else f'{model:.4g}'}): {txt}; "
              + (f"median of the {ests.size} identified {med:.4g}" if ests.size else "no ride identifies it")
              + f"; intervals containing the model's value {covers_model}/{len(ivs)}; "
              f"consistent pairs {good}/{pairs}; "
              f"one value inside all intervals: {'yes' if common else 'no'}"
              + (f"; estimate outside its own interval: {', '.join(outside)}" if outside else ""))
        # The same over the split-robust findings only (the marginal ones are the data's coin flips).
        robust = [(e, iv) for _, e, iv, _, _, r in rows if r is True]
        if len(robust) < len(rows):
            g_r, p_r, c_r = _consistent_pairs(robust)
            est_r = [e for e, _ in robust]
            print(f"    split-robust only ({len(robust)} rides"
                  + (f", {min(est_r):.4g}-{max(est_r):.4g}" if est_r else "") + f"): consistent pairs {g_r}/{p_r}; "
                  f"one value inside all intervals: {'yes' if c_r else 'no'}")
        else:
            g_r, p_r = good, pairs
        out["calibration"][p] = {"rows": rows, "consistent_pairs": [good, pairs], "common_value": common,
                                 "consistent_pairs_split_robust": [g_r, p_r],
                                 "outside_own_interval": outside, "model_value": model,
                                 "intervals_containing_model": [covers_model, len(ivs)], "median": med,
                                 "unidentified": len(rows) - len(ivs)}
    # Noise floors.
    part = next(iter(ok.values()))["part"]
    dens, src = DATASHEET_NOISE.get(part, DATASHEET_NOISE[DEFAULT_PART])
    print(f"\nSensor noise: accelerometer named in the files: {part}; data sheet {src}")
    floors = [(name, c, v) for name, r in ok.items() for f in r["findings"] if f["cause"] == "sensor_noise"
              for c, v in (f.get("density_ug") or {}).items()]
    for name, c, v in floors:
        bound = ok[name].get("data", {}).get("psd_floor_bound_m_s2_rthz")
        print(f"  {name} {c}: fitted floor {v:.0f} µg/√Hz = {v * 9.80665e-6 / dens:.1f} × the data sheet"
              + (f"; the data's own lowest PSD level in the band is {bound / 9.80665e-6:.0f} µg/√Hz" if bound else ""))
    if not floors:
        print("  no ride got a sensor_noise finding")
    bounds = [r["data"]["psd_floor_bound_m_s2_rthz"] / 9.80665e-6 for r in ok.values() if "data" in r]
    if bounds:
        print(f"  lowest measured PSD level in the band (an upper bound on any white floor): median "
              f"{np.median(bounds):.0f} µg/√Hz, range {min(bounds):.0f}-{max(bounds):.0f} "
              f"({np.median(bounds) * 9.80665e-6 / dens:.1f} × the data sheet)")
    out["noise"] = {"part": part, "datasheet_ug": dens / 9.80665e-6, "floors": floors, "psd_floor_bound_ug": bounds}
    # Orientation leakage seen by the data themselves.
    print("\nLow-band coherence of the projected vertical with the other axes (longest segment, 0.5 Hz bins; "
          "H0 threshold Bonferroni 5 % over bins × axes):")
    for name, r in ok.items():
        dd = r.get("data")
        if not dd or not dd["coherence"]:
            continue
        best = max(dd["coherence"].items(), key=lambda kv: kv[1][0])
        over = [k for k, (g, _) in dd["coherence"].items() if g > dd["coherence_threshold"]]
        named = {f["cause"] for f in r["findings"]} & {"orientation_leak", "rider_input"}
        lk = dd.get("leak")
        print(f"  {name}: max γ² {best[1][0]:.2f} ({best[0]} at {best[1][1]:.1f} Hz), threshold "
              f"{dd['coherence_threshold']:.2f}, band {dd['coherence_band_hz'][0]:.0f}-{dd['coherence_band_hz'][1]:.1f} Hz;"
              f" axes above: {', '.join(over) or 'none'}; diagnosis named: {', '.join(sorted(named)) or 'neither'}"
              + (f"; gyro bound on the leak g(1-cos θ), θ {lk['theta_rms_deg']:.2f}° rms: {lk['leak_over_vertical_db_median']:.0f} dB "
                 f"(max {lk['leak_over_vertical_db_max']:.0f} dB) re the measured vertical" if lk else ""))
        out["coherence"][name] = {"max": best[1][0], "axis": best[0], "threshold": dd["coherence_threshold"],
                                  "above": over, "named": sorted(named), "leak": lk}
    co = out["coherence"]
    if co:
        g = [v["max"] for v in co.values()]
        lk = [v["leak"] for v in co.values() if v.get("leak")]
        print(f"  summary: max γ² {min(g):.2f}-{max(g):.2f}, above the H0 threshold in "
              f"{sum(1 for v in co.values() if v['above'])}/{len(co)} rides"
              + (f"; gyro leak bound re the measured vertical: median {min(x['leak_over_vertical_db_median'] for x in lk):.0f}"
                 f" to {max(x['leak_over_vertical_db_median'] for x in lk):.0f} dB, largest bin "
                 f"{max(x['leak_over_vertical_db_max'] for x in lk):.0f} dB" if lk else ""))
    # Road and error.
    cls = [r["road"]["class"] for r in ok.values()]
    eb = np.array([r["error_db"]["before"] for r in ok.values()])
    ea = np.array([r["error_db"]["after"] for r in ok.values()])
    print(f"\nRoad classes: {', '.join(f'{c} {cls.count(c)}' for c in sorted(set(cls)))}; error before median "
          f"{np.median(eb):.2f} dB (range {eb.min():.2f}-{eb.max():.2f}), after median {np.median(ea):.2f} dB "
          f"(range {ea.min():.2f}-{ea.max():.2f})")
    tilts = [t for r in ok.values() for t in r.get("data", {}).get("tilt", []) if t is not None]
    if tilts:
        moving = [t for r in ok.values() for t in r.get("data", {}).get("moving_deg", []) if t is not None]
        print(f"Mount tilt (projection on gravity): median {np.median(tilts):.1f}°, range {min(tilts):.1f}-{max(tilts):.1f}°"
              + (f"; gravity direction moves by at most {max(moving):.1f}° within a ride (per-window projection above "
                 f"5°: {sum(1 for m in moving if m > 5.0)}/{len(moving)} rides)" if moving else ""))
    secs = [r["seconds"] for r in res["sessions"].values()]
    print(f"Diagnosis wall time per ride (one process each): median {np.median(secs):.1f} s")
    return out


def ripple_summary(ok: dict) -> dict:
    """The wheelbase ripple's spacing v/p over the rides: the ``speed_mismatch`` findings' speed
    ratio x (true/logged) and the wheelbase p/x that gives the same spacing at the logged speed
    (model p: the ride's case), beside the rides that calibrate ``wheelbase_m`` itself. Printed and
    returned (medians and quartiles), or {} when neither occurs."""
    from freqscoot.config import load_config

    ratio, equiv, wb = [], [], []
    for r in ok.values():
        for f in r["findings"]:
            p = f["parameters"]
            if f["cause"] == "speed_mismatch":
                x = p["speed_kmh"] / p["logged_speed_kmh"]
                ratio.append(x)
                equiv.append(float(load_config(r["config"])["wheelbase_m"]) / x)
            elif f.get("parameter") == "wheelbase_m":
                wb.append(p["wheelbase_m"])
    if not ratio and not wb:
        return {}

    def q(a):
        return [float(v) for v in np.percentile(a, [25, 50, 75])] if a else None

    out = {"speed_mismatch_rides": len(ratio), "speed_ratio_quartiles": q(ratio),
           "equivalent_wheelbase_m_quartiles": q(equiv), "wheelbase_rides": len(wb), "wheelbase_m_quartiles": q(wb)}
    txt = []
    if ratio:
        a, m, b = out["speed_ratio_quartiles"]
        e = out["equivalent_wheelbase_m_quartiles"]
        txt.append(f"speed_mismatch in {len(ratio)} rides: v/p {100 * (m - 1):+.1f} % (quartiles {100 * (a - 1):+.1f} to "
                   f"{100 * (b - 1):+.1f} %), i.e. at the logged speed a wheelbase of {e[1]:.3f} m ({e[0]:.3f}-{e[2]:.3f})")
    if wb:
        a, m, b = out["wheelbase_m_quartiles"]
        txt.append(f"wheelbase_m calibrated in {len(wb)} rides: {m:.3f} m (quartiles {a:.3f}-{b:.3f})")
    print("\nWheelbase ripple (the spacing v/p; the ripple alone cannot tell v from p): " + "; ".join(txt))
    return out


#: Permutations of the within-day test of :func:`mode_speed_trend` (seeded; p resolves to 5e-5).
TREND_PERMUTATIONS = 20000


def mode_speed_trend(ok: dict) -> dict:
    """Does a model mode the calibrations place move with the ride's speed?

    Per mode label of the calibration findings (``frame_mismatch``, ``stiffness_mismatch``,
    ``damping_mismatch``: the mode's frequency in the calibrated model), one value per ride (the
    median over its findings on that mode) against the ride's mean speed [km/h]: Spearman's ρ
    with its p-value over the rides, and the same within recording days (session names start
    with the date; speed and frequency less their day's means, the p-value from permuting the
    frequencies within each day, a seeded Generator) — the rides of one day share the tire
    pressure and the rider's set-up, which a trend across days cannot tell from the speed.
    Printed and returned for modes found in at least 6 rides."""
    from scipy.stats import pearsonr, spearmanr

    out = {}
    by_mode = {}
    for name, r in ok.items():
        per = {}
        for f in r["findings"]:
            if f["cause"] in ("frame_mismatch", "stiffness_mismatch", "damping_mismatch") and f.get("mode") \
                    and f["frequency_hz"]:
                per.setdefault(f["mode"], []).append(f["frequency_hz"])
        for m, fr in per.items():
            by_mode.setdefault(m, []).append((name[:8], r["speed"]["mean_kmh"], float(np.median(fr))))
    lines = []
    rng = np.random.default_rng(0)
    for m, rows in sorted(by_mode.items()):
        if len(rows) < 6:
            continue
        day = np.array([x[0] for x in rows])
        v, fr = np.array([x[1] for x in rows]), np.array([x[2] for x in rows])
        if np.ptp(v) == 0:              # one speed for all rides (a sidecar's, not a trace): no trend to test
            continue
        rho, p = spearmanr(v, fr)
        slope = float(np.polyfit(v, fr, 1)[0])
        dv, dfr = v.copy(), fr.copy()
        groups = [np.nonzero(day == d)[0] for d in sorted(set(day))]
        for g in groups:
            dv[g] -= v[g].mean()
            dfr[g] -= fr[g].mean()
        r_obs = pearsonr(dv, dfr)[0]
        # Within-day permutations, all at once: per day, the frequencies in random order. The
        # day-demeaned values keep their sums of squares under permutation, so dv·perm orders
        # the permuted correlations as r does.
        perm = np.tile(dfr, (TREND_PERMUTATIONS, 1))
        for g in groups:
            perm[:, g] = dfr[g][np.argsort(rng.random((TREND_PERMUTATIONS, g.size)), axis=1)]
        stat = perm @ dv
        hits = int(np.sum(stat <= dv @ dfr)) if r_obs < 0 else int(np.sum(stat >= dv @ dfr))
        p_within = (hits + 1) / (TREND_PERMUTATIONS + 1)
        rho_w = float(spearmanr(dv, dfr)[0])
        out[m] = {"n_rides": len(rows), "days": len(groups), "spearman_rho": float(rho), "p": float(p),
                  "slope_hz_per_kmh": slope, "within_day_spearman_rho": rho_w,
                  "within_day_permutation_p": float(p_within),
                  "rides": [{"day": d, "speed_kmh": float(a), "frequency_hz": float(b)} for d, a, b in rows]}
        lines.append(f"  {m.replace('_', ' ')} mode: {len(rows)} rides on {len(groups)} days, {fr.min():.1f}-{fr.max():.1f} Hz at "
                     f"{v.min():.1f}-{v.max():.1f} km/h; Spearman ρ {rho:+.2f} (p {p:.2g}), slope {slope:+.3f} Hz per "
                     f"km/h; within days ρ {rho_w:+.2f} (permutation p {p_within:.2g}, one-sided)")
    if lines:
        print("\nModel modes placed by the calibrations against the ride's mean speed (a mode that moves with speed "
              "is not one calibration for all rides):")
        print("\n".join(lines))
    return out


def print_sensitivity(res: dict) -> None:
    if not res["sensitivity"]:
        return
    a = res["assumptions"]
    print(f"\n## Sensitivity to the assumed operating point ({a['pressure_bar']:g} bar, {a['rider_mass_kg']:g} kg)\n")
    for name, variants in res["sensitivity"].items():
        base = res["sessions"][name]
        causes0 = sorted({f["cause"] for f in base["findings"]})
        print(f"{name} at the assumption: road {base['road']['class']}, error {base['error_db']['before']:.2f} → "
              f"{base['error_db']['after']:.2f} dB, causes {', '.join(causes0)}")
        for k, v in variants.items():
            if "error" in v:
                print(f"  {k}: FAILED {v['error']}")
                continue
            causes = sorted({f["cause"] for f in v["findings"]})
            diff = sorted(set(causes) ^ set(causes0))
            print(f"  {k}: road {v['road']['class']}, error {v['error_db']['before']:.2f} → {v['error_db']['after']:.2f} dB,"
                  f" causes {', '.join(causes)}" + (f" (changed: {', '.join(diff)})" if diff else " (same causes)")
                  + "; " + "; ".join(_finding_text(f) for f in v["findings"]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="the set's data/pavement_data folder")
    ap.add_argument("--sessions", nargs="*", help="session folder names (default: all at > 150 Hz)")
    ap.add_argument("--all-rates", action="store_true", help="also the ≈ 99 Hz sessions")
    ap.add_argument("--pressure", type=float, default=2.5, help="assumed tire pressure [bar] (default 2.5)")
    ap.add_argument("--mass", type=float, default=75.0, help="assumed rider mass [kg] (default 75)")
    ap.add_argument("--sensitivity", type=int, default=2, help="rerun this many rides at 1.5/2.0 bar, 60/90 kg")
    ap.add_argument("--json", type=Path, help="write all results here")
    ap.add_argument("--joint", action="store_true",
                    help="also diagnose all rides jointly (one freqscoot diagnose of every ride; docs/diagnosis-joint.md)")
    ap.add_argument("--config", help="model case or case TOML passed to `freqscoot diagnose --config` (default: the "
                    "paper case nearest in pressure)")
    ap.add_argument("--wheel-tolerance", type=float,
                    help="passed to `freqscoot diagnose --wheel-tolerance`: the set does not say which scooter, so "
                    "its wheel size is not known (e-scooter wheels of 8-10 inch differ by 25 %%; default: the "
                    "diagnosis's 0.06)")
    ap.add_argument("--speed-tolerance", type=float, default=GNSS_SPEED_TOLERANCE,
                    help="passed to `freqscoot diagnose --speed-tolerance` with each GNSS trace (default %(default)g: "
                    "a phone's GNSS speed averaged over a ride; 0.25 searches for a speedometer's wheel-size error "
                    "as a ride without a trace would)")
    args = ap.parse_args(argv)
    if not args.data.is_dir():
        print(f"skip: {args.data} not found (the escooter_pavements data are not shipped; see the docstring)")
        return 0
    import freqscoot

    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parent)
    print(f"freqscoot {getattr(freqscoot, '__version__', '?')} (git {head.stdout.strip() or '?'}); "
          f"assumed {args.pressure:g} bar, {args.mass:g} kg, phone at handlebar")
    res = run_all(args)
    if not res:
        return 0
    print_table(res)
    res["summary"] = consistency(res)
    print_joint(res)
    print_sensitivity(res)
    if args.json:
        from freqscoot.files import write_text
        write_text(args.json, json.dumps(res, indent=1, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
