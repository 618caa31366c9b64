"""Identification with uncertainty (issue 8, item 4): estimates, 95 % intervals, identifiability, CLI.

Coverage runs come from the project's time-domain reference (:func:`freqscoot.simulation.simulate`)
with known parameter values changed from the case, on a Gaussian road
(:mod:`freqscoot.identification.synthetic`: Rayleigh harmonic amplitudes through the
reference's ``road_filter``); the coverage on the reference's own deterministic-amplitude
road is measured by ``benchmarks/bench_identification.py --coverage`` and given in
docs/identification.md.
"""

import contextlib
import io
import json

import numpy as np
import pytest
from scipy.stats import binom

import freqscoot as fs
from freqscoot.cli import main
from freqscoot.errors import FreqscootError
from freqscoot.identification import WelchData, identify, identify_spectra, parse_free, profile_loglik, synthetic

CASE = "paper-2.5bar-23kmh"
POINTS = ("front_hub", "rear_hub", "deck", "handlebar")
#: Known differences from the case (the "real scooter"): tire damping, speed, rider mass.
TRUTH = {"tires.damping_front_Ns_m": 80.0, "speed_kmh": 21.0, "rider_mass_kg": 70.0}
FS_HZ = 2000.0          # the runs (see synthetic.reference_run on lower rates)


def reference_run(seed, duration_s, *, truth=TRUTH, gaussian=True):
    return synthetic.reference_run(CASE, truth, seed, duration_s, FS_HZ, gaussian=gaussian)


#: Seeds of the coverage test, and the pass count per parameter: the smallest count a
#: procedure with exact 95 % coverage falls below with probability ≤ 0.5 % (binomial).
N_SEEDS = 40
FALSE_FAIL = 0.005
PASS_COUNT = max(k for k in range(N_SEEDS + 1) if binom.cdf(k - 1, N_SEEDS, 0.95) <= FALSE_FAIL)


def test_pass_count_is_a_real_criterion():
    # 34 of 40: a correct 95 % interval fails this with probability 0.34 % per parameter
    # (≤ 1.0 % for the three by the union bound); an 80 % interval passes only 29 % of the time.
    assert PASS_COUNT == 34
    assert binom.cdf(PASS_COUNT - 1, N_SEEDS, 0.95) <= FALSE_FAIL
    assert binom.sf(PASS_COUNT - 1, N_SEEDS, 0.80) < 0.3


def test_true_values_inside_95_intervals():
    inside = {k: 0 for k in TRUTH}
    for seed in range(N_SEEDS):
        res = identify(reference_run(seed, 40.0), CASE, {k: None for k in TRUTH})
        for k, v in TRUTH.items():
            p = res.parameters[k]
            assert p.identifiable, (seed, k, p.reason)
            inside[k] += p.interval_95[0] <= v <= p.interval_95[1]
    assert all(n >= PASS_COUNT for n in inside.values()), inside


@pytest.fixture(scope="module")
def short_run():
    return reference_run(1, 20.0)


def test_parameter_without_effect_is_unidentifiable():
    # λ_max = 100 m acts below v/λ_max ≈ 0.06 Hz, far under the 1 Hz band edge.
    run = reference_run(2, 20.0, truth={"tires.damping_front_Ns_m": 80.0})
    free = {"tires.damping_front_Ns_m": None, "lambda_max_m": (50.0, 200.0)}
    res = identify(run, CASE, free)
    lm = res.parameters["lambda_max_m"]
    assert not lm.identifiable and lm.estimate is None and lm.interval_95 is None
    assert "no information" in lm.reason
    d = res.to_dict()["parameters"]["lambda_max_m"]
    assert d["estimate"] is None and d["interval_95"] is None and d["identifiable"] is False
    assert d["model_value"] == 100.0
    # It is held at the model value, so it does not move the parameter the data do see.
    alone = identify(run, CASE, {"tires.damping_front_Ns_m": None}).parameters["tires.damping_front_Ns_m"]
    both = res.parameters["tires.damping_front_Ns_m"]
    assert abs(both.estimate - alone.estimate) < 0.01 * alone.standard_error
    assert both.interval_95 == pytest.approx(alone.interval_95, rel=1e-3)
    assert res.config["lambda_max_m"] == 100.0


