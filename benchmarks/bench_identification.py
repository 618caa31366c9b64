"""Benchmark of the identification (issue #8, item 4): fit time and interval coverage.

    python benchmarks/bench_identification.py [--repeats 3] [--coverage N] [--duration S] [--bench N]

1. Fit time of ``identify`` (estimates, profile intervals, identifiability) on a 120 s,
   four-channel, 2 kHz reference run, for 2, 3 and 4 free parameters, on one core (BLAS
   threads pinned to 1): best of ``--repeats``, with the model evaluations and batched calls.
2. ``--coverage N``: over N seeds of reference runs (``--duration`` s, 2 kHz) of the
   2.5 bar case with front tire damping 80 instead of 100 N·s/m, speed 21 instead of
   23 km/h and rider mass 70 instead of 80 kg (the sidecar says the case's values), the
   share of seeds whose 95 % interval holds the truth, per parameter, on a Gaussian road
   and on the reference's own deterministic-amplitude road; also the median residual
   correlation length c_e before its floor at c.
3. ``--bench N [--first-seed K] [--nuisance wheelbase_m] [--discrepancy]``: the same on N
   test-bench runs (:mod:`freqscoot.testbench`, a structurally different scooter, no named
   effect, ``--bench-duration`` s at ``--bench-fs``) for the parameters both models share
   (front and rear tire damping, rider mass, speed), with the nuisance parameters profiled
   out; also how many seeds were identifiable and the median interval widths.
4. ``--diagnosed MODE`` (with ``--bench`` or ``--coverage``): identify against the model
   ``freqscoot.diagnosis.diagnose`` ends with on the same run (:func:`diagnosed_model`):
   ``road`` its accepted road and sensor extensions (road exponent, λ_min, roll-off,
   long-wave break, Gaussian contact patch, added modes as the ``multiplier``; lines, floors,
   low-frequency terms as the ``additive``), ``config`` its calibrated configuration as the
   starting model, ``both`` the two, ``both-profiled`` the two with the calibrated
   parameters also profiled out as nuisance (diagnosis ranges); the free parameters stay free.
Printed as Markdown.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from freqscoot.identification import identify, run_spectra, synthetic  # noqa: E402
from freqscoot.identification.intervals import MAX_LAG_BINS  # noqa: E402

CASE = "paper-2.5bar-23kmh"
TRUTH = {"tires.damping_front_Ns_m": 80.0, "speed_kmh": 21.0, "rider_mass_kg": 70.0}
FREE_SETS = {2: ["tires.damping_front_Ns_m", "speed_kmh"],
             3: ["tires.damping_front_Ns_m", "speed_kmh", "rider_mass_kg"],
             4: ["tires.damping_front_Ns_m", "tires.damping_rear_Ns_m", "speed_kmh", "rider_mass_kg"]}


#: ``--diagnosed`` modes: (road and sensor extensions, calibrated configuration, calibrations profiled).
DIAGNOSED = {"road": (True, False, False), "config": (False, True, False), "both": (True, True, False),
             "both-profiled": (True, True, True)}
#: Configuration paths a diagnosis calibration may move (causes/calibration.py's PARAMETERS, speed aside).
_CALIBRATED = ("tires.", "rider.", "frame.", "hand_arm.", "wheelbase_m")
#: Configuration keys of the physical contact patch (the diagnosis's ``contact_patch`` extension).
_PATCH = ("short_wavelength", "enveloping_scale", "enveloping_length_m", "enveloping_pressure")


def diagnosed_model(run, config, mode, free, nuisance):
    """``(data, config, multiplier, additive, nuisance)`` for ``identify_spectra``: the run's
    spectra and the final model of ``diagnose(run, config)`` as ``mode`` (:data:`DIAGNOSED`) takes it.

    The road shape goes in as the configuration's ``road_waviness`` [-] and ``lambda_min_m``
    [m] (a finite roll-off: λ_min put beyond the band, the roll-off in the multiplier) and the
    multiplier [-] at the diagnosed speed (held there when the speed is free: identify_spectra's
    ``multiplier``); the physical contact patch (``short_wavelength = "enveloping"``, slow runs)
    as the configuration's patch keys; lines, floors and low-frequency terms as the additive
    [(m/s²)²/Hz] on the same Welch bins.
    """
    from freqscoot.diagnosis import diagnose
    from freqscoot.diagnosis.expected import envelope_factor, longwave_factor, mode_factor, rolloff_factor
    from freqscoot.diagnosis.road_level import operating_config

    road_ext, calibrated, profiled = DIAGNOSED[mode]
    d = diagnose(run, config)
    st, ctx = d.state_after, d.context
    cfg0 = operating_config(config, run)
    data = run_spectra(run)
    if not np.array_equal(data.frequency_hz, ctx.f):
        raise SystemExit("the diagnosis's Welch bins differ from the identification's")
    cfg = st.config if calibrated else cfg0
    nuis = list(nuisance)
    if profiled:
        nuis += [k for k, v in cfg.flat().items() if k.startswith(_CALIBRATED) and k not in free and k not in nuis
                 and cfg0.flat().get(k) != v]
    if not road_ext:
        return data, cfg.replace(road_waviness=cfg0["road_waviness"], lambda_min_m=cfg0["lambda_min_m"]), None, None, nuis
    v, chans = st.speed_m_s, list(ctx.channels)
    hard = not np.isfinite(st.cutoff_slope)

    def multiplier(f):
        f = np.asarray(f, dtype=float)
        n = f / v
        m = np.ones_like(f)
        if not hard:
            m = m * rolloff_factor(n, st.lambda_min_m, st.cutoff_slope)
        if st.has_longwave_break:
            m = m * longwave_factor(n, st.longwave_break_n, st.longwave_slope)
        if st.envelope_m > 0:
            m = m * envelope_factor(n, st.envelope_m)
        M = np.repeat(m[None, :], len(chans), axis=0)
        for md in st.modes:
            p = np.array([md.participation.get(c, 0.0) for c in chans])[:, None]
            M = M * mode_factor(f[None, :], md.frequency_hz, md.damping_ratio, p)
        return M

    A = ctx.additive(st)
    lam = st.lambda_min_m if hard else min(st.lambda_min_m, v / (2.0 * float(ctx.f[-1])))
    patch = {k: v for k, v in st.config.flat().items() if k in _PATCH and cfg0.flat().get(k) != v}
    cfg = cfg.replace(road_waviness=float(st.waviness), lambda_min_m=float(lam), **patch)
    return data, cfg, multiplier, (A if np.any(A) else None), nuis


def identify_as(run, config, free, nuisance=(), diagnosed=None, discrepancy=False):
    """``identify``, or with ``diagnosed`` (a :data:`DIAGNOSED` mode) against the diagnosis's final model."""
    if diagnosed is None:
        return identify(run, config, free, nuisance=nuisance, discrepancy=discrepancy)
    from freqscoot.diagnosis.road_level import speed_ratios
    from freqscoot.identification.identify import identify_spectra

    data, cfg, mult, A, nuis = diagnosed_model(run, config, diagnosed, free, nuisance)
    return identify_spectra(data, cfg, free, nuisance=nuis, additive=A, multiplier=mult, discrepancy=discrepancy,
                            speed_bins=speed_ratios(run))


