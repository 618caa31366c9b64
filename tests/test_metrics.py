"""Comfort and road-holding metrics: batch = single, PSD vs time domain, invalid points."""

import dataclasses

import numpy as np
import pytest
from scipy import signal

import freqscoot as fs
from freqscoot.comfort import weighted_rms
from freqscoot.metrics import (DEFAULT_METRIC_FREQUENCIES as F, METRICS, contact_loss_probability, evaluate,
                               metrics_json, time_domain_comfort)
from freqscoot.simulation import simulate

CASE = "paper-2.5bar-23kmh"


def test_single_configuration_matches_psd_and_comfort_functions():
    r = evaluate(CASE)
    p = fs.psd(CASE, F)
    assert r["deck.wk_rms"][0] == pytest.approx(weighted_rms(F, p["feet"], "Wk"), rel=1e-5)
    assert r["handlebar.wh_rms"][0] == pytest.approx(weighted_rms(F, p["grip"], "Wh"), rel=1e-5)
    st = fs.linear_model(CASE).static
    assert r["front.dlc"][0] == pytest.approx(np.sqrt(np.trapezoid(p["tire_force_front"], F)) / st.load_front_n,
                                              rel=1e-5)
    modes = {m.character: m.frequency_hz for m in fs.modes(CASE)}
    for lab in ("pitch", "front_wheel", "rear_wheel"):
        assert r[f"mode.{lab}_hz"][0] == pytest.approx(modes[lab], rel=1e-9)


def test_batch_equals_loop_and_marks_invalid_points():
    speeds = np.array([12.0, 18.0, 25.0, 31.0])
    mass = np.array([9.0, 11.0, -2.0, 13.0])            # third point is invalid
    r = evaluate(CASE, {"speed_kmh": speeds, "frame.mass_kg": mass, "road_class": ["A", "B", "C", "A"]})
    assert r["valid"].tolist() == [True, True, False, True]
    assert "frame.mass_kg" in r["invalid_reason"][2] and np.isnan(r["deck.wk_rms"][2])
    for i in (0, 1, 3):
        # Same base design (the followed modes are matched to the base's shapes).
        one = evaluate(CASE, {"speed_kmh": speeds[i], "frame.mass_kg": mass[i], "road_class": ["ABCA"[i]]})
        for k in METRICS:
            assert r[k][i] == pytest.approx(one[k][0], rel=1e-5, nan_ok=True), k


def test_unloaded_tire_and_unknown_path():
    # Everything over the front axle: the rear tire carries nothing.
    r = evaluate(CASE, {"frame.deck_x_m": [0.26, 0.8], "frame.handlebar_x_m": [0.72, 0.8],
                        "frame.cg_x_m": [0.5, 0.8]})
    assert r["valid"].tolist() == [True, False] and "rear tire unloaded" in r["invalid_reason"][1]
    r = evaluate(CASE, {"wheelbase_m": [0.8, 0.5]})
    assert r["valid"].tolist() == [True, False] and "beyond the wheelbase" in r["invalid_reason"][1]
    with pytest.raises(fs.FreqscootError, match="frame.nope"):
        evaluate(CASE, {"frame.nope": [1.0]})
    with pytest.raises(fs.FreqscootError, match="one length"):
        evaluate(CASE, {"speed_kmh": [1.0, 2.0], "frame.mass_kg": [1.0, 2.0, 3.0]})


@pytest.mark.parametrize("path, value, shown, allowed", [
    ("short_wavelength", ["enveloping"], ["enveloping"], "is not numeric: numeric parameters only"),
    ("frame.mas_kg", np.arange(5.0), [0.0, 1.0, 2.0, "..."], "unknown parameter path (did you mean 'frame.mass_kg'?)"),
    ("frame.mas_kg", 9.0, 9.0, "unknown parameter path"),
    ("speed_kmh", "fast", "fast", "must be numbers [km/h]"),             # was a bare ValueError from float()
    ("rider_mass_kg", [70.0, "heavy"], [70.0, "heavy"], "must be numbers [kg]"),
])
def test_non_numeric_path_error_names_the_path_and_the_value(path, value, shown, allowed):
    with pytest.raises(fs.FreqscootError) as exc:
        evaluate(CASE, {path: value})
    assert exc.value.field == path and exc.value.value == shown and exc.value.allowed.startswith(allowed)
    assert "\n" not in str(exc.value)


def test_comfort_scales_with_road_class_and_speed():
    r = evaluate(CASE, {"road_class": ["A", "B", "C"]})
    assert r["deck.wk_rms"][1] / r["deck.wk_rms"][0] == pytest.approx(2.0, rel=1e-5)   # √4 per class
    s = evaluate(CASE, {"speed_kmh": [10.0, 20.0, 30.0]})
    assert np.all(np.diff(s["deck.wk_rms"]) > 0)