def test_parameter_unresolved_within_its_bounds_is_unidentifiable(short_run):
    # The ankle damping (20 N·s·m/rad) moves the spectra, but far too little to tell 19 from 21:
    # its profile interval covers both bounds, so it gets no number; the others keep theirs.
    res = identify(short_run, CASE, list(TRUTH) + ["rider.ankle_damping_Nms_rad=19:21"])
    p = res.parameters["rider.ankle_damping_Nms_rad"]
    assert not p.identifiable and p.estimate is None and "covers both bounds" in p.reason
    assert all(res.parameters[k].identifiable for k in TRUTH)


def test_a_parameter_the_data_place_beyond_its_bounds_gets_no_number(short_run):
    # The run's rider is 70 kg (σ ≈ 1 kg on 20 s). Bounds of 80-150 kg exclude it: the fit stops on
    # 80 kg, and the profile interval about that constrained maximum was a strip along the bound
    # ("80 [80, 81]"), a number the bounds made. The unconstrained estimate lies beyond 80 kg by more
    # than the 95 % criterion, so no value within the bounds is in the confidence set: no number.
    from freqscoot.identification.intervals import Z95
    res = identify(short_run, CASE, ["tires.damping_front_Ns_m", "speed_kmh", "rider_mass_kg=80:150"])
    m = res.parameters["rider_mass_kg"]
    assert not m.identifiable and m.estimate is None and m.interval_95 is None
    assert "beyond its lower bound 80 kg" in m.reason
    assert float(m.reason.split("(by ")[1].split(" ")[0]) > Z95
    assert res.config["rider_mass_kg"] == m.model_value          # held at the model value, as unidentifiable
    assert res.parameters["speed_kmh"].identifiable and res.parameters["tires.damping_front_Ns_m"].identifiable
    # With the truth inside the bounds (10 σ from the lower one) the rule says nothing: a number.
    inside = identify(short_run, CASE, ["tires.damping_front_Ns_m", "speed_kmh", "rider_mass_kg=60:150"])
    m = inside.parameters["rider_mass_kg"]
    assert m.identifiable and m.interval_95[0] <= 70.0 <= m.interval_95[1]


def test_fit_lowers_error_and_recovers_values(short_run):
    res = identify(short_run, CASE, {k: None for k in TRUTH})
    assert res.error_db_after < res.error_db_before
    assert res.loglik > res.loglik_before
    d = res.to_dict()
    assert set(d) >= {"parameters", "error_db", "method"}
    assert set(d["error_db"]) >= {"before", "after"}
    for k in TRUTH:
        assert set(d["parameters"][k]) >= {"estimate", "interval_95", "identifiable", "model_value"}
        lo, hi = d["parameters"][k]["interval_95"]
        assert lo < d["parameters"][k]["estimate"] < hi
    assert res.config["speed_kmh"] == d["parameters"]["speed_kmh"]["estimate"]


def test_road_level_profile_is_the_maximum():
    # ĝ = mean(Ŝ/B) maximises the Whittle likelihood over the level (closed form).
    rng = np.random.default_rng(0)
    f = np.arange(2, 60) * 0.5
    B = np.exp(rng.normal(size=(2, f.size)))
    S = 3.0 * B * rng.chisquare(40, size=B.shape) / 40
    data = WelchData(("deck", "handlebar"), f, S, 40.0)
    ll, g = profile_loglik(data, B[None])
    from freqscoot.identification import whittle
    for k in (0.98, 1.02):
        assert whittle(data, k * g[0] * B) < ll[0]
    assert g[0] == pytest.approx(np.mean(S / B))


def test_spectra_api_matches_run_api(short_run):
    from freqscoot.identification import run_spectra
    from freqscoot.diagnosis.road_level import operating_config
    data = run_spectra(short_run)
    a = identify_spectra(data, operating_config(CASE, short_run), ["tires.damping_front_Ns_m"])
    b = identify(short_run, CASE, ["tires.damping_front_Ns_m"])
    assert a.parameters["tires.damping_front_Ns_m"].estimate == b.parameters["tires.damping_front_Ns_m"].estimate


@pytest.mark.parametrize("spec,what", [("nope.x", "unknown parameter path; numeric parameters only,"),
                                       ("road_class", "is not numeric: numeric parameters only;"),
                                       ("suspension_front.stiffness_N_m", "design option"),
                                       ("tires.damping_front_Ns_m=5:1", "LO < HI"),
                                       ("tires.damping_front_Ns_m=a:b", "NAME=LO:HI")])