def raw_correlation_length(res, run):
    """c_e without its floor at c (to show how a right model's residuals correlate)."""
    from freqscoot.identification.likelihood import SpectralModel

    data = run_spectra(run).below(res.band_hz[1] + 1e-9)
    m = SpectralModel(data, res.config, [])
    B, _ = m.unit_psd(np.zeros((1, 0)))
    S = res.gd_n0 * B[0]
    r = np.sqrt(data.weight) * (data.psd / S - 1.0)
    r = r - r.mean(axis=1, keepdims=True)
    L = min(MAX_LAG_BINS, r.shape[1] // 4)
    rho = np.array([np.sum(r[:, k:] * r[:, :-k]) for k in range(1, L + 1)]) / np.sum(r * r)
    return 1.0 + 2.0 * np.sum((1.0 - np.arange(1, L + 1) / (L + 1)) * rho)


def timing(repeats):
    run = synthetic.reference_run(CASE, TRUTH, 1, 120.0, 2000.0)
    print("| free parameters | fit time, best of %d [s] | CPU time, best [s] | model evaluations | batched calls | "
          "error before → after [dB] |\n|---|---|---|---|---|---|" % repeats)
    for n, free in FREE_SETS.items():
        best, cpu = np.inf, np.inf
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            res = identify(run, CASE, free)
            best, cpu = min(best, time.perf_counter() - t), min(cpu, time.process_time() - c)
        print(f"| {n}: {', '.join(free)} | {best:.2f} | {cpu:.2f} | {res.evaluations} | {res.batched_calls} | "
              f"{res.error_db_before:.2f} → {res.error_db_after:.2f} |")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"\n(120 s, 4 channels, 2 kHz reference run, Gaussian road; the time includes the Welch spectra; "
          f"1-min load average {load:.1f} on {os.cpu_count()} cores: on a loaded machine wall time exceeds CPU time)\n")