def test_gaussian_contact_loss_matches_linear_time_domain_and_bounds_nonlinear():
    """Class D at 23 km/h: DLC ≈ 1, so the tires unload often enough to count."""
    r = evaluate(CASE, {"road_class": ["D"]})
    p = r["front.contact_loss_probability"][0]
    assert 0.05 < p < 0.4
    lin = simulate(CASE, 60.0, 2000.0, seed=3, road_class="D")
    st = fs.linear_model(CASE).static
    frac = np.mean(lin.outputs["tire_force_front"] < -st.load_front_n)
    # ≈ 60 s · 2·(≈ 20 Hz bandwidth) independent samples: relative sd ≈ sqrt((1-p)/(p·2400)) ≈ 5 %.
    assert frac == pytest.approx(p, rel=0.2)
    nl = simulate(CASE, 60.0, 2000.0, seed=3, road_class="D", nonlinear=True)
    # The real (nonlinear) tire is airborne for a similar fraction of the time: same order.
    assert 0.3 * p < nl.contact_loss_fraction["front"] < 3 * p
    assert contact_loss_probability(0.0) == 0.0 and contact_loss_probability(1e9) == pytest.approx(0.5)


@pytest.mark.parametrize("rate", [2000.0, 5000.0])
def test_psd_weighted_rms_agrees_with_time_domain_filtering(rate):
    # At 5 kHz both weightings are digital filters; at the usual 2 kHz Wh (2·f2 = 2518 Hz) is
    # applied in the frequency domain (its band above 1 kHz is not in the run; the model's
    # grip PSD there is negligible: the road input stops at v/λ_min = 64 Hz).
    sim = simulate(CASE, 40.0, rate, seed=11)
    td = time_domain_comfort(sim)
    r = evaluate(CASE)
    # RMS of 40 s of a band-limited random signal: relative sd ≈ 1/sqrt(2·B·T) ≈ 3 % for
    # B ≈ 10 Hz; ≈ 3 sd plus the bilinear-transform error (< 0.1 % at 5 kHz).
    assert td["deck"]["weighted_rms"] == pytest.approx(r["deck.wk_rms"][0], rel=0.1)
    assert td["handlebar"]["weighted_rms"] == pytest.approx(r["handlebar.wh_rms"][0], rel=0.1)
    # Gaussian signal: crest factor of 200 000 samples ≈ 4-5, VDV ≈ (3 T)^¼·σ (ISO 2631-1 ratio).
    for k in ("deck", "handlebar"):
        assert 3.0 < td[k]["crest_factor"] < 6.5
        assert td[k]["vdv"] == pytest.approx((3 * 40.0) ** 0.25 * td[k]["weighted_rms"], rel=0.1)


def _measured(sim, segments=()):
    """The simulated run as a phone recording of the deck and handlebar (MeasuredRun)."""
    from freqscoot.measured import MeasuredRun

    return MeasuredRun(sim.time_s, sim.sample_rate_hz, {k: sim.outputs[k] for k in ("deck", "handlebar")}, 23.0,
                       2.5, 75.0, {}, {}, segments=segments)


def test_time_domain_comfort_of_a_phone_rate_measured_run():
    """A measured run at the public pavement rides' 197.8 Hz (far below Wh's 2·f2 = 2518 Hz and
    below Wk's 200 Hz): time_domain_comfort reads its deck and handlebar channels (it needed a
    simulation's outputs, and refused the rate), agrees with the PSD metrics, and pools its gap-free
    segments: mean squares average, VDV⁴ adds (ISO 2631-1 6.3.2), the crest factor is the largest
    peak over the pooled RMS."""
    # Simulated at 10 × 197.8 Hz and decimated (zero-phase FIR anti-alias filter), as a phone's
    # sensor band-limits: the simulation's own discretisation at 197.8 Hz loses 19 % of the deck's
    # raw RMS (first-order hold and road grid near Nyquist), which is not what is tested here.
    fs_ = 197.8
    fine = simulate(CASE, 40.0, 10 * fs_, seed=11)
    n = fine.time_s.size // 10
    sim = _cut(fine, 0, 10 * n)
    sim = dataclasses.replace(sim, time_s=sim.time_s[::10], sample_rate_hz=fs_,
                              outputs={k: signal.decimate(sim.outputs[k], 10, ftype="fir", zero_phase=True)
                                       for k in ("deck", "handlebar", "feet", "grip")})
    whole = time_domain_comfort(_measured(sim))
    assert whole == time_domain_comfort(sim)          # the paper case's feet/grip are its deck/handlebar
    r = evaluate(CASE)
    # As the 2/5 kHz test: ≈ 3 sd of a 40 s RMS (3 %). The model's grip PSD above 98.9 Hz is small:
    # the road input stops at v/λ_min = 64 Hz, so even Wh's band cut at Nyquist loses little here.
    assert whole["deck"]["weighted_rms"] == pytest.approx(r["deck.wk_rms"][0], rel=0.1)
    assert whole["handlebar"]["weighted_rms"] == pytest.approx(r["handlebar.wh_rms"][0], rel=0.1)
    half = n // 2
    split = time_domain_comfort(_measured(sim, ((0, half), (half, n))))
    first = time_domain_comfort(_measured(_cut(sim, 0, half)))
    second = time_domain_comfort(_measured(_cut(sim, half, n)))
    for k in ("deck", "handlebar"):
        a, b, ab = first[k], second[k], split[k]
        pooled = np.sqrt((half * a["weighted_rms"] ** 2 + (n - half) * b["weighted_rms"] ** 2) / n)
        assert ab["weighted_rms"] == pytest.approx(pooled, rel=1e-12)
        assert ab["vdv"] ** 4 == pytest.approx(a["vdv"] ** 4 + b["vdv"] ** 4, rel=1e-12)
        peak = max(a["crest_factor"] * a["weighted_rms"], b["crest_factor"] * b["weighted_rms"])
        assert ab["crest_factor"] == pytest.approx(peak / pooled, rel=1e-12)
        # Weighting across the gap would differ (the start-up transient of the second segment).
        assert ab["vdv"] != whole[k]["vdv"]
    # A run with the deck only gives the deck only.
    from freqscoot.measured import MeasuredRun
    deck_only = MeasuredRun(sim.time_s, fs_, {"deck": sim.outputs["deck"]}, 23.0, 2.5, 75.0, {}, {})
    assert set(time_domain_comfort(deck_only)) == {"deck"}