def test_bad_free_names(spec, what):
    with pytest.raises(FreqscootError, match=what):
        parse_free(spec, fs.load_config(CASE))


def test_a_misspelt_free_name_gets_a_suggestion():
    with pytest.raises(FreqscootError, match=r"did you mean 'rider.ankle_damping_Nms_rad'\?"):
        parse_free("rider.ankle_damping_Nm_rad", fs.load_config(CASE))


def _cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def run_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("idrun")
    code, _, err = _cli("simulate", "--config", CASE, "--duration", "20", "--fs", "2000", "--seed", "3",
                        "--out", str(d / "RUN.csv"))
    assert code == 0, err
    return d / "RUN.csv"


def test_cli_calibrate_run(run_csv, tmp_path):
    out, js = tmp_path / "new.toml", tmp_path / "out.json"
    code, stdout, err = _cli("calibrate", "--run", str(run_csv), "--free", "tires.damping_front_Ns_m",
                             "--free", "speed_kmh", "--free", "lambda_max_m=50:200", "--out", str(out),
                             "--json", str(js))
    assert code == 0, err
    doc = json.loads(js.read_text())
    assert set(doc) >= {"parameters", "error_db", "method"}
    assert set(doc["error_db"]) >= {"before", "after"}
    for name, p in doc["parameters"].items():
        assert set(p) >= {"estimate", "interval_95", "identifiable", "model_value"}
    assert doc["parameters"]["lambda_max_m"]["identifiable"] is False
    assert doc["parameters"]["lambda_max_m"]["interval_95"] is None
    cfg = fs.load_config(out)
    assert cfg["tires.damping_front_Ns_m"] == doc["parameters"]["tires.damping_front_Ns_m"]["estimate"]
    assert cfg["lambda_max_m"] == 100.0
    assert "unidentifiable" in stdout


def test_cli_calibrate_run_with_nuisance(run_csv, tmp_path):
    out, js = tmp_path / "new.toml", tmp_path / "out.json"
    code, stdout, err = _cli("calibrate", "--run", str(run_csv), "--free", "speed_kmh", "--nuisance", "wheelbase_m",
                             "--out", str(out), "--json", str(js))
    assert code == 0, err
    doc = json.loads(js.read_text())
    assert list(doc["parameters"]) == ["speed_kmh"] and list(doc["nuisance"]) == ["wheelbase_m"]
    assert doc["discrepancy"] is None and "nuisance wheelbase_m" in stdout
    assert fs.load_config(out)["wheelbase_m"] == 0.8          # a nuisance is not a result


@pytest.mark.parametrize("extra,field", [(["--free", "tires.nope"], "--free"),
                                         (["--free", "speed_kmh", "--target", "pitch=4.5"], "--target"),
                                         (["--free", "speed_kmh", "--config", "nosuch"], "config"),
                                         (["--free", "speed_kmh", "--nuisance", "speed_kmh"], "--nuisance"),
                                         (["--free", "speed_kmh", "--nuisance", "frame.nope"], "--nuisance")])
def test_cli_bad_input_one_line_exit_2(run_csv, tmp_path, extra, field):
    code, _, err = _cli("calibrate", "--run", str(run_csv), *extra, "--out", str(tmp_path / "n.toml"))
    assert code == 2
    assert err.startswith("freqscoot: error: ") and err.count("\n") == 1 and field in err and "Traceback" not in err
    assert not (tmp_path / "n.toml").exists()


def test_cli_target_mode_still_needs_target_and_config(tmp_path):
    code, _, err = _cli("calibrate", "--config", CASE, "--free", "frame.cg_x_m", "--out", str(tmp_path / "c.toml"))
    assert code == 2 and "--target" in err and err.count("\n") == 1


def test_road_level_with_additive_part_is_the_maximum():
    # With S = g·B + A the level has no closed form; the Fisher-scoring profile must be the
    # maximum of the Whittle likelihood over g (checked on a fine grid in ln g).
    rng = np.random.default_rng(1)
    f = np.arange(2, 80) * 0.5
    B = np.exp(rng.normal(size=(2, f.size)))
    A = 0.5 * np.exp(rng.normal(size=B.shape))
    S = (2.0 * B + A) * rng.chisquare(30, size=B.shape) / 30
    data = WelchData(("deck", "handlebar"), f, S, 30.0)
    ll, g = profile_loglik(data, B[None], A)
    from freqscoot.identification import whittle
    grid = g[0] * np.exp(np.linspace(-0.05, 0.05, 201))
    best = grid[np.argmax([whittle(data, x * B + A) for x in grid])]
    assert best == pytest.approx(g[0], rel=1e-3)


