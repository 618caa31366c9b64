"""``freqscoot check``, ``[expect]`` tables, JUnit XML and ``freqscoot.testing.assert_design``."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import freqscoot as fs
from freqscoot.cli import main
from freqscoot.design.check import check_design, junit_xml
from freqscoot.design.expect import Band, parse_band, parse_expect_option, parse_expect_table
from freqscoot.errors import FreqscootError
from freqscoot.metrics import METRICS, metrics_json
from freqscoot.model.matching import mac_matrix
from freqscoot.testing import assert_design

CASE = "paper-2.5bar-23kmh"


@pytest.mark.parametrize("text, lo, hi", [("4.0:5.0", 4.0, 5.0), (":1.5", None, 1.5), ("45:", 45.0, None),
                                          (" 1e-3 : 2 ", 1e-3, 2.0), ((4, None), 4.0, None), ("3:3", 3.0, 3.0)])
def test_band_forms(text, lo, hi):
    b = parse_band("x", text)
    assert (b.lo, b.hi) == (lo, hi)
    inside = [v for v in (lo, hi) if v is not None]
    assert all(b.holds(v) for v in inside)                # closed at both ends
    if lo is not None:
        assert not b.holds(lo - 1e-9 * max(1.0, abs(lo)))
    if hi is not None:
        assert not b.holds(hi + 1e-9 * max(1.0, abs(hi)))
    assert not b.holds(math.nan)


@pytest.mark.parametrize("text", ["", ":", "4", "4:5:6", "a:5", "5:4", "nan:1", "1:inf", None, (None, None)])
def test_bad_bands_name_the_field(text):
    with pytest.raises(FreqscootError, match="^pitch"):
        parse_band("pitch", text)


def test_expect_option_and_nested_toml_table():
    assert parse_expect_option("deck.wk_rms=:1.5") == ("deck.wk_rms", Band(None, 1.5))
    with pytest.raises(FreqscootError, match="--expect"):
        parse_expect_option("pitch:4:5")
    # TOML reads deck.wk_rms = "…" as a nested table; both spellings give the dotted name.
    assert parse_expect_table({"pitch": "4:5", "deck": {"wk_rms": ":1.5"}, "front.dlc": ":0.2"}) == {
        "pitch": Band(4.0, 5.0), "deck.wk_rms": Band(None, 1.5), "front.dlc": Band(None, 0.2)}


def _case_with_expect(tmp_path, expect_toml: str, case=CASE):
    path = tmp_path / "design.toml"
    path.write_text(fs.load_config(case).to_toml() + "\n[expect]\n" + expect_toml)
    return path


def test_values_are_the_models_own(tmp_path):
    res = check_design(CASE, {"pitch": "4:5", "deck.wk_rms": ":10", "front.hub_rms": "0:", "mode.rear_wheel_hz": "1:"})
    got = {o.name: o.value for o in res.outcomes}
    ms = {m.label: m.frequency_hz for m in fs.modes(CASE)}
    doc = metrics_json(CASE)
    assert got["pitch"] == pytest.approx(ms["pitch"], rel=1e-12)
    assert got["deck.wk_rms"] == pytest.approx(doc["deck"]["wk_rms"], rel=1e-12)
    assert got["front.hub_rms"] == pytest.approx(doc["front"]["hub_rms"], rel=1e-12)
    assert {o.name: o.unit for o in res.outcomes}["deck.wk_rms"] == METRICS["deck.wk_rms"]
    assert res.passed


def test_every_metric_key_is_a_target():
    doc = metrics_json(CASE)
    names = set(METRICS) | {f"{g}.{k}" for g, d in doc.items() if g != "units" for k, v in d.items()
                            if isinstance(v, float)}
    # The enveloping contact lengths are NaN on the paper case's 'cutoff' road: a band on
    # them is bad input, not a failure.
    undefined = {n for n in METRICS if n.endswith("contact_length_m")}
    assert doc["operating_point"]["short_wavelength"] == "cutoff"
    res = check_design(CASE, {n: "-1e300:1e300" for n in names - undefined})
    assert {o.name for o in res.outcomes} == names - undefined and res.passed
    for n in undefined:
        with pytest.raises(FreqscootError, match="not defined"):
            check_design(CASE, {n: "0:1"})


def _partner(case, label, at):
    """The checked state's mode with the reference mode's shape (largest MAC) and the state's modes."""
    ref, state = fs.modes(case), fs.modes(fs.load_config(case).replace(**at))
    i = [m.label for m in ref].index(label)
    return state[int(np.argmax(mac_matrix(ref, state)[i]))], state


