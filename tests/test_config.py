"""Configurations: shipped cases, contract keys, round trip, one-line errors."""

import json
import math

import pytest

import freqscoot
from freqscoot import CASES, FreqscootError, load_config
from freqscoot.config import SCHEMA, Config, is_optional, parameter_table

CONTRACT_KEYS = ("speed_kmh", "tire_pressure_bar", "rider_mass_kg", "wheelbase_m", "wheel_diameter_m",
                 "road_class", "lambda_min_m")


@pytest.mark.parametrize("case", CASES)
def test_cases_have_contract_keys_and_sources(case):
    cfg = load_config(case)
    for k in CONTRACT_KEYS:
        assert k in cfg
    assert cfg["case"] == case
    rows = parameter_table(cfg)
    # Every required parameter, plus the rider values derived from the rider's size.
    derived = cfg.derived()
    assert set(derived) == {"rider.pitch_inertia_kgm2", "rider.ankle_stiffness_Nm_rad"}
    assert len(rows) == sum(not is_optional(k) for k in SCHEMA) + len(derived) and all(src for *_x, src in rows)
    assert all(src.startswith("derived:") for path, _v, _u, src in rows if path in derived)


def test_paper_operating_points():
    a, b = load_config("paper-2.5bar-23kmh"), load_config("paper-1.5bar-17kmh")
    assert (a["tire_pressure_bar"], a["speed_kmh"], b["tire_pressure_bar"], b["speed_kmh"]) == (2.5, 23, 1.5, 17)
    assert a["road_class"] == b["road_class"] == "A" and a["lambda_min_m"] == 0.1


def test_toml_round_trip(tmp_path):
    cfg = load_config("paper-1.5bar-17kmh")
    p = tmp_path / "mine.toml"
    p.write_text(cfg.to_toml())
    assert load_config(p).to_dict() == cfg.to_dict()
    assert json.loads(cfg.to_json()) == cfg.to_dict()


def _write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("old,new,field", [
    ("mass_kg = 10.0", "mas_kg = 10.0", "frame.mas_kg"),
    ("speed_kmh = 23.0", "speed_kmh = 0.0", "speed_kmh"),
    ("speed_kmh = 23.0", "speed_kmh = -5.0", "speed_kmh"),
    ("speed_kmh = 23.0", "speed_kmh = nan", "speed_kmh"),
    ("tire_pressure_bar = 2.5", "tire_pressure_bar = 3.0", "tire_pressure_bar"),
    ("lambda_min_m = 0.1", "lambda_min_m = 200.0", "lambda_min_m"),
    ("rider_mass_kg = 80.0", 'rider_mass_kg = "heavy"', "rider_mass_kg"),
    ('road_class = "A"', 'road_class = "Z"', "road_class"),
])
def test_bad_values_name_the_field(tmp_path, old, new, field):
    text = load_config("paper-2.5bar-23kmh").to_toml()
    assert old in text
    with pytest.raises(FreqscootError) as err:
        load_config(_write(tmp_path, text.replace(old, new)))
    msg = str(err.value)
    assert msg.startswith(field) and "\n" not in msg


def test_misspelt_key_suggests_the_right_one(tmp_path):
    text = load_config("paper-2.5bar-23kmh").to_toml().replace("mass_kg = 10.0", "mas_kg = 10.0")
    with pytest.raises(FreqscootError, match="did you mean 'frame.mass_kg'"):
        load_config(_write(tmp_path, text))


def test_missing_key_and_bad_file(tmp_path):
    text = load_config("paper-2.5bar-23kmh").to_toml().replace("wheelbase_m = 0.8\n", "")
    with pytest.raises(FreqscootError, match="wheelbase_m"):
        load_config(_write(tmp_path, text))
    with pytest.raises(FreqscootError, match="not valid TOML"):
        load_config(_write(tmp_path, "speed_kmh = = 3"))
    with pytest.raises(FreqscootError, match="case name"):
        load_config("paper-3bar")


def test_replace_validates():
    cfg = load_config("paper-2.5bar-23kmh")
    assert cfg.replace(**{"frame.mass_kg": 12.0})["frame.mass_kg"] == 12.0
    with pytest.raises(FreqscootError, match="frame.mass_kg"):
        cfg.replace(**{"frame.mass_kg": -1.0})
    with pytest.raises(FreqscootError, match="unknown parameter path"):
        cfg.replace(**{"frame.nope": 1.0})
    with pytest.raises(FreqscootError, match=r"frame.mas_kg = 9: unknown parameter path \(did you mean 'frame.mass_kg'\?\)"):
        cfg.replace(**{"frame.mas_kg": 9})
    with pytest.raises(FreqscootError, match=r"unknown parameter path \(did you mean 'tire_pressure_bar'\?\)"):
        cfg.replace(tire_presure_bar=2.0)
    assert math.isclose(cfg["frame"]["mass_kg"], cfg["frame.mass_kg"])
    assert freqscoot.load_config(cfg) is cfg