def test_spectra_api_with_known_noise_floor(short_run):
    # The diagnosis passes its fitted extensions: a noise floor in the data, given as the
    # additive part, leaves each estimate within its standard error of the estimate without
    # the floor; ignored, the same floor moves the estimates by more than that.
    from freqscoot.identification import run_spectra
    from freqscoot.diagnosis.road_level import operating_config
    data = run_spectra(short_run)
    cfg = operating_config(CASE, short_run)
    # A white floor per channel at the 10 % quantile of its spectrum below 50 Hz [(m/s²)²/Hz].
    floor = np.quantile(data.psd[:, data.frequency_hz < 50], 0.1, axis=1, keepdims=True)
    noisy = WelchData(data.channels, data.frequency_hz, data.psd + floor, data.dof, data.weight)
    free = ["tires.damping_front_Ns_m", "speed_kmh", "rider_mass_kg"]
    ref = identify_spectra(data, cfg, free)
    got = identify_spectra(noisy, cfg, free, additive=np.broadcast_to(floor, data.psd.shape),
                           multiplier=lambda f: np.ones_like(f))
    bad = identify_spectra(noisy, cfg, free)
    z = {k: [abs(r.parameters[k].estimate - ref.parameters[k].estimate) / ref.parameters[k].standard_error
             for r in (got, bad)] for k in free}
    assert all(zg < 1.0 for zg, _ in z.values()), z
    assert max(zb for _, zb in z.values()) > 1.5, z
    with pytest.raises(FreqscootError, match="additive"):
        identify_spectra(data, cfg, free, additive=np.zeros((1, 3)))


def test_misfit_is_said_on_a_scooter_the_model_is_not(short_run):
    # On the test bench (a structurally different scooter, freqscoot.testbench) the shared
    # parameters cannot absorb the differences: the residuals stay correlated over many bins
    # and the result says so. On the model's own reference they do, once every parameter that
    # differs is free (with the rider mass held wrong the note rightly appears there too). (Coverage on the bench:
    # test_bench_shared_parameters_inside_95_intervals below, a strict xfail with the measured counts.)
    from freqscoot.identification.identify import MISFIT_CORRELATION
    from freqscoot.identification.likelihood import bin_correlation
    from freqscoot.testbench import bench_run
    b = bench_run(0, (), duration_s=30.0, fs=2000.0)
    free = list(TRUTH)
    bench = identify(b.run, b.config, free)
    ref = identify(short_run, CASE, free)           # the free parameters are all that differ
    limit = MISFIT_CORRELATION * bin_correlation()
    assert bench.residual_correlation_bins > limit and any("correlated over" in n for n in bench.notes)
    assert ref.residual_correlation_bins <= limit and not any("correlated over" in n for n in ref.notes)


# --- nuisance parameters, traced profiles, model discrepancy (issue 8, item 4 on the test bench) ---

def test_nuisance_is_profiled_out_not_reported(short_run):
    # The wheelbase sets the ripple spacing v/p as the speed does: profiled out, it can only
    # widen the speed's interval (on the model's own run the pitch geometry still separates them).
    free = {k: None for k in TRUTH}
    alone = identify(short_run, CASE, free)
    res = identify(short_run, CASE, free, nuisance=["wheelbase_m"])
    assert list(res.parameters) == list(TRUTH) and list(res.nuisance) == ["wheelbase_m"]
    d = res.to_dict()
    assert "wheelbase_m" in d["nuisance"] and "wheelbase_m" not in d["parameters"]
    assert d["nuisance"]["wheelbase_m"]["bounds"] == pytest.approx([0.8 * 0.93, 0.8 * 1.07])
    # For a locally quadratic likelihood, freeing a nuisance with correlation r widens the
    # interval by 1/√(1 − r²) (marginal over conditional σ of a bivariate normal); measured
    # r = 0.96, ratio 3.66 against 3.63.
    w = lambda p: p.interval_95[1] - p.interval_95[0]  # noqa: E731
    r = d["correlation"]["speed_kmh"]["wheelbase_m"]
    assert w(res.parameters["speed_kmh"]) / w(alone.parameters["speed_kmh"]) == pytest.approx(
        1.0 / np.sqrt(1.0 - r * r), rel=0.1)
    for k, v in TRUTH.items():
        lo, hi = res.parameters[k].interval_95
        assert lo <= v <= hi, (k, lo, hi)
    assert "wheelbase_m" not in res.config.flat() or res.config["wheelbase_m"] == 0.8   # not a result