def test_mode_band_follows_the_shape_not_the_label():
    # At 60 kg the paper scooter's two 4.4-4.6 Hz rider modes mix near their veering: no mode
    # is labelled "pitch" any more. The band must judge the mode with the pitch shape.
    res = check_design(CASE, {"pitch": "4.0:5.0"}, at={"rider_mass_kg": 60.0})
    (o,) = res.outcomes
    partner, state = _partner(CASE, "pitch", {"rider_mass_kg": 60.0})
    assert partner.label != "pitch"                       # the premise: the label moved
    assert o.value == pytest.approx(partner.frequency_hz, rel=1e-12)
    assert f"now labelled {partner.label}" in o.detail
    assert res.operating_point["speed_kmh"] == 23.0 and res.at == {"rider_mass_kg": 60.0}
    # With a 40 kg rider the suspension case's two mixed rear modes swap labels: the band on
    # one label judges the mode of its shape, not the one that now carries the label.
    case, label, at = "design-suspension-isolation", "rear_wheel+rear_bounce", {"rider_mass_kg": 40.0}
    (o,) = check_design(case, {label: "1:1000"}, at=at).outcomes
    partner, state = _partner(case, label, at)
    same_label = [m for m in state if m.label == label]
    assert same_label and same_label[0] is not partner                # the premise: labels swapped
    assert o.value == pytest.approx(partner.frequency_hz, rel=1e-12)
    assert o.value != pytest.approx(same_label[0].frequency_hz, rel=1e-2)


def test_lost_mode_fails_instead_of_taking_the_next_one():
    # A 5 kg frame: the suspension case's second rear mode has no partner (MAC 0.08).
    res = check_design("design-suspension-isolation", {"rear_bounce+rear_wheel": "1:1000"}, at={"frame.mass_kg": 5.0})
    (o,) = res.outcomes
    assert not o.passed and math.isnan(o.value) and "MAC" in o.detail


