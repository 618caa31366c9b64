"""Several rides of one scooter diagnosed jointly (issue #9 item 5): `freqscoot diagnose RUN1 RUN2 ...`."""

import argparse
import json

import numpy as np
import pytest

from freqscoot.cli import main
from freqscoot.diagnosis.cli import add_parser
from freqscoot.diagnosis.generator import one_scooter_rides, write_run
from freqscoot.diagnosis.joint import FREQUENCY_AGREEMENT, diagnose_rides
from freqscoot.errors import FreqscootError

MODE_HZ = 66.0          # a stem bending mode (issue #8 item 1: flexible frame 25-70 Hz)
#: The single-run JSON contract (freqscoot.diagnosis.diagnose.Diagnosis.to_dict), unchanged by item 5.
ONE_RUN_KEYS = {"road", "error_db", "gain_db", "estimator_floor_db", "independent_bins", "welch_dof", "findings",
                "extensions", "consistent_with_model", "band_hz", "config", "data_notes", "data_note_kinds",
                "operating_point"}


def _parse(argv):
    ap = argparse.ArgumentParser()
    add_parser(ap.add_subparsers(dest="command"))
    return ap.parse_args(["diagnose", *argv])


@pytest.fixture(scope="module")
def rides(tmp_path_factory):
    """Ride 1 at 15 km/h on a class-A road, ride 2 at 23 km/h on class B (both with the mode);
    ride 3 at 23 km/h on class A, same scooter without the mode."""
    d = tmp_path_factory.mktemp("rides")
    with_mode = one_scooter_rides(11, (15.0, 23.0), ("A", "B"), mode_hz=MODE_HZ)
    without = one_scooter_rides(12, (23.0,), ("A",))
    return [write_run(r, d / f"RUN{i + 1}.csv")[0] for i, r in enumerate(with_mode + without)]


@pytest.fixture(scope="module")
def joint_run(rides, tmp_path_factory):
    """The CLI on rides 1 and 2: (JSON, stderr)."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("joint") / "joint.json"
    pdf = out.with_suffix(".pdf")
    args = _parse([str(rides[0]), str(rides[1]), "--json", str(out), "--report", str(pdf)])
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        args.func(args)
    assert pdf.read_bytes()[:4] == b"%PDF"
    return json.loads(out.read_text()), err.getvalue()


@pytest.fixture(scope="module")
def joint_json(joint_run):
    return joint_run[0]


def test_progress_is_shown_per_ride_and_for_the_joint_fit(joint_run):
    # Two oakwood sessions took 36 s after one line "diagnosing 2 rides alone, then jointly ...",
    # 22 rides minutes: each stage now has its line, and the report its "writing".
    stages = [line for line in joint_run[1].splitlines() if line.startswith("freqscoot: ")]
    assert stages[2:5] == ["freqscoot: diagnosing ride 1 of 2 alone ...", "freqscoot: diagnosing ride 2 of 2 alone ...",
                           "freqscoot: fitting the shared extensions over the 2 rides ..."], stages
    assert len(stages) == 6 and stages[5].startswith("freqscoot: writing ") and stages[5].endswith("joint.pdf ...")


def test_fixed_frequency_mode_is_shared_at_one_frequency(joint_json):
    modes = [f for f in joint_json["findings"] if f["cause"] == "unmodelled_mode"]
    assert len(modes) == 1
    m = modes[0]
    assert abs(m["frequency_hz"] / MODE_HZ - 1) < FREQUENCY_AGREEMENT
    assert len(set(m["frequency_hz_per_ride"])) == 1 and not m["speed_scaled"]
    assert "handlebar" in m["channels"]
    ev = m["evidence"]
    assert ev["delta_chi2"] - ev["bic_price"] == pytest.approx(ev["bic_gain"])
    assert all(x > 0 for x in ev["delta_chi2_per_ride"])
    ext = next(e for e in joint_json["extensions"] if e["cause"] == "unmodelled_mode")
    assert ext["parameters"]["frequency_hz"] == pytest.approx(m["frequency_hz"])


def test_json_layout_road_per_ride_and_joint_gain(joint_json, rides):
    assert set(joint_json) >= {"rides", "findings", "extensions", "not_shared", "consistency", "error_db", "gain_db"}
    r1, r2 = joint_json["rides"]
    assert [r["run"] for r in (r1, r2)] == [str(rides[0]), str(rides[1])]
    # Road classes differ (A at 15 km/h, B at 23 km/h): a level per ride, each its own class.
    assert (r1["road"]["class"], r2["road"]["class"]) == ("A", "B")
    assert (r1["operating_point"]["speed_kmh"], r2["operating_point"]["speed_kmh"]) == pytest.approx((15.0, 23.0))
    for r in (r1, r2):
        assert set(r["error_db"]) == {"before", "after", "per_channel"}
        assert r["error_db"]["after"] < r["error_db"]["before"]
    err = joint_json["error_db"]
    assert err["before"] == pytest.approx((r1["error_db"]["before"] + r2["error_db"]["before"]) / 2)
    assert joint_json["gain_db"] == pytest.approx(err["before"] - err["after"])
    row = next(r for r in joint_json["consistency"] if r["cause"] == "unmodelled_mode")
    assert row["quantity"] == "frequency_hz" and row["agree"] is True and len(row["rides"]) == 2


def test_road_cutoff_shares_lambda_min_and_moves_with_speed():
    """A speed-scaled effect: the data's road ends at λ_min = 0.08 m (cut-off 52 Hz at 15 km/h,
    80 Hz at 23 km/h), the model's at 0.2 m. Shared: one λ_min, within 5 % of the truth."""
    truth = 0.08
    rs = one_scooter_rides(21, (15.0, 23.0), ("A", "A"), lambda_min_m=truth)
    j = diagnose_rides([r.run for r in rs], rs[0].config.replace(lambda_min_m=0.2)).to_dict()
    cut = next(f for f in j["findings"] if f["cause"] == "road_cutoff")
    lam = next(e for e in j["extensions"] if e["cause"] == "road_cutoff")["parameters"]["lambda_min_m"]
    assert abs(lam / truth - 1) < FREQUENCY_AGREEMENT
    assert cut["speed_scaled"] and cut["frequency_hz"] is None
    # Each ride's own fit, compared as λ_min = v/f_c, agrees across the speeds.
    row = next(r for r in j["consistency"] if r["cause"] == "road_cutoff")
    assert row["quantity"] == "lambda_min_m" and row["agree"] is True


