"""Tire enveloping (freqscoot.enveloping): closed forms, time-domain patch average, no
dependence on the numerical road cut-off below the contact length."""

import numpy as np
import pytest

import freqscoot as fs
from freqscoot.analysis import POINTS
from freqscoot.enveloping import contact_length, patch_gain, pressure_weights, wheel_lengths
from freqscoot.linearity import psd_deviation_db
from freqscoot.metrics import METRICS, evaluate
from freqscoot.simulation import simulate
from freqscoot.spectra.welch import welch_psd
from test_timedomain import expected_welch

CASE = "paper-2.5bar-23kmh"
SPEEDS = np.array([10.0, 15.0, 17.0, 20.0, 23.0, 25.0])


def envelope(**kw):
    return fs.load_config(CASE).replace(**{"short_wavelength": "enveloping", "lambda_min_m": 0.02, **kw})


@pytest.mark.parametrize("pressure", ["uniform", "parabolic"])
def test_patch_gain_is_the_pressure_weighted_average_of_a_harmonic(pressure):
    # ∫ p(s) cos(2π n s) ds / ∫ p(s) ds over the patch, by dense trapezoidal quadrature.
    s = np.linspace(-0.5, 0.5, 20001)
    w = pressure_weights(s, pressure)
    for nl in (0.0, 0.003, 0.3, 0.99, 1.0, 1.43, 2.5, 6.0):
        quad = np.trapezoid(w * np.cos(2 * np.pi * nl * s), s) / np.trapezoid(w, s)
        assert patch_gain(nl, 1.0, pressure) == pytest.approx(quad, abs=1e-7), nl


def test_uniform_patch_is_the_sinc_squared_filter_on_the_road_psd():
    cfg = envelope(enveloping_pressure="uniform")
    f = np.linspace(1.0, 300.0, 600)
    r = fs.psd(cfg, f, outputs=POINTS)
    plain = fs.psd(cfg.replace(short_wavelength="cutoff"), f, outputs=POINTS)
    st = fs.linear_model(cfg).static
    L = contact_length(0.108, st.deflection_front_m)
    v = 23 / 3.6
    assert np.allclose(r.road_psd, plain.road_psd * np.sinc(f * L / v) ** 2, rtol=1e-12, atol=0)
    # The first zero of the front filter at f = v/L.
    assert r.road_psd[np.argmin(np.abs(f - v / L))] < 1e-3 * plain.road_psd[np.argmin(np.abs(f - v / L))]


def test_zero_length_patch_is_the_point_contact():
    f = np.linspace(1.0, 150.0, 300)
    a = fs.psd(envelope(enveloping_length_m=0.0), f, outputs=POINTS)
    b = fs.psd(envelope(short_wavelength="cutoff"), f, outputs=POINTS)
    for p in POINTS:
        assert np.allclose(a[p], b[p], rtol=1e-12, atol=0)


def test_contact_length_of_the_paper_tire():
    # 8.5-inch tire at its static deflection: the issue's 50-80 mm; chord of the circle.
    cfg = envelope()
    Lf, Lr = wheel_lengths(cfg, fs.linear_model(cfg).static)
    assert 0.05 < float(Lf) < float(Lr) < 0.085
    assert contact_length(0.1, 0.1) == pytest.approx(0.2)          # deflected to the hub: the diameter


@pytest.mark.parametrize("pressure", ["uniform", "parabolic"])
def test_time_domain_patch_average_agrees_with_direct_psd(pressure):
    """Profile averaged over each patch in the time domain vs the closed-form filter."""
    rate = 1000.0
    cfg = envelope(enveloping_pressure=pressure)
    run = simulate(cfg, 60.0, rate, seed=11)
    X = np.stack([run.outputs[p] for p in POINTS])
    w = welch_psd(X, rate, resolution_hz=0.5)
    sel = (w.frequency_hz >= 1.0) & (w.frequency_hz <= 200.0)
    exp = expected_welch(cfg, w.nperseg, rate, w.frequency_hz[sel])
    plain = expected_welch(cfg.replace(short_wavelength="cutoff"), w.nperseg, rate, w.frequency_hz[sel])
    for i, p in enumerate(POINTS):
        # Same statistics as test_timedomain: std of 10log10(Ŝ/S) ≈ 0.6 dB at ≈ 57 segments,
        # mean |·| ≈ 0.5 dB; ≈ 200 independent bins → 3σ binomial bound on 95 % coverage ≈ 0.90.
        dev = psd_deviation_db(w.frequency_hz[sel], w.psd[i][sel], exp[p])
        inside = np.mean((exp[p] >= w.lower[i][sel]) & (exp[p] <= w.upper[i][sel]))
        assert dev < 1.0, (p, dev)
        assert inside > 0.90, (p, inside)
        # ... and the filter is visible: above 60 Hz (past the first zeros, v/L ≈ 80-95 Hz for
        # the uniform patch) the unfiltered model is far off.
        hi = w.frequency_hz[sel] >= 60.0
        assert psd_deviation_db(w.frequency_hz[sel][hi], w.psd[i][sel][hi], plain[p][hi]) > 3.0, p


def _change(a, b):
    return np.abs(b / a - 1.0)


