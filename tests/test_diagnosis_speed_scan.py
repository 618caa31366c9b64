"""The speed scan keeps the road's features where the data put them in frequency, the physical
contact patches included (``speed_mismatch``; issue #8's test bench).

At 18 km/h the bench's contact patches are accepted first (``tire_enveloping``, the physical patch:
its first zero lies in the band). The speed scan then moved the patches' zeros with the scanned
speed (their filter is in n = f/v) while the data hold them still, and a 17-20 % speed error was
named in 2 of 10 runs; with the patch lengths scaled with the speed, as λ_min and the Gaussian
patch always were, in 9 of 10. With every road feature held in frequency the speed differs from a
plausible wheelbase delay only in the road's level, so where the wheelbase is itself a calibration
(its geometry a fitted stand-in) a speed inside its plausible range is not named: the scaling alone
named a false speed error on a clean 12 km/h run (seed 214).
"""

from __future__ import annotations

import numpy as np
import pytest

from freqscoot.diagnosis.causes.calibration import speed_scaled
from freqscoot.diagnosis.scoring import run_bench


def test_a_scan_member_is_the_state_the_speed_candidate_accepts():
    # The same model whichever way it is built: the scan's member at x and speed_scaled(state, x).
    import freqscoot as fs
    from freqscoot.diagnosis.road_level import Context
    from freqscoot.diagnosis.spectra import measured_spectra
    from freqscoot.identification import synthetic

    case = "design-suspension-isolation"                       # short_wavelength = "enveloping"
    run = synthetic.reference_run(case, {}, 0, 8.0, 1000.0)
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=(1.0, 100.0), resolution_hz=0.5))
    state = ctx.initial_state(fs.load_config(case).replace(enveloping_scale=1.2))
    x = 0.85
    scanned = ctx.unit_batch(state, speed_scale=np.array([x]))[0]
    accepted = speed_scaled(ctx, state, x)
    assert float(accepted.config["enveloping_scale"]) == pytest.approx(1.2 * x)
    assert float(accepted.config["speed_kmh"]) == pytest.approx(x * float(state.config["speed_kmh"]))
    assert scanned == pytest.approx(ctx.unit_batch(accepted)[0], rel=1e-9, abs=1e-30)


def test_speed_error_found_at_18_kmh_on_the_bench():
    rows = [run_bench(s, ("speed_mismatch",), intervals=False, speed_kmh=18.0)[0]["named"][0] for s in range(10)]
    hits = [r["hit"] for r in rows]
    assert sum(hits) >= 9, hits
    errs = [r["frequency_error"] for r in rows if r["hit"]]
    assert max(errs) < 0.05, errs                          # the ripple at the true speed v_true/p


def _speed_candidate(truth, wheelbase_m=None):
    """The speed candidate on an own-model run (paper case, 60 s at 1 kHz), the model's wheelbase
    set to ``wheelbase_m`` as a calibration would (the given model keeps 0.8 m)."""
    from freqscoot.diagnosis.acceptance import speed_ratios
    from freqscoot.diagnosis.causes.calibration import fit_speed_mismatch
    from freqscoot.diagnosis.road_level import Context, operating_config
    from freqscoot.diagnosis.spectra import BAND_HZ, RESOLUTION_HZ, measured_spectra
    from freqscoot.identification.synthetic import reference_run

    case = "paper-2.5bar-23kmh"
    run = reference_run(case, truth, 0, 60.0, 1000.0)
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=BAND_HZ, resolution_hz=RESOLUTION_HZ),
                  {}, run, speed_ratios(run))
    state = ctx.initial_state(operating_config(case, run))
    if wheelbase_m is not None:
        state = state.with_(config=state.config.replace(wheelbase_m=wheelbase_m))
    return fit_speed_mismatch(ctx, ctx.fit_level(state))


def test_no_speed_error_against_a_calibrated_wheelbase_inside_its_range():
    # The same data, 6 % slower than logged: against the model's own 0.8 m the speed is named (the
    # wheelbase 0.851 m that would explain the ripple moves the frame's modes, the speed does not);
    # once the wheelbase is a calibration (0.79 m), the geometry is a fitted stand-in and the
    # equivalent 0.84 m lies inside the given model's plausible 0.744-0.856 m: no speed error.
    truth = {"speed_kmh": 23.0 * 0.94}
    named = _speed_candidate(truth)
    assert named is not None and named.evidence["speed_ratio"] == pytest.approx(0.94, abs=0.01)
    assert _speed_candidate(truth, wheelbase_m=0.79) is None


def test_clean_bench_run_at_12_kmh_gets_no_speed_error():
    # The run that made the scaling a false alarm (seed 214: wheelbase calibrated to 0.758 m, then a
    # speed ratio 0.945 beat 0.802 m of geometry by a quasi-likelihood ratio of 96 against 15.8).
    g, res, _ = run_bench(214, (), intervals=False, speed_kmh=12.0)
    assert "speed_mismatch" not in [f["cause"] for f in res["findings"]], g["narrow_findings"]


def test_the_rides_shared_speed_is_not_named_against_a_calibrated_wheelbase():
    # The joint diagnosis's shared speed follows the single-run rule: two own-model rides 6 % slower
    # than logged (seeds 0 and 1) share a speed ratio of 0.94 against the model's own wheelbase;
    # with the wheelbase a calibration (0.79 m) the equivalent 0.84 m lies inside the given model's
    # plausible range, and no shared speed error is fitted.
    from freqscoot.diagnosis.acceptance import speed_ratios
    from freqscoot.diagnosis.joint import _shared_speed
    from freqscoot.diagnosis.road_level import Context, operating_config
    from freqscoot.diagnosis.spectra import BAND_HZ, RESOLUTION_HZ, measured_spectra
    from freqscoot.identification.synthetic import reference_run

    case, ctxs, states = "paper-2.5bar-23kmh", [], []
    for seed in (0, 1):
        run = reference_run(case, {"speed_kmh": 23.0 * 0.94}, seed, 60.0, 1000.0)
        ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=BAND_HZ, resolution_hz=RESOLUTION_HZ),
                      {}, run, speed_ratios(run))
        ctxs.append(ctx)
        states.append(ctx.fit_level(ctx.initial_state(operating_config(case, run))))
    shared = _shared_speed(ctxs, states, [])
    assert shared is not None and shared[1]["speed_ratio"] == pytest.approx(0.94, abs=0.01)
    calibrated = [c.fit_level(s.with_(config=s.config.replace(wheelbase_m=0.79))) for c, s in zip(ctxs, states)]
    assert _shared_speed(ctxs, calibrated, []) is None