@pytest.mark.parametrize("truth, model", [(0.25, 0.1)])
def test_road_cutoff_longer_than_the_models_is_found(truth, model):
    """The other side: the data's road ends at a longer wavelength (λ_min = 0.25 m, a hard cut at
    17 Hz at 15 km/h and 26 Hz at 23 km/h) than the model's 0.1 m. The shared scan runs on both
    sides of the model's λ_min and over the roll-off slopes: one λ_min within 5 %, a steep roll-off."""
    rs = one_scooter_rides(22, (15.0, 23.0), ("A", "A"), lambda_min_m=truth)
    j = diagnose_rides([r.run for r in rs], rs[0].config.replace(lambda_min_m=model)).to_dict()
    par = next(e for e in j["extensions"] if e["cause"] == "road_cutoff")["parameters"]
    assert abs(par["lambda_min_m"] / truth - 1) < FREQUENCY_AGREEMENT
    assert par["model_lambda_min_m"] == pytest.approx(model)
    assert par["cutoff_slope"] is None or par["cutoff_slope"] >= 6.0


def test_wheel_lines_share_one_diameter_and_move_with_speed():
    """A speed-scaled narrow effect: one out-of-round front wheel (1 mm run-out) at 15 and 23 km/h.
    Shared: the orders and one wheel diameter D, the fundamental v_r/(πD) per ride; no fixed mode."""
    rs = one_scooter_rides(31, (15.0, 23.0), ("A", "A"), runout_m=1e-3)
    j = diagnose_rides([r.run for r in rs], rs[0].config.replace(lambda_min_m=0.02)).to_dict()
    lines = next(f for f in j["findings"] if f["cause"] == "periodic_excitation")
    D = next(e for e in j["extensions"] if e["cause"] == "periodic_excitation")["parameters"]["wheel_diameter_effective_m"]
    assert abs(D / rs[0].truth[0]["wheel_diameter_m"] - 1) < FREQUENCY_AGREEMENT
    for f, r in zip(lines["frequency_hz_per_ride"], rs):
        assert abs(f / r.truth[0]["frequency_hz"] - 1) < FREQUENCY_AGREEMENT
    assert lines["speed_scaled"] and "unmodelled_mode" not in [f["cause"] for f in j["findings"]]