def test_repr_of_a_changed_copy_says_it_is_no_longer_the_case(tmp_path):
    # Config.replace keeps the case key, so a changed design printed as Config('paper-2.5bar-23kmh'),
    # the same as the paper's own case.
    cfg = load_config("paper-2.5bar-23kmh")
    assert repr(cfg) == "Config('paper-2.5bar-23kmh')"
    mine = cfg.replace(rider_mass_kg=110.0, **{"tires.stiffness_scale_rear": 0.7})
    assert repr(mine) == "Config('paper-2.5bar-23kmh', modified: rider_mass_kg, tires.stiffness_scale_rear)"
    path = tmp_path / "mine.toml"
    path.write_text(mine.to_toml())
    assert repr(load_config(path)) == repr(mine)
    many = cfg.replace(speed_kmh=10.0, rider_mass_kg=70.0, road_class="B", lambda_min_m=0.05, wheelbase_m=0.85)
    assert repr(many) == ("Config('paper-2.5bar-23kmh', modified: lambda_min_m, rider_mass_kg, road_class, "
                          "speed_kmh and 1 more)")
    assert repr(cfg.replace(rider_mass_kg=80.0)) == "Config('paper-2.5bar-23kmh')"      # same values: the case


def test_a_changed_copy_saved_says_it_is_one():
    # A design saved from a changed copy of a paper case kept "Paper Figure 4: ... so the report
    # reproduces the figure" as its description (Jupyter newcomer note).
    import tomllib

    cfg = load_config("paper-2.5bar-23kmh")
    assert tomllib.loads(cfg.to_toml())["description"] == cfg["description"]          # the case as shipped
    saved = tomllib.loads(cfg.replace(rider_mass_kg=70.0).to_toml())
    assert saved["description"].startswith("changed copy of paper-2.5bar-23kmh (rider_mass_kg); the case: Paper")
    again = Config(saved).replace(rider_mass_kg=71.0)                                   # not said twice
    assert tomllib.loads(again.to_toml())["description"] == saved["description"]
    own = cfg.replace(rider_mass_kg=70.0, description="my light rider")                 # the user's own words stay
    assert tomllib.loads(own.to_toml())["description"] == "my light rider"


@pytest.mark.parametrize("text, field", [
    # freqscoot simulate's RUN.toml and a measured run's sidecar, given as --config: "sample_rate_hz =
    # 500.0: unknown key; see `freqscoot config show`" did not say that the file is another kind.
    ('case = "paper-2.5bar-23kmh"\nspeed_kmh = 23.0\nsample_rate_hz = 500.0\n', "sample_rate_hz"),
    ('tire_pressure_bar = 2.5\nrider_mass_kg = 75.0\ntime_column = "t"\n[channels]\nAccX = "deck"\n', "time_column"),
])
def test_a_runs_sidecar_given_as_a_configuration_is_said_to_be_one(tmp_path, text, field):
    path = tmp_path / "RUN.toml"
    path.write_text(text)
    with pytest.raises(FreqscootError, match="a key of a run's sidecar, which goes with its run as --meta") as err:
        load_config(path)
    assert err.value.field == field and "--meta" in str(err.value) and "\n" not in str(err.value)


def test_parameter_table_says_which_values_are_not_the_cases():
    # calibrate --run's NEW.toml keeps its case's key; the report's parameter page gave a fitted
    # frame.pitch_inertia_kgm2 = 0.562 the case's source, "calibrated to the paper's modes", and a
    # rider_mass_kg = 75 "assumption: 80 kg, average adult".
    base = load_config("paper-2.5bar-23kmh")
    cfg = base.replace(**{"frame.pitch_inertia_kgm2": 0.5617765935339845, "rider_mass_kg": 75.0})
    rows = {path: src for path, _v, _u, src in parameter_table(cfg)}
    same = {path: src for path, _v, _u, src in parameter_table(base)}
    assert rows["frame.pitch_inertia_kgm2"] == ("changed from paper-2.5bar-23kmh's 1.11; there: "
                                                + same["frame.pitch_inertia_kgm2"])
    assert rows["rider_mass_kg"].startswith("changed from paper-2.5bar-23kmh's 80; there: assumption: 80 kg")
    assert all(rows[p] == same[p] for p in rows if p not in ("frame.pitch_inertia_kgm2", "rider_mass_kg")
               and not rows[p].startswith("derived:"))
