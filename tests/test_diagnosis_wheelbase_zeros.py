"""The model's wheelbase zeros and the added-mode test (issue #8 item 2: a mode is named only where
it is there).

Where the front and rear road inputs nearly cancel at a channel (the deck near the pitch node, the
handlebar at 40-55 Hz), the model's level is set by their relative phase, which a scooter that is
not the model has otherwise: a zero of the model misplaced leaves a narrow peak in the residual.
:func:`freqscoot.diagnosis.expected.wheelbase_mixture` is the delayed sum averaged over a front-rear
phase uncertainty; the peak test leaves out the bins where that uncertainty moves the model by more
than 3 dB (:func:`freqscoot.diagnosis.causes.modes.phase_sensitive_bins`).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import freqscoot as fs
from freqscoot.diagnosis.causes import modes
from freqscoot.diagnosis.expected import wheelbase_mixture

_complex = hnp.arrays(np.complex128, 5, elements=st.complex_numbers(max_magnitude=1e3, allow_nan=False,
                                                                       allow_infinity=False))


@given(_complex, _complex, st.floats(0.05, 1.0))
def test_mixture_is_the_average_over_a_gaussian_phase(F, R, rho):
    # E|F + R·e^{-jφ}|², φ ~ N(0, σ²), ρ = e^{-σ²/2}: Gauss-Hermite quadrature (probabilists'),
    # exact to rounding for this smooth periodic integrand.
    sigma = np.sqrt(-2.0 * np.log(rho))
    x, w = np.polynomial.hermite_e.hermegauss(60)
    w = w / w.sum()
    expected = np.sum(w[:, None] * np.abs(F[None] + R[None] * np.exp(-1j * sigma * x[:, None])) ** 2, axis=0)
    got = wheelbase_mixture(np.abs(F + R) ** 2, np.abs(F - R) ** 2, rho)
    scale = np.abs(F) ** 2 + np.abs(R) ** 2
    assert np.all(np.abs(got - expected) <= 1e-9 * (scale + 1e-300))


def test_a_perfect_zero_is_filled_to_one_minus_rho_of_the_incoherent_sum():
    F = np.array([1.0 + 2.0j, 3.0 - 1.0j])
    got = wheelbase_mixture(np.abs(F - F) ** 2, np.abs(F + F) ** 2, 0.9)
    assert got == pytest.approx(0.1 * 2 * np.abs(F) ** 2, rel=1e-12)
    coherent = np.abs(F) ** 2
    assert wheelbase_mixture(coherent, np.zeros(2), 1.0) is coherent      # ρ = 1: the exact delay, untouched


@pytest.mark.parametrize("case", ["paper-2.5bar-23kmh", "design-suspension-isolation"])
def test_context_transfer_with_coherence_is_the_mixture_of_the_complex_responses(case):
    # Context.transfer_speeds(…, coherence) against road_response's complex front and rear parts,
    # with the contact patches' gains under "enveloping" (design-suspension-isolation).
    from freqscoot.diagnosis.road_level import Context
    from freqscoot.diagnosis.spectra import measured_spectra
    from freqscoot.enveloping import wheel_gains
    from freqscoot.model.assembly import OUTPUTS, assemble, static_state
    from freqscoot.model.response import road_response
    from freqscoot.identification import synthetic

    cfg = fs.load_config(case)
    run = synthetic.reference_run(case, {}, 0, 8.0, 1000.0)
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=(1.0, 100.0), resolution_hz=0.5))
    v = float(cfg["speed_kmh"]) / 3.6
    T = ctx.transfer_speeds(cfg, {}, np.array([[v]]), 0.9)[0, 0]
    flat = cfg.flat()
    model = assemble(flat)
    f = ctx.f_fine
    g = wheel_gains(flat, static_state(flat), f, np.array(v)) or (np.ones(f.size), np.ones(f.size))
    idx = [OUTPUTS.index(c) for c in ctx.channels]
    tau = float(flat["wheelbase_m"]) / v
    front = road_response(model, f, tau, idx, gains=(g[0], np.zeros(f.size)))
    rear = road_response(model, f, tau, idx, gains=(np.zeros(f.size), g[1]))
    expected = (0.9 * np.abs(front + rear) ** 2 + 0.1 * (np.abs(front) ** 2 + np.abs(rear) ** 2)).T
    assert T == pytest.approx(expected, rel=1e-9, abs=1e-12 * float(np.max(expected)))
    assert np.array_equal(ctx.transfer_speeds(cfg, {}, np.array([[v]]))[0, 0], ctx.transfer(cfg))


def test_a_mode_on_a_shallow_zero_of_the_model_is_kept():
    # Own-model ride at 15 km/h with a 66 Hz handlebar mode: the model's handlebar has a zero at
    # 65.4 Hz, which the phase uncertainty moves by 1-2.3 dB, less than the 3 dB: the mode is named.
    from freqscoot.diagnosis.diagnose import diagnose
    from freqscoot.diagnosis.generator import one_scooter_rides

    ride = one_scooter_rides(11, (15.0,), ("A",), mode_hz=66.0)[0]
    d = diagnose(ride.run, ride.config, intervals=False)
    ctx, st = d.context, d.state_after          # the road rolled off past 41.7 Hz, as the mode was tested
    i, near = ctx.channels.index("handlebar"), np.abs(ctx.f - 65.4) <= 1.0
    change = np.abs(10 * np.log10(ctx.broadband_unit(st.with_(wheelbase_coherence=modes.WHEELBASE_COHERENCE))
                                  / ctx.broadband_unit(st)))[i, near]
    assert 0.5 < change.max() < modes.PHASE_SENSITIVE_DB
    found = [f for f in d.to_dict()["findings"] if f["cause"] == "unmodelled_mode"]
    assert len(found) == 1 and abs(found[0]["frequency_hz"] / 66.0 - 1) < 0.05 and "handlebar" in found[0]["channels"]


#: Clean test-bench runs (no named effect) at 18 km/h, a speed the bench tables do not use.
SEEDS_18 = range(200, 220)


@pytest.fixture(scope="module")
def clean_18():
    from freqscoot.diagnosis.scoring import run_bench

    return [run_bench(s, (), intervals=False, speed_kmh=18.0)[0]["narrow_findings"] for s in SEEDS_18]


def test_clean_runs_at_18_kmh_at_most_one_with_a_narrow_finding(clean_18):
    # The criterion under another riding condition. Before the rule: unmodelled_mode on the
    # deck at 16.3-16.9 Hz in 3 of 20 (seeds 208, 210, 219), at the model's −16 dB deck zero of 16.1 Hz
    # (the bench's own zero at 14.2 Hz, its front wheel-hop at 17.8 Hz against the model's 21 Hz).
    assert sum(bool(r) for r in clean_18) <= 1, clean_18