def test_cause_of_one_ride_only_is_not_shared(rides, tmp_path):
    """Ride 3 has no mode: a mode found in ride 1 alone must lower ride 3's misfit to be shared."""
    from freqscoot.measured import read_run

    j = diagnose_rides([read_run(rides[0]), read_run(rides[2])], names=["with", "without"]).to_dict()
    assert "unmodelled_mode" in [f["cause"] for f in j["rides"][0]["alone"]["findings"]]
    assert "unmodelled_mode" not in [f["cause"] for f in j["rides"][1]["alone"]["findings"]]
    assert "unmodelled_mode" not in [f["cause"] for f in j["findings"]]
    ns = next(n for n in j["not_shared"] if n["cause"] == "unmodelled_mode")
    assert ns["rides"] == [0] and ns["evidence"]["held_out_delta_chi2"] <= 0
    # Indices count from 0 in the JSON; the reason names the ride, so neither numbering is read into it.
    assert ns["rides_not_improved"] == [1] and "without" in ns["reason"], ns["reason"]


def test_one_run_output_unchanged(rides, tmp_path):
    out = tmp_path / "one.json"
    args = _parse([str(rides[0]), "--json", str(out)])
    args.func(args)
    assert set(json.loads(out.read_text())) == ONE_RUN_KEYS


def _bad_inputs(rides, tmp):
    missing = tmp / "missing.csv"
    # A ride with a channel less.
    lines = rides[2].read_text().splitlines()
    head = lines[0].split(",")
    keep = [i for i, h in enumerate(head) if h != "handlebar"]
    fewer = tmp / "fewer.csv"
    fewer.write_text("\n".join(",".join(r.split(",")[i] for i in keep) for r in lines) + "\n")
    fewer.with_suffix(".toml").write_text(rides[2].with_suffix(".toml").read_text())
    # A ride without speed.
    nospeed = tmp / "nospeed.csv"
    nospeed.write_text(rides[2].read_text())
    nospeed.with_suffix(".toml").write_text("\n".join(ln for ln in rides[2].with_suffix(".toml").read_text().splitlines()
                                                      if not ln.startswith("speed_kmh")) + "\n")
    return {"path": missing, "channels": fewer, "speed_kmh": nospeed}


@pytest.mark.parametrize("field", ["path", "channels", "speed_kmh", "--meta", "RUN"])
def test_bad_input_one_line_exit_2(rides, tmp_path, capsys, field):
    bad = _bad_inputs(rides, tmp_path)
    out = str(tmp_path / "o.json")
    if field == "--meta":
        argv = [str(rides[0]), str(rides[1]), "--meta", str(rides[0].with_suffix(".toml")), "--json", out]
    elif field == "RUN":
        argv = [str(rides[0]), str(rides[0]), "--json", out]
    else:
        argv = [str(rides[0]), str(bad[field]), "--json", out]
    with pytest.raises(FreqscootError) as exc:
        _parse(argv).func(_parse(argv))
    assert "\n" not in str(exc.value)
    if field != "speed_kmh":                    # the sidecar reader names the missing key in its message
        assert exc.value.field == field
    else:
        assert "speed_kmh" in str(exc.value)
    capsys.readouterr()
    assert main(["diagnose", *argv]) == 2
    lines = capsys.readouterr().err.splitlines()
    # One error line, after any progress lines ("freqscoot: reading ride 1 of 2 ..."), no traceback.
    assert lines[-1].startswith("freqscoot: error: ") and all(ln.endswith(" ...") for ln in lines[:-1])
    assert not any("Traceback" in ln for ln in lines)
    assert not (tmp_path / "o.json").exists()


def _ride(speed_m_s, *found):
    """A stand-in for a single-ride Diagnosis: (cause, parameters, evidence, frequency) per finding."""
    from types import SimpleNamespace

    return SimpleNamespace(findings=[{"cause": c, "frequency_hz": f, "evidence": ev} for c, _, ev, f in found],
                           extensions=[{"cause": c, "parameters": p} for c, p, _, _ in found],
                           state_before=SimpleNamespace(speed_m_s=speed_m_s))