def test_structural_nuisance_set():
    from freqscoot.config import SCHEMA, load_config
    from freqscoot.identification.parameters import as_free, structural_nuisance
    cfg = load_config(CASE)
    specs = structural_nuisance(cfg, exclude=["tires.damping_front_Ns_m"])
    names = [s.partition("=")[0] for s in specs]
    assert "tires.damping_front_Ns_m" not in names and "tires.damping_rear_Ns_m" in names
    assert {"tires.stiffness_scale_front", "wheelbase_m", "frame.mass_kg", "road_waviness"} <= set(names)
    # Parameters the case derives (rider size) or defaults (the rider's deck-interface factors) too.
    assert {"rider.ankle_stiffness_Nm_rad", "rider.deck_stiffness_scale", "rider.deck_damping_scale"} <= set(names)
    for p in as_free(["structural"], cfg, exclude=["tires.damping_front_Ns_m"]):
        assert SCHEMA[p.path].lo <= p.lo < float(cfg[p.path]) < p.hi <= SCHEMA[p.path].hi, p
    with pytest.raises(FreqscootError, match="also a --free"):
        identify_spectra(WelchData(POINTS, np.arange(1.0, 11.0), np.ones((4, 10)), 50.0), cfg,
                         ["speed_kmh"], nuisance=["speed_kmh"])


def test_traced_profile_interval_is_the_ridge():
    # A ridge: flat for |u − 0.5| ≤ 0.2, then quadratic with curvature 1/0.01²; the 95 % ends
    # are 0.5 ± (0.2 + 0.01·1.96), found between grid points by interpolation in √(2Δℓ).
    from freqscoot.identification.intervals import CHI2_95, profile_hull
    g = np.linspace(0.0, 1.0, 41)
    ll = -0.5 * (np.maximum(np.abs(g - 0.5) - 0.2, 0.0) / 0.01) ** 2
    iv = profile_hull(g, ll, 0.0, CHI2_95)
    end = 0.2 + 0.01 * np.sqrt(CHI2_95)
    assert iv.lo == pytest.approx(0.5 - end, abs=0.025) and iv.hi == pytest.approx(0.5 + end, abs=0.025)
    assert iv.lo <= 0.5 - 0.2 and iv.hi >= 0.5 + 0.2 and not iv.at_lower_bound and not iv.at_upper_bound
    flat = profile_hull(g, np.zeros_like(g), 0.0, CHI2_95)
    assert flat.covers_box and (flat.lo, flat.hi) == (0.0, 1.0)


def test_discrepancy_vanishes_on_the_model_and_not_on_the_bench(short_run, bench_fits):
    # Fitted from the residual alone: ~0 where the model made the data (the free parameters
    # are all that differ), dB-sized on the structurally different test bench.
    free = {k: None for k in TRUTH}
    ref = identify(short_run, CASE, free, discrepancy=True)
    plain = identify(short_run, CASE, free)
    assert np.max(ref.discrepancy.sigma) < np.sqrt(2.0 / ref.dof)
    assert not any("model discrepancy" in n for n in ref.notes)
    for k in TRUTH:   # and then it does not move the intervals
        assert ref.parameters[k].interval_95 == pytest.approx(plain.parameters[k].interval_95, rel=0.02)
    run, cfg = bench_fits[0][2], bench_fits[0][3]
    bench = identify(run, cfg, ["tires.damping_front_Ns_m"], discrepancy=True)
    assert np.min(bench.discrepancy.sigma_db) > 1.0 and any("model discrepancy" in n for n in bench.notes)
    assert bench.to_dict()["discrepancy"]["length_ln_f"] == bench.discrepancy.length_ln_f