def test_enveloping_metrics_do_not_depend_on_the_cutoff_below_the_contact_length():
    """λ_min 0.05 → 0.02 m (both below the 68-80 mm patches), 10-25 km/h."""
    names = [k for k in METRICS if not k.startswith("mode.") and "probability" not in k]
    env = {lm: evaluate(envelope(lambda_min_m=lm), {"speed_kmh": SPEEDS}) for lm in (0.05, 0.02)}
    cut = {lm: evaluate(envelope(short_wavelength="cutoff", lambda_min_m=lm), {"speed_kmh": SPEEDS})
           for lm in (0.05, 0.02)}
    sensitive = 0
    for k in names:
        assert np.all(_change(env[0.05][k], env[0.02][k]) < 0.03), (k, _change(env[0.05][k], env[0.02][k]))
        sensitive += int(np.any(_change(cut[0.05][k], cut[0.02][k]) >= 0.10))
    # The plain cut-off moves the unweighted deck and rear-hub RMS by ≥ 10 % at 10 km/h.
    assert sensitive >= 2


def test_metrics_report_their_operating_point_and_sensitivity():
    import json
    import subprocess
    import sys

    from freqscoot.metrics import metrics_json, sensitivity

    doc = metrics_json("design-suspension-isolation")
    op = doc["operating_point"]
    assert op["short_wavelength"] == "enveloping" and op["lambda_min_m"] == 0.02 and op["road_class"] == "A"
    assert 0.05 < op["contact_length_front_m"] < 0.09 and op["speed_kmh"] == 23.0
    assert metrics_json(CASE)["operating_point"] == {"speed_kmh": 23.0, "road_class": "A",
                                                     "short_wavelength": "cutoff", "lambda_min_m": 0.1,
                                                     "metric_band_hz": [0.5, 200.0]}
    s = sensitivity(CASE)
    v = s["variants"]
    # The paper's own assumption is one of the variants: no change; a shorter patch lets more through.
    assert v["cutoff, lambda_min 0.1 m"]["change"]["deck.wk_rms"] == pytest.approx(0.0, abs=1e-9)
    assert (v["enveloping, length x0.5"]["metrics"]["deck.wk_rms"] > v["enveloping"]["metrics"]["deck.wk_rms"]
            > v["enveloping, length x1.5"]["metrics"]["deck.wk_rms"])
    r = subprocess.run([sys.executable, "-m", "freqscoot", "metrics", "--config", CASE, "--sensitivity"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "deck.wk_rms" in r.stdout and "λ_min = 0.2 m" in r.stdout
    r = subprocess.run([sys.executable, "-m", "freqscoot", "metrics", "--config", CASE], capture_output=True, text=True)
    assert r.stdout.startswith("operating point: 23 km/h, class A road, road cut at λ_min = 0.1 m")
    assert json.loads(json.dumps(s)) == s                 # what --sensitivity --json prints


@pytest.mark.parametrize("pressure", ["parabolic", "uniform"])
def test_first_zero_is_where_the_patch_gain_changes_sign(pressure):
    from freqscoot.enveloping import first_zero_n
    L = 0.073
    n0 = first_zero_n(L, pressure)
    g = patch_gain(np.array([0.999 * n0, n0, 1.001 * n0]), L, pressure)
    assert g[0] > 0 > g[2] and abs(g[1]) < 1e-9
    n = np.linspace(1e-3, 0.999 * n0, 500)
    assert np.all(patch_gain(n, L, pressure) > 0)           # the first zero, not a later one


def test_patch_zeros_for_the_mode_test_are_the_filter_roots():
    """The mode test's patch zeros (diagnosis.causes.modes.patch_zeros_hz) sit at v·z_k/(π·L)
    per tire, z_k the roots of tan z = z (parabolic pressure), within one bin; none without the
    physical patch."""
    import numpy as np
    from scipy.optimize import brentq

    import freqscoot as fs
    from freqscoot.diagnosis.causes.modes import patch_zeros_hz
    from freqscoot.enveloping import wheel_lengths
    from freqscoot.model.assembly import static_state

    flat = fs.load_config("paper-2.5bar-23kmh").replace(short_wavelength="enveloping").flat()
    v, f = 6.0 / 3.6, np.arange(1.0, 100.0, 0.25)
    roots = [brentq(lambda z: np.tan(z) - z, (k + 0.5) * np.pi - 1.0, (k + 0.5) * np.pi - 1e-6) for k in range(1, 8)]
    want = sorted(v * z / (np.pi * float(L)) for L in wheel_lengths(flat, static_state(flat)) for z in roots
                  if v * z / (np.pi * float(L)) < f[-1])
    got = np.sort(patch_zeros_hz(f, flat, v))
    assert len(got) == len(want) >= 4 and np.all(np.abs(got - np.array(want)) <= 0.25)
    assert patch_zeros_hz(f, fs.load_config("paper-2.5bar-23kmh").flat(), v).size == 0


def test_the_metric_band_is_stated_and_a_cut_above_it_said_to_be_left_out():
    """The RMS values integrate over 0.5-200 Hz: on the cut-off road a λ_min below v/200 Hz no longer
    changes them (λ_min 0.03 and 0.005 m gave the same rear-hub RMS, 11.26 m/s²), so the operating
    point says the band and what it leaves out."""
    from freqscoot.metrics import describe_operating_point, evaluate, operating_point

    cfg = fs.load_config(CASE)
    txt = describe_operating_point(operating_point(cfg))
    assert txt.endswith("RMS over 0.5-200 Hz") and "left out" not in txt
    fine = cfg.replace(lambda_min_m=0.005)
    txt = describe_operating_point(operating_point(fine))
    assert "road content from 200 Hz to v/λ_min = 1278 Hz left out" in txt
    a, b = (float(evaluate(c)["rear_hub.rms"][0]) for c in (cfg.replace(lambda_min_m=0.03), fine))
    assert a == pytest.approx(b, rel=1e-6)          # what the sentence warns of
    env = operating_point("design-suspension-isolation")
    assert env["metric_band_hz"] == [0.5, 200.0] and "RMS over 0.5-200 Hz" in describe_operating_point(env)