def test_consistency_rules():
    from freqscoot.diagnosis.joint import consistency_table

    def mode(f):
        return ("unmodelled_mode", {"frequency_hz": f}, {}, f)

    def damping(path, value, iv):
        return ("damping_mismatch", {path: value, "model_value": 100.0}, {"parameter": path, "interval_95": iv}, 50.0)

    def lines(fw):
        return ("periodic_excitation", {"fundamental_hz": fw}, {}, fw)

    rows = {r["cause"]: r for r in consistency_table(
        [_ride(4.0, mode(66.0), damping("tires.damping_rear_Ns_m", 300.0, [200.0, 400.0]), lines(4.0 / (np.pi * 0.2))),
         _ride(6.0, mode(68.5), damping("tires.damping_rear_Ns_m", 450.0, [380.0, 600.0]), lines(6.0 / (np.pi * 0.2)))],
        ["a", "b"])}
    assert rows["unmodelled_mode"]["agree"] is True                       # 66 vs 68.5 Hz: within 5 % of the median
    assert rows["damping_mismatch"]["agree"] is True                      # intervals overlap (380-400)
    # Lines at different speeds agree through the speed-normalised D = v/(π f_w), not the frequency.
    assert rows["periodic_excitation"]["quantity"] == "wheel_diameter_effective_m"
    assert rows["periodic_excitation"]["agree"] is True
    rows = {r["cause"]: r for r in consistency_table(
        [_ride(4.0, mode(60.0), damping("tires.damping_rear_Ns_m", 300.0, [200.0, 350.0])),
         _ride(6.0, mode(70.0), damping("tires.damping_rear_Ns_m", 450.0, [380.0, 600.0])), _ride(5.0)], ["a", "b", "c"])}
    assert rows["unmodelled_mode"]["agree"] is False and rows["damping_mismatch"]["agree"] is False
    assert [p["found"] for p in rows["unmodelled_mode"]["rides"]] == [True, True, False]
    rows = consistency_table([_ride(4.0, damping("tires.damping_rear_Ns_m", 300.0, None)),
                              _ride(6.0, damping("rider.ankle_damping_Nms_rad", 60.0, None))], ["a", "b"])
    assert rows[0]["quantity"] == "mixed" and rows[0]["agree"] is False


def test_low_band_corners_agree_by_their_intervals():
    # A corner the data barely fix (intervals from ~1 Hz to the 4 Hz top) agrees across rides by its
    # 95 % profile interval, not by the 5 % rule its point estimates (2.0 vs 3.0 Hz) would fail.
    from freqscoot.diagnosis.joint import consistency_table

    def low(fc, iv):
        return ("rider_input", {"level_m2_s4_per_hz": {"handlebar": 1e-2}, "corner_hz": {"handlebar": fc}},
                {"corner_interval_95_hz": {"handlebar": iv}}, fc)

    row = consistency_table([_ride(5.0, low(2.0, [0.9, 4.0])), _ride(6.0, low(3.0, [1.2, 4.0]))], ["a", "b"])[0]
    assert row["rule"] == "95 % intervals overlap" and row["agree"] is True
    row = consistency_table([_ride(5.0, low(1.0, [0.8, 1.2])), _ride(6.0, low(3.0, [2.5, 3.6]))], ["a", "b"])[0]
    assert row["agree"] is False
    # Without intervals (an older diagnosis) the 5 % rule applies.
    row = consistency_table([_ride(5.0, ("rider_input", {}, {}, 2.0)), _ride(6.0, ("rider_input", {}, {}, 3.0))],
                            ["a", "b"])[0]
    assert row["rule"] == "within 5% of the median" and row["agree"] is False


def test_joint_text_names_each_rides_parameter_where_they_differ():
    # Rides calibrating different parameters for one cause: each value with its name and unit,
    # not "mixed = 3.597, 491.3" beside a rule that compares them (a scale factor with N·s/m).
    from freqscoot.diagnosis.joint import consistency_table, joint_text

    def damping(path, value):
        return ("damping_mismatch", {path: value, "model_value": 1.0}, {"parameter": path, "interval_95": None}, 40.0)

    rows = consistency_table([_ride(4.0, damping("rider.deck_damping_scale", 3.597)),
                              _ride(6.0, damping("tires.damping_rear_Ns_m", 491.3))], ["a", "b"])
    ride = {"run": "a.csv", "operating_point": {"speed_kmh": 12.0}, "road": {"class": "B"},
            "error_db": {"before": 5.0, "after": 3.0}, "alone": {"error_db": {"after": 3.0}}}
    text = joint_text({"rides": [ride, {**ride, "run": "b.csv"}], "error_db": {"before": 5.0, "after": 3.0},
                       "gain_db": 2.0, "config": "paper-2.5bar-23kmh", "findings": [], "extensions": [],
                       "not_shared": [], "consistency": rows})
    line = " ".join(text.split("Consistency of the rides' own fits:")[1].split())
    assert "rider.deck_damping_scale 3.597 -" in line and "tires.damping_rear_Ns_m 491.3 N·s/m" in line
    assert "not comparable" in line and "mixed =" not in line and "DISAGREE" not in line