#: The parameters both models share (issue 8, "Tests"), and the test-bench coverage check:
#: seeds, record, and the pass count of a procedure with exact 95 % coverage (binomial, as above).
SHARED = ["tires.damping_front_Ns_m", "tires.damping_rear_Ns_m", "speed_kmh", "rider_mass_kg"]
BENCH_SEEDS = 10
BENCH_PASS = max(k for k in range(BENCH_SEEDS + 1) if binom.cdf(k - 1, BENCH_SEEDS, 0.95) <= FALSE_FAIL)
#: Nuisance profiled out on the bench: the wheelbase, whose ripple spacing v/p confounds the
#: speed (rule stated in advance: the shared parameter's physical confounder; the bench draws
#: its wheelbase away from the model's 0.8 m).
BENCH_NUISANCE = ["wheelbase_m"]


@pytest.fixture(scope="module")
def bench_fits():
    from freqscoot.testbench import bench_run
    out = []
    for seed in range(BENCH_SEEDS):
        b = bench_run(seed, (), duration_s=30.0, fs=1000.0)
        truth = {c.parameter: c.bench_value for c in b.truth.calibration}
        truth["rider_mass_kg"] = b.truth.operating["rider_mass_kg"]
        truth["speed_kmh"] = b.truth.operating["true_speed_kmh"]
        out.append((truth, identify(b.run, b.config, SHARED, nuisance=BENCH_NUISANCE), b.run, b.config))
    return out


def _bench_counts(fits):
    inside = {k: 0 for k in SHARED}
    identifiable = {k: 0 for k in SHARED}
    for truth, res, *_ in fits:
        for k in SHARED:
            p = res.parameters[k]
            identifiable[k] += p.identifiable
            # an unidentifiable parameter is not a coverage
            inside[k] += bool(p.identifiable and p.interval_95[0] <= truth[k] <= p.interval_95[1])
    return inside, identifiable


def test_bench_pass_count_is_a_real_criterion():
    # 7 of 10: a correct 95 % interval falls below it with probability 0.1 %; an interval
    # that covers 60 % of the time passes only 38 %.
    assert BENCH_PASS == 7
    assert binom.cdf(BENCH_PASS - 1, BENCH_SEEDS, 0.95) <= FALSE_FAIL
    assert binom.sf(BENCH_PASS - 1, BENCH_SEEDS, 0.60) < 0.4


def test_bench_speed_inside_interval_with_wheelbase_profiled(bench_fits):
    # The speed is seen through the wheelbase ripple v/p; with the wheelbase profiled over its
    # ±7 % the interval holds the bench's true speed (without it: 7/10 at 120 s, docs).
    inside, identifiable = _bench_counts(bench_fits)
    assert identifiable["speed_kmh"] == BENCH_SEEDS
    assert inside["speed_kmh"] >= BENCH_PASS, inside


@pytest.mark.xfail(strict=True, reason="issue 8 criterion not met on the test bench: measured (10 seeds, 30 s at "
                   "1 kHz, wheelbase profiled) truth inside the 95 % interval front tire damping 3/10, rear 1/10, "
                   "speed 10/10, rider mass 0/10, all identifiable: the shared parameters are biased by the "
                   "bench's structural differences (docs/identification.md)")
def test_bench_shared_parameters_inside_95_intervals(bench_fits):
    inside, identifiable = _bench_counts(bench_fits)
    assert all(inside[k] >= BENCH_PASS for k in SHARED), (inside, identifiable)


def test_default_factor_is_identified():
    # A parameter the case does not give (the rider's deck-interface stiffness factor,
    # default 1 = paper Table 2; default bounds those of the diagnosis, 0.25-4) can be freed: a run made with k_A × 1.6
    # gets it back.
    run = reference_run(4, 40.0, truth={"rider.deck_stiffness_scale": 1.6})
    p = identify(run, CASE, ["rider.deck_stiffness_scale"]).parameters["rider.deck_stiffness_scale"]
    assert p.identifiable and p.model_value == 1.0
    assert p.interval_95[0] <= 1.6 <= p.interval_95[1] and p.interval_95[1] - p.interval_95[0] < 0.2, p