def test_cli_exit_codes_and_one_line_per_expectation(capsys, tmp_path):
    args = ["check", "--config", CASE, "--expect", "pitch=4.0:5.0", "--expect", "front_wheel=19:23",
            "--expect", "rear_wheel=45:51"]
    assert main(args) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[:2] for line in out[:3]] == [["PASS", "pitch"], ["PASS", "front_wheel"], ["PASS", "rear_wheel"]]
    assert "3 of 3" in out[3] and "23 km/h" in out[3] and "class A" in out[3] and "λ_min = 0.1 m" in out[3]
    with pytest.raises(SystemExit) as exc:
        main(args + ["--expect", "deck.wk_rms=:1.5"])
    assert exc.value.code == 1
    out = capsys.readouterr().out.splitlines()
    assert out[3].startswith("FAIL  deck.wk_rms") and "band <= 1.5 m/s²" in out[3]
    for bad in (["--expect", "nonsense=1:2"], ["--expect", "pitch=5:4"], ["--expect", "deck.comfort=1:2"], [],
                ["--expect", "pitch=4:5", "--at", "rider_mass_kg=1e6"]):
        assert main(["check", "--config", CASE, *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("freqscoot: error: ")


def test_junit_xml_structure(tmp_path, capsys):
    out = tmp_path / "ci" / "check.xml"
    with pytest.raises(SystemExit):
        main(["check", "--config", CASE, "--expect", "pitch=4:5", "--expect", "deck.wk_rms=:1.5", "--junit", str(out)])
    root = ET.parse(out).getroot()
    assert root.tag == "testsuites" and root.get("failures") == "1"
    (suite,) = root.findall("testsuite")
    assert suite.get("tests") == "2" and suite.get("failures") == "1"
    cases = suite.findall("testcase")
    assert [c.get("name").split()[0] for c in cases] == ["pitch", "deck.wk_rms"]
    assert cases[0].find("failure") is None
    fail = cases[1].find("failure")
    assert fail is not None and fail.get("type") == "ExpectationNotMet" and "deck.wk_rms" in fail.get("message")
    props = {p.get("name"): p.get("value") for p in suite.find("properties")}
    assert props["road_class"] == "A"
    assert sorted(p.name for p in out.parent.iterdir()) == ["check.xml"]      # no temporary left


def test_expect_table_in_the_case_file(tmp_path, capsys):
    path = _case_with_expect(tmp_path, 'pitch = "4.0:5.0"\nrear_wheel = "45:51"\ndeck.wk_rms = ":1.5"\n')
    before = path.read_bytes()
    cfg = fs.load_config(path)
    assert fs.load_config(path).flat() == fs.load_config(CASE).flat()      # bands are not parameters
    res = check_design(cfg)
    assert [o.name for o in res.outcomes] == ["pitch", "rear_wheel", "deck.wk_rms"]
    assert [o.passed for o in res.outcomes] == [True, True, False]
    # The command line overrides a band of the same name.
    assert main(["check", "--config", str(path), "--expect", "deck.wk_rms=:2.0"]) == 0
    capsys.readouterr()
    assert path.read_bytes() == before
    # `config show` keeps the table, so its output is still a design file with its bands.
    assert main(["config", "show", str(path)]) == 0
    shown = tmp_path / "shown.toml"
    shown.write_text(capsys.readouterr().out)
    assert len(check_design(shown).outcomes) == 3


def test_bad_expect_table_fails_at_load(tmp_path):
    path = _case_with_expect(tmp_path, 'pitch = "five:six"\n')
    with pytest.raises(FreqscootError, match="expect.pitch"):
        fs.load_config(path)


def test_assert_design_names_each_failure():
    res = assert_design(CASE, pitch=(4, 5), front_wheel="19:23")
    assert res.passed
    with pytest.raises(AssertionError) as exc:
        assert_design(CASE, {"deck.wk_rms": (None, 1.5)}, pitch=(4, 5), rear_wheel=(45, 49))
    msg = str(exc.value)
    assert msg.startswith("2 of 3 design expectations not met")
    assert "FAIL  deck.wk_rms" in msg and "FAIL  rear_wheel" in msg and "pitch " not in msg.split("\n", 1)[1][:40]
    with pytest.raises(FreqscootError):
        assert_design(CASE, not_a_mode=(1, 2))


def test_junit_of_a_passing_check_has_no_failure():
    root = ET.fromstring(junit_xml(check_design(CASE, {"pitch": "4:5"})))
    assert root.find("testsuite").get("failures") == "0" and root.find(".//failure") is None


def test_shipped_ci_example_runs_as_written(tmp_path, monkeypatch, capsys):
    """docs/examples: the workflow's check step, run on the example design, passes."""
    import shlex
    from pathlib import Path

    import yaml

    examples = Path(__file__).resolve().parents[1] / "docs" / "examples"
    flow = yaml.safe_load((examples / "freqscoot-check.yml").read_text())
    steps = flow["jobs"]["design-check"]["steps"]
    (check,) = [s["run"] for s in steps if "freqscoot check" in s.get("run", "")]
    argv = shlex.split(check)
    assert argv[:2] == ["freqscoot", "check"] and "--junit" in argv
    # The workflow expects the design at designs/scooter-design.toml in the user's repository.
    (tmp_path / "designs").mkdir()
    (tmp_path / "designs" / "scooter-design.toml").write_bytes((examples / "scooter-design.toml").read_bytes())
    monkeypatch.chdir(tmp_path)
    assert main(argv[1:]) == 0
    n = len(check_design("designs/scooter-design.toml").outcomes)
    assert n >= 7 and capsys.readouterr().out.count("PASS  ") == n
    root = ET.parse(argv[argv.index("--junit") + 1]).getroot()
    assert root.get("failures") == "0" and int(root.get("tests")) == n


@pytest.mark.parametrize("at, needle", [
    ("rider_mas_kg=60", "--at = 'rider_mas_kg': unknown parameter path (did you mean 'rider_mass_kg'?)"),
    ("short_wavelength=envelope", "--at short_wavelength = 'envelope': must be 'enveloping' or 'cutoff'"),
    ("enveloping_pressure=flat", "--at enveloping_pressure = 'flat': must be one of parabolic, uniform"),
    ("road_class=Q", "--at road_class = 'Q': must be one of A, B, C, D, E, F, G, H"),
    ("rider_mass_kg=heavy", "--at rider_mass_kg = 'heavy': must be a number [kg]"),
])
def test_cli_at_errors_name_the_option_the_nearest_path_and_the_allowed_values(at, needle, capsys):
    assert main(["check", "--config", CASE, "--at", at, "--expect", "pitch=4:5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("freqscoot: error: " + needle)


@pytest.mark.parametrize("argv, needle", [
    (["--expect", "pitch=1:10", "--expect", "pitch=2:3"],
     "--expect = 'pitch=2:3': gives pitch a second band; give each name once"),
    (["--expect", "pitch=1:10", "--at", "speed_kmh=10", "--at", "speed_kmh=20"],
     "--at = 'speed_kmh=20': sets speed_kmh a second time; give each parameter once"),
])
def test_a_name_given_twice_is_refused_not_the_last_taken(argv, needle, capsys):
    # The last band / value won silently (session 14).
    assert main(["check", "--config", CASE, *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0] == "freqscoot: error: " + needle


def test_cli_at_takes_the_configurations_text_keys(capsys):
    """--at accepts the non-numeric keys a configuration file accepts (it said "must be a number"):
    the road model switch gives the same numbers as a file with that setting."""
    args = ["check", "--config", CASE, "--at", "short_wavelength=enveloping", "--at", "enveloping_pressure=uniform",
            "--at", "lambda_min_m=0.02", "--expect", "deck.wk_rms=0:"]
    assert main(args) == 0
    out = capsys.readouterr().out
    want = metrics_json(fs.load_config(CASE).replace(short_wavelength="enveloping", enveloping_pressure="uniform",
                                                         lambda_min_m=0.02))["deck"]["wk_rms"]
    assert f"{want:.4g}" in out and "tire enveloping" in out and "uniform pressure" in out


def test_a_misspelt_text_key_in_at_gets_the_nearest_key():
    """`--at` takes the configuration's text keys, so a misspelt one is suggested too and the error
    says text keys are allowed (it said "numeric parameters only")."""
    from freqscoot.design.cli import parse_at
    from freqscoot.errors import FreqscootError

    with pytest.raises(FreqscootError) as e:
        parse_at("short_wavelenght=enveloping")
    msg = str(e.value)
    assert e.value.field == "--at" and "did you mean 'short_wavelength'?" in msg and "text keys" in msg


@pytest.mark.parametrize("key", ["case", "description"])
def test_at_refuses_the_labels_of_a_configuration(key, capsys):
    """`--at case=x` was accepted and printed "with case = x": a label changes nothing the check
    judges, so it is refused, naming the key and what --at takes (session 15)."""
    assert main(["check", "--config", CASE, "--at", f"{key}=x", "--expect", "pitch=3:6"]) == 2
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert cap.out == "" and len(err) == 1 and "Traceback" not in cap.err
    assert err[0].startswith(f"freqscoot: error: --at = '{key}': is a label of the configuration")
    assert "road_class, short_wavelength, enveloping_pressure" in err[0]
    # The Python API refuses it as well (Config.replace takes labels).
    with pytest.raises(FreqscootError, match=f"^at = '{key}': is a label"):
        check_design(CASE, {"pitch": "3:6"}, at={key: "x"})


def test_an_unknown_at_key_no_longer_lists_the_labels():
    from freqscoot.design.cli import parse_at

    with pytest.raises(FreqscootError) as e:
        parse_at("descriptio=x")
    msg = str(e.value)
    assert "unknown parameter path" in msg and "description" not in msg.split(":", 1)[1]


def test_junit_output_must_be_xml_before_any_work(tmp_path, capsys, monkeypatch):
    # --junit wrote any name (a report as out.txt) after the whole check; now refused first, as the
    # other commands' outputs are (files.check_suffix).
    import freqscoot.design.check as check

    monkeypatch.setattr(check, "check_design", lambda *a, **k: pytest.fail("the check ran"))
    assert main(["check", "--config", CASE, "--expect", "pitch=4:5", "--junit", str(tmp_path / "out.txt")]) == 2
    assert capsys.readouterr().err.strip().endswith("out.txt': must end in .xml")
    assert not (tmp_path / "out.txt").exists()