def test_a_rides_drop_within_rounding_is_no_drop():
    # "A shared extension must lower the misfit of every ride": a drop of a few ulps of a ride's
    # misfit (an extension that leaves that ride's model as it was) is not one (acceptance's
    # HOLDOUT_ROUNDING, as the split-half check); a drop of one independent bin's worth is.
    from types import SimpleNamespace

    from freqscoot.diagnosis.joint import _score

    ctx = SimpleNamespace(chi2=lambda s: s.chi, n_eff=200.0)
    before = [SimpleNamespace(chi=1.0e3), SimpleNamespace(chi=1.0e3)]
    after = [SimpleNamespace(chi=1.0e3 - 4.5e-13), SimpleNamespace(chi=1.0e3 - 1.0)]
    sc = _score([ctx, ctx], before, (after, {}, 1, None), {1})
    assert sc["delta_chi2_per_ride"] == [0.0, 1.0]


def test_a_shared_calibration_is_found_alone_only_on_its_own_parameter():
    """Rides that named the cause on another of its parameters are listed apart, not counted as
    finding the shared one (the 22 public rides: "damping_mismatch ... found alone in N rides"
    counted rides whose own damping finding was another element's)."""
    from freqscoot.diagnosis.joint import found_alone, other_parameter_clause

    alone = {0: {"tires.damping_rear_Ns_m": 300.0, "model_value": 100.0},
             2: {"tires.damping_front_Ns_m": 150.0, "model_value": 100.0},
             3: {"tires.damping_rear_Ns_m": 280.0, "model_value": 100.0}}
    shared = {"tires.damping_rear_Ns_m": 290.0, "model_value": 100.0}
    assert found_alone("damping_mismatch", shared, alone) == ([0, 3], [2])
    fd = {"cause": "damping_mismatch", "rides_found_other_parameter": [2]}
    assert other_parameter_clause(fd, lambda r: ", ".join(str(i + 1) for i in r)) == \
        " (on another parameter of damping_mismatch in rides 3)"
    assert other_parameter_clause({"cause": "road_cutoff"}, str) == ""
    # a cause with one parameter set: every ride that found it
    assert found_alone("road_cutoff", {"lambda_min_m": 0.05}, {1: {"lambda_min_m": 0.04}, 4: {}}) == ([1, 4], [])


def test_a_road_end_above_a_ride_s_band_has_no_frequency_in_the_consistency_table():
    # A ride whose data hold road content through its band reports the model's own cut-off as the
    # finding's frequency (63.89 Hz beside a λ_min of 0.0525 m, whose v/λ_min is 122 Hz at 23 km/h).
    from freqscoot.diagnosis.joint import consistency_table

    def cut(lam, f, data_hz):
        return ("road_cutoff", {"lambda_min_m": lam}, {"data_cutoff_hz": data_hz}, f)

    (row,) = consistency_table([_ride(6.39, cut(0.0525, 63.89, None)), _ride(4.17, cut(0.05, 83.4, 83.4))], ["a", "b"])
    assert [p["frequency_hz"] for p in row["rides"]] == [None, 83.4]
    assert [p["value"] for p in row["rides"]] == [0.0525, 0.05]


def test_a_mixed_consistency_row_gives_every_value_its_unit():
    # "contact_length_front_m 0.07336 , patch_sigma_m 0.02086": the fitted quantities that are no
    # configuration path had no unit.
    from freqscoot.diagnosis.joint import _unit_of

    assert [_unit_of(q) for q in ("contact_length_front_m", "patch_sigma_m", "corner_hz", "level_m2_s4_per_hz",
                                  "tires.damping_rear_Ns_m", "tires.stiffness_scale_front")] == \
        ["m", "m", "Hz", "(m/s²)²/Hz", "N·s/m", "-"]