def _cut(sim, a, b):
    """The simulated run's samples a..b-1 as a run of their own."""
    return dataclasses.replace(sim, time_s=sim.time_s[a:b], outputs={k: v[a:b] for k, v in sim.outputs.items()})


def test_metrics_json_contract():
    j = metrics_json(CASE)
    assert set(j["deck"]) >= {"wk_rms", "comfort"} and "wh_rms" in j["handlebar"]
    for end in ("front", "rear"):
        assert set(j[end]) >= {"dlc", "contact_loss_probability"}
    assert isinstance(j["deck"]["comfort"], str)


def test_design_options_improve_comfort():
    a = evaluate(CASE)
    b = evaluate("design-suspension-isolation")
    assert b["deck.wk_rms"][0] < a["deck.wk_rms"][0] and b["handlebar.wh_rms"][0] < a["handlebar.wh_rms"][0]


def test_sweeping_an_absent_option_needs_all_its_fields():
    with pytest.raises(fs.FreqscootError, match=r"suspension_front\.unsprung_mass_kg.*no \[suspension_front\]"):
        evaluate(CASE, {"suspension_front.stiffness_N_m": [1e4, 2e4]})
    r = evaluate(CASE, {"suspension_front.stiffness_N_m": [1e4, 2e4], "suspension_front.unsprung_mass_kg": 2.0,
                        "suspension_front.damping_Ns_m": 200.0})
    assert r["valid"].all() and r["handlebar.wh_rms"][0] < evaluate(CASE)["handlebar.wh_rms"][0]


@pytest.mark.parametrize("case", ["paper-2.5bar-23kmh", "paper-1.5bar-17kmh", "design-suspension-isolation"])
def test_static_loads_carry_the_dynamic_models_mass_on_the_tire_law(case):
    # Statics and dynamics of one model: the two static tire loads carry g times the mass the
    # dynamic model heaves with (r^T M r, r = 1 on the translational DOFs, 0 on the pitch ones,
    # added hardware included), and each static deflection carries its load on the tire law
    # F = a1·δ + a2·δ² (paper Eq. 1, δ in mm).
    from freqscoot.model.assembly import G, assemble
    cfg = fs.load_config(case)
    r = evaluate(cfg)
    model = assemble(cfg.flat())
    heave = np.array([0.0 if "pitch" in d else 1.0 for d in model.dofs])
    total = float(r["front.static_load_n"][0] + r["rear.static_load_n"][0])
    assert total == pytest.approx(G * heave @ model.M @ heave, rel=1e-9)
    st = model.static
    for end, a1, a2 in (("front", st.a1_front, st.a2_front), ("rear", st.a1_rear, st.a2_rear)):
        d_mm = 1e3 * r[f"{end}.static_deflection_m"][0]
        assert a1 * d_mm + a2 * d_mm ** 2 == pytest.approx(r[f"{end}.static_load_n"][0], rel=1e-9)
    j = metrics_json(cfg)
    assert j["front"]["static_deflection_m"] == r["front.static_deflection_m"][0]
    assert j["units"]["static_load_n"] == "N" and METRICS["rear.static_deflection_m"] == "m"


def test_static_sag_falls_with_pressure_and_rises_with_rider_mass():
    # Table 1's law stiffens with pressure (1.5 -> 2.5 bar); a heavier rider loads both tires.
    p = evaluate(CASE, {"tire_pressure_bar": np.linspace(1.5, 2.5, 6)})
    m = evaluate(CASE, {"rider_mass_kg": np.linspace(50.0, 120.0, 6)})
    for end in ("front", "rear"):
        assert np.all(np.diff(p[f"{end}.static_deflection_m"]) < 0)
        assert np.all(np.diff(p[f"{end}.static_load_n"]) == 0)
        assert np.all(np.diff(m[f"{end}.static_deflection_m"]) > 0)