def coverage(n, duration, diagnosed=None):
    print(f"| road | seeds | {' | '.join(TRUTH)} | median c_e (raw) | time per seed [s] |\n"
          f"|---|---|{'---|' * len(TRUTH)}---|---|")
    for gaussian in (True, False):
        inside = {k: 0 for k in TRUTH}
        ce = []
        t = time.perf_counter()
        for seed in range(n):
            run = synthetic.reference_run(CASE, TRUTH, seed, duration, 2000.0, gaussian=gaussian)
            res = identify_as(run, CASE, list(TRUTH), diagnosed=diagnosed)
            for k, v in TRUTH.items():
                p = res.parameters[k]
                inside[k] += bool(p.identifiable and p.interval_95[0] <= v <= p.interval_95[1])
            # (raw_correlation_length rebuilds the plain model: not the diagnosed one's residual)
            ce.append(np.nan if diagnosed else raw_correlation_length(res, run))
        dt = (time.perf_counter() - t) / n
        cells = " | ".join(f"{100 * inside[k] / n:.1f} %" for k in TRUTH)
        print(f"| {'Gaussian (Rayleigh amplitudes)' if gaussian else 'reference (fixed amplitudes)'} | {n} | {cells} | "
              f"{'–' if diagnosed else f'{np.median(ce):.2f}'} | {dt:.2f} |")
    print(f"\n({duration:g} s records at 2 kHz; c = 1.94 for a right model; against the diagnosed model: "
          f"{diagnosed or 'no'})\n")


def bench_truth(b) -> dict:
    """The bench's values of the parameters both models share (``Truth.calibration``, operating point)."""
    truth = {c.parameter: c.bench_value for c in b.truth.calibration}
    truth["rider_mass_kg"] = b.truth.operating["rider_mass_kg"]
    truth["speed_kmh"] = b.truth.operating["true_speed_kmh"]
    return truth


def bench(seeds, nuisance, discrepancy, duration, fs, diagnosed=None):
    from freqscoot.testbench import bench_run

    keys = FREE_SETS[4]
    inside = {k: 0 for k in keys}
    ident = {k: 0 for k in keys}
    widths = {k: [] for k in keys}
    rows = []
    for seed in seeds:
        b = bench_run(seed, (), duration_s=duration, fs=fs)
        truth = bench_truth(b)
        t = time.perf_counter()
        res = identify_as(b.run, b.config, keys, nuisance, diagnosed, discrepancy)
        dt = time.perf_counter() - t
        cells = []
        for k in keys:
            p = res.parameters[k]
            ok = bool(p.identifiable and p.interval_95[0] <= truth[k] <= p.interval_95[1])
            inside[k] += ok
            ident[k] += p.identifiable
            if p.identifiable:
                widths[k].append(p.interval_95[1] - p.interval_95[0])
            cells.append(f"{truth[k]:.4g} {'in' if ok else 'NOT in'} [{p.interval_95[0]:.4g}, {p.interval_95[1]:.4g}]"
                         if p.identifiable else f"{truth[k]:.4g}: unidentifiable")
        rows.append(f"| {seed} | {' | '.join(cells)} | {res.error_db_before:.2f} → {res.error_db_after:.2f} | "
                    f"{res.residual_correlation_bins:.1f} | {dt:.1f} |")
    n = len(seeds)
    print(f"| seed | {' | '.join(keys)} | error [dB] | c_e [bins] | fit [s] |\n|---|{'---|' * len(keys)}---|---|---|")
    print("\n".join(rows))
    print(f"| **truth inside** | {' | '.join(f'{inside[k]}/{n}' for k in keys)} | | | |")
    print(f"| identifiable | {' | '.join(f'{ident[k]}/{n}' for k in keys)} | | | |")
    print(f"| median width | {' | '.join(f'{np.median(widths[k]):.4g}' if widths[k] else '–' for k in keys)} | | | |\n")
    print(f"(test-bench runs, {duration:g} s at {fs:g} Hz, no named effect; truth: the bench's own values; "
          f"nuisance: {', '.join(nuisance) or 'none'}; discrepancy term: {'on' if discrepancy else 'off'}; "
          f"against the diagnosed model: {diagnosed or 'no'}; the fit time includes the diagnosis)\n")


