"""Noise-free `freqscoot simulate` output diagnosed against its own case: nothing to find.

The model PSD is zero above the road cut-off v/λ_min (47 Hz and 64 Hz for the paper
cases); the data there is the Hann window's side-lobe leakage and CSV round-off. The
comparison must predict the leakage (full Welch kernel), not count it as a miss, and the
diagnosis must not explain it with an extension (side-lobe bins are weighted out of the
chi-square; no sensor-noise floor below the acquisition minimum).
"""

import numpy as np
import pytest

from freqscoot.cli import _write_csv
from freqscoot.diagnosis import diagnose
from freqscoot.diagnosis.causes import noise_floor_minimum
from freqscoot.diagnosis.road_level import Context
from freqscoot.diagnosis.spectra import measured_spectra
from freqscoot.measured import read_run
from freqscoot.simulation import simulate
from freqscoot.analysis import POINTS

import tomli_w


def _noise_free_run(tmp_path, case, seed):
    """What `freqscoot simulate --duration 60 --fs 1000` writes (9 significant digits), read back."""
    res = simulate(case, 60.0, 1000.0, seed)
    csv = tmp_path / f"{case}-{seed}.csv"
    _write_csv(csv, ["time_s", *POINTS], [res.time_s] + [res.outputs[p] for p in POINTS])
    meta = dict(res.meta)
    meta["contact_loss_fraction"] = res.contact_loss_fraction
    csv.with_suffix(".toml").write_text(tomli_w.dumps(meta))
    return read_run(csv, csv.with_suffix(".toml"))


@pytest.mark.parametrize("case", ["paper-1.5bar-17kmh", "paper-2.5bar-23kmh"])
@pytest.mark.parametrize("seed", [4, 11])
def test_noise_free_simulation_no_finding(tmp_path, case, seed):
    run = _noise_free_run(tmp_path, case, seed)
    res = diagnose(run, case).to_dict()
    assert res["findings"] == [], [(f["cause"], f["frequency_hz"]) for f in res["findings"]]
    assert res["error_db"]["before"] < 1.0, res["error_db"]


def test_model_predicts_sidelobe_leakage_above_cutoff(tmp_path):
    """Above v/λ_min the model Welch spectrum is the leakage floor the data shows (within ~3 dB), not zero."""
    case = "paper-1.5bar-17kmh"
    run = _noise_free_run(tmp_path, case, 4)
    from freqscoot.diagnosis.road_level import operating_config
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz))
    st = ctx.initial_state(operating_config(case, run))
    M = ctx.evaluate(st)
    above = ctx.f > st.speed_m_s / st.lambda_min_m + 1.0
    assert above.sum() > 50
    d = 10 * np.log10(ctx.spectra.psd[:, above] / M[:, above])
    assert np.all(np.abs(d) < 4.0) and np.all(np.abs(d.mean(axis=1)) < 2.5), d.mean(axis=1)
    # The leakage bins are weighted out of the chi-square; the resolved band below keeps full weight.
    assert ctx.weight[:, above][:, 4:].max() < 0.05
    assert ctx.weight[:, ctx.f < 40].min() > 0.95


def test_noise_floor_minimum():
    S = np.array([1e-3, 1.0, 1e-20])
    assert noise_floor_minimum(S) == pytest.approx(max((0.1e-6 * 9.80665) ** 2, 1e-12))
    assert noise_floor_minimum(S * 1e-6) == pytest.approx((0.1e-6 * 9.80665) ** 2)


def test_floor_span_a_white_floor_under_a_falling_spectrum_not_a_notch_filler():
    from freqscoot.diagnosis.causes.sensor import MIN_FLOOR_SPAN_OCTAVES, floor_span_octaves
    f = np.linspace(1.0, 100.0, 199)
    falling = 1e-2 * (f / 10.0) ** -4                          # the road-driven model above the wheel hop
    floor = falling[np.searchsorted(f, 40.0)]                  # reached at 40 Hz: dominates 40-100 Hz
    assert floor_span_octaves(f, floor, falling) == pytest.approx(np.log2(100.0 / f[np.searchsorted(f, 40.0) + 1]), abs=0.02)
    assert floor_span_octaves(f, floor, falling) > MIN_FLOOR_SPAN_OCTAVES
    # A model with deep, narrow notches (contact-patch zeros) and a level that only fills them.
    notched = np.full_like(f, 1e-3)
    for z in (34.0, 58.0, 83.0):
        notched[np.abs(f - z) < 1.2] = 1e-7
    assert floor_span_octaves(f, 1e-6, notched) < MIN_FLOOR_SPAN_OCTAVES
    assert floor_span_octaves(f, 1e-9, notched) == 0.0
    # A lobed rest (side lobes every 24 Hz under a falling envelope) with a floor at its upper
    # lobes' level: no stretch reaches a third of an octave, their sum does (the floor fills
    # every notch above 50 Hz and dominates past the last lobe).
    lobed = 1e-2 * (f / 10.0) ** -4 * np.maximum(np.cos(np.pi * f / 24.0) ** 2, 1e-6)
    level = 1e-6
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (level > lobed).astype(int), [0]])))
    longest = np.max(np.log2(f[edges[1::2] - 1] / f[edges[0::2]]))
    assert longest < MIN_FLOOR_SPAN_OCTAVES < floor_span_octaves(f, level, lobed)


def test_floor_level_not_pulled_up_by_content_the_model_lacks():
    """The floor's loss (one-sided Huber): data at a floor over 60 % of the bins and 3× above it
    (a road lobe the rest of the model lacks) on the others: least squares puts the level
    between them, the floor loss near the floor (Huber's bias at 40 % contamination)."""
    from freqscoot.diagnosis.causes.sensor import floor_loss
    rng = np.random.default_rng(0)
    sigma = 0.136                                               # sd of ln Ŝ at ν = 108
    lnS = np.log(1e-5) + sigma * rng.standard_normal(200)
    lnS[:80] += np.log(3.0)
    grid = np.log(1e-5) + np.linspace(-1.0, 2.0, 301)
    r = lnS[None, :] - grid[:, None]
    robust = np.exp(grid[np.argmin(np.sum(floor_loss(r, sigma), axis=1))]) / 1e-5
    lsq = np.exp(grid[np.argmin(np.sum(r ** 2, axis=1))]) / 1e-5
    assert abs(robust - 1.0) < 0.2 and lsq > 1.4, (robust, lsq)      # 0.8 dB against 1.9 dB
    # Data below the model count in full (a floor above the data is too high).
    assert floor_loss(np.array([-1.0]), sigma)[0] == pytest.approx(1.0)
