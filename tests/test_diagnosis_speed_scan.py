"""The speed scan keeps the road's features where the data put them in frequency, the physical
contact patches included (``speed_mismatch``; issue #8's test bench).

At 18 km/h the bench's contact patches are accepted first (``tire_enveloping``, the physical patch:
its first zero lies in the band). The speed scan then moved the patches' zeros with the scanned
speed (their filter is in n = f/v) while the data hold them still, and a 17-20 % speed error was
named in 2 of 10 runs; with the patch lengths scaled with the speed, as λ_min and the Gaussian
patch always were, in 9 of 10.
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