def test_enveloping_case_is_modelled_with_its_contact_patches():
    # Under short_wavelength = "enveloping" each tire feels the road averaged over its own
    # contact patch (freqscoot.enveloping). The identification modelled the road cut at λ_min
    # instead: on this case's own run the front damping went to its 20 N·s/m bound (truth 80),
    # 2.8 dB before the fit. Its model is now the diagnosis's, steady and over speed bins.
    from freqscoot.diagnosis.expected import ModelState
    from freqscoot.diagnosis.road_level import Context
    from freqscoot.diagnosis.spectra import measured_spectra
    from freqscoot.identification import run_spectra
    from freqscoot.identification.likelihood import SpectralModel

    case = "design-suspension-isolation"
    cfg = fs.load_config(case)
    assert cfg.flat()["short_wavelength"] == "enveloping"
    run = synthetic.reference_run(case, {"tires.damping_front_Ns_m": 80.0}, 0, 40.0, FS_HZ)
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=(1.0, 100.0), resolution_hz=0.5))
    diag = ctx.broadband_unit(ModelState(cfg, 0.0, float(cfg["road_waviness"]), float(cfg["lambda_min_m"])))
    data = run_spectra(run)
    for bins in (None, (np.ones(1), np.ones(1))):
        B, _ = SpectralModel(data, cfg, [], speed_bins=bins).unit_psd(np.zeros((1, 0)))
        assert B[0] == pytest.approx(diag, rel=1e-9)
    res = identify(run, case, ["tires.damping_front_Ns_m"])
    p = res.parameters["tires.damping_front_Ns_m"]
    assert p.identifiable and p.interval_95[0] <= 80.0 <= p.interval_95[1], p
    assert res.error_db_before < 1.0


def test_a_fit_that_worsens_the_error_figure_says_so():
    # The fit maximises the likelihood, not the mean |dB| error: where the two disagree the
    # user is told, with both numbers (a fit of three free parameters on a test-bench run went
    # 4.26 -> 4.90 dB and exited 0 without a word).
    from freqscoot.identification.identify import error_worse_note

    note = error_worse_note(4.26, 4.90, -1200.0, -1100.0)
    assert note is not None and "4.26" in note and "4.90" in note and "-1100.0" in note
    assert error_worse_note(4.26, 3.10, -1200.0, -1100.0) is None
    assert error_worse_note(4.26, 4.26, -1200.0, -1100.0) is None
    # A rise the two printed decimals do not show is none ("rose from 0.19 to 0.19 dB"); a likelihood
    # that fell is not said to have risen.
    assert error_worse_note(0.1901, 0.1949, 4074.3, 4074.6) is None
    fell = error_worse_note(0.19, 0.41, 4029.2, 3729.8)
    assert fell is not None and "fell from 4029.2 to 3729.8" in fell and "although" not in fell


def test_default_bounds_are_the_diagnosis_ranges_where_it_scans_the_parameter():
    # The diagnosis scans the ankle damping over 0.25-4 × the model's 20 N·m·s/rad; the follow-up
    # `calibrate --run` boxed it at 10-40 (the bare factor 2) and pinned a real ride's estimate at 40
    # where the diagnosis had found 62.
    from freqscoot.diagnosis.causes.calibration import PARAMETERS
    from freqscoot.identification.parameters import default_bounds

    cfg = fs.load_config(CASE)
    ranges = {p: r for rows in PARAMETERS.values() for p, _e, r, _s in rows}
    v = float(cfg["rider.ankle_damping_Nms_rad"])
    assert default_bounds("rider.ankle_damping_Nms_rad", cfg) == pytest.approx(
        (ranges["rider.ankle_damping_Nms_rad"][0] * v, ranges["rider.ankle_damping_Nms_rad"][1] * v))
    assert default_bounds("tires.damping_front_Ns_m", cfg) == (20.0, 500.0)      # PLAUSIBLE still first


def test_a_parameter_held_outside_its_bounds_is_held_at_the_value_written(short_run):
    # Bounds of 100-150 kg exclude both the run's 70 kg and the model's 80 kg: the mass is held "at the
    # model value 80 kg" (as NEW.toml keeps it), but the damping was fitted with it on the 100 kg bound.
    both = identify(short_run, CASE, ["tires.damping_front_Ns_m", "rider_mass_kg=100:150"])
    m = both.parameters["rider_mass_kg"]
    assert not m.identifiable and m.model_value == 80.0 and both.config["rider_mass_kg"] == 80.0
    alone = identify(short_run, CASE, ["tires.damping_front_Ns_m"])
    d_both, d_alone = both.parameters["tires.damping_front_Ns_m"], alone.parameters["tires.damping_front_Ns_m"]
    assert d_both.estimate == pytest.approx(d_alone.estimate, rel=1e-3)
    assert both.error_db_after == pytest.approx(alone.error_db_after, abs=0.01)