def varying(seeds) -> None:
    """A ride at piecewise 14/22/18/26/16 km/h with its GPS trace (tests/ride_fixtures.py), both tire
    dampings free (truth: the case's 100 N·s/m): modelled at the mean speed and as the mixture over
    the trace's speed bins (docs/identification.md, "Speed trace")."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    import ride_fixtures as rf

    from freqscoot.config import load_config
    from freqscoot.diagnosis.road_level import speed_ratios
    from freqscoot.identification.identify import identify_spectra, run_spectra
    from freqscoot.measured import read_run

    free = ["tires.damping_front_Ns_m=20:500", "tires.damping_rear_Ns_m=20:500"]
    print("| seed | model | front damping [N·s/m] | rear damping [N·s/m] | error before → after [dB] |\n|---|---|---|---|---|")
    for seed in seeds:
        with tempfile.TemporaryDirectory() as d:
            d = Path(d)
            path, trace, _ = rf.varying_speed_ride(d, seed=seed)
            run = read_run(path, d / "varying.toml", speed=trace)
        data = run_spectra(run, band=(1.0, 70.0))
        cfg = load_config(rf.CASE).replace(speed_kmh=float(run.speed_kmh))
        for label, bins in (("mean speed", None), ("speed mixture", speed_ratios(run))):
            r = identify_spectra(data, cfg, free, speed_bins=bins)
            cells = []
            for p in r.parameters.values():
                if not p.identifiable:
                    cells.append("unidentifiable")
                else:
                    lo, hi = p.interval_95
                    cells.append(f"{p.estimate:.1f} [{lo:.1f}, {hi:.1f}]" + (" ✓" if lo <= 100.0 <= hi else ""))
            e = r.to_dict()["error_db"]
            print(f"| {seed} | {label} | {' | '.join(cells)} | {e['before']:.2f} → {e['after']:.2f} |")
    print("\n(✓: the truth, 100 N·s/m, inside the 95 % interval)\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--coverage", type=int, default=0, metavar="N")
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--bench", type=int, default=0, metavar="N")
    ap.add_argument("--first-seed", type=int, default=0, help="first test-bench seed (with --bench)")
    ap.add_argument("--bench-duration", type=float, default=120.0, metavar="S")
    ap.add_argument("--bench-fs", type=float, default=2000.0, metavar="HZ")
    ap.add_argument("--nuisance", default="", help="comma-separated nuisance parameters for --bench "
                    "(e.g. wheelbase_m, or structural)")
    ap.add_argument("--discrepancy", action="store_true", help="the model-discrepancy term in the intervals (--bench)")
    ap.add_argument("--diagnosed", choices=sorted(DIAGNOSED), default=None,
                    help="identify against the model the diagnosis ends with on the run (--bench, --coverage)")
    ap.add_argument("--skip-timing", action="store_true")
    ap.add_argument("--varying", type=int, default=0, metavar="N",
                    help="N fixture rides at varying speed: mean-speed model against the speed mixture")
    args = ap.parse_args()
    if not args.skip_timing:
        timing(args.repeats)
    if args.coverage:
        coverage(args.coverage, args.duration, args.diagnosed)
    if args.varying:
        varying(range(5, 5 + args.varying))
    if args.bench:
        bench(range(args.first_seed, args.first_seed + args.bench), [s for s in args.nuisance.split(",") if s],
              args.discrepancy, args.bench_duration, args.bench_fs, args.diagnosed)


if __name__ == "__main__":
    main()
