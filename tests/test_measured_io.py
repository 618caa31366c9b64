"""Reading runs: CSV / MATLAB / TDMS data with a TOML sidecar, mapping, units, errors."""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from scipy.io import savemat

from freqscoot.errors import FreqscootError
from freqscoot.measured import LOCATIONS, STANDARD_GRAVITY, MeasuredRun, read_run

FS = 1000.0  # [Hz]
N = 4000  # 4 s

SIM_META = {
    "speed_kmh": 15.0,
    "tire_pressure_bar": 2.0,
    "rider_mass_kg": 75.0,
    "sample_rate_hz": FS,
    "case": "baseline",
    "road_class": "B",
    "lambda_min_m": 0.05,
    "seed": 42,
}


def accelerations(n: int = N, seed: int = 0, names=LOCATIONS) -> dict[str, np.ndarray]:
    """Zero-mean seeded noise per channel [m/s^2] (ride accelerations have no mean)."""
    x = np.random.default_rng(seed).standard_normal((len(names), n))
    return dict(zip(names, x - x.mean(axis=1, keepdims=True)))


def write_run(
    directory: Path,
    columns: dict[str, np.ndarray],
    meta: dict | None = SIM_META,
    *,
    name: str = "RUN",
    time_fmt: str = "%.6f",
) -> Path:
    """Write ``name.csv`` (+ ``name.toml`` unless ``meta`` is None) and return the CSV path.

    The time column (if any) is printed with ``time_fmt``, channels with 9 significant
    digits, as a simulator or a logger would.
    """
    path = directory / f"{name}.csv"
    fmts = [time_fmt if c in ("time_s", "time", "t") else "%.9g" for c in columns]
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",", fmt=fmts,
               header=",".join(columns), comments="")
    if meta is not None:
        path.with_suffix(".toml").write_text(tomli_w.dumps(meta))
    return path


def sim_columns(n: int = N, fs: float = FS, seed: int = 0) -> dict[str, np.ndarray]:
    return {"time_s": np.arange(n) / fs, **accelerations(n, seed)}


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# --- the simulator's output is a valid run -------------------------------------------


def test_simulate_output_is_a_valid_run(tmp_path):
    cols = sim_columns()
    run = read_run(write_run(tmp_path, cols))
    assert isinstance(run, MeasuredRun)
    assert run.locations == LOCATIONS
    assert run.sample_rate_hz == FS and run.n_samples == N and run.duration_s == pytest.approx(4.0)
    for loc in LOCATIONS:
        np.testing.assert_allclose(run.channels[loc], cols[loc], atol=1e-8)
    np.testing.assert_allclose(run.time_s, cols["time_s"], atol=1e-6)
    assert (run.speed_kmh, run.tire_pressure_bar, run.rider_mass_kg) == (15.0, 2.0, 75.0)
    assert run.metadata["case"] == "baseline" and run.metadata["seed"] == 42
    assert run.source == {"data": tmp_path / "RUN.csv", "meta": tmp_path / "RUN.toml"}
    assert run.notes == ()


def test_arrays_are_read_only(tmp_path):
    run = read_run(write_run(tmp_path, sim_columns()))
    with pytest.raises(ValueError):
        run.channels["deck"][0] = 1.0
    with pytest.raises(ValueError):
        run.time_s[0] = 1.0


# --- input files are never modified ---------------------------------------------------


def _csv_run(tmp_path):
    return write_run(tmp_path, {**sim_columns(), "temp_c": np.full(N, 21.0)})


def _mat_run(tmp_path):
    path = tmp_path / "RUN.mat"
    savemat(path, {"time_s": np.arange(N) / FS, **accelerations(), "label": "ride 1"})
    path.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META))
    return path


def _tdms_run(tmp_path, *, with_time=True):
    nptdms = pytest.importorskip("nptdms")
    path = tmp_path / "RUN.tdms"
    chans = [nptdms.ChannelObject("accel", k, v, properties={"wf_increment": 1 / FS}) for k, v in accelerations().items()]
    if with_time:
        chans.append(nptdms.ChannelObject("accel", "time_s", np.arange(N) / FS))
    with nptdms.TdmsWriter(path) as writer:
        writer.write_segment([nptdms.GroupObject("accel"), *chans])
    path.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META))
    return path


@pytest.mark.parametrize("make", [_csv_run, _mat_run, _tdms_run], ids=["csv", "mat", "tdms"])
def test_input_files_are_never_modified(tmp_path, make):
    data = make(tmp_path)
    meta = data.with_suffix(".toml")
    before = (digest(data), digest(meta))
    run = read_run(data)
    assert (digest(data), digest(meta)) == before
    assert set(run.channels) == set(LOCATIONS)


# --- other formats --------------------------------------------------------------------


def test_mat_run_matches_csv_run(tmp_path):
    run = read_run(_mat_run(tmp_path))
    np.testing.assert_allclose(run.channels["deck"], accelerations()["deck"], atol=1e-12)
    assert any("label" in note and "MATLAB" in note for note in run.notes)


def test_mat_with_channel_map(tmp_path):
    path = tmp_path / "ride.mat"
    acc = accelerations(names=("az_deck", "az_bar"))
    savemat(path, {"t": (np.arange(N) / FS)[:, None], **{k: v[None, :] for k, v in acc.items()}})
    meta = tmp_path / "conditions.toml"
    meta.write_text(tomli_w.dumps({**SIM_META, "units": "g", "channels": {"az_deck": "deck", "az_bar": "handlebar"}}))
    run = read_run(path, meta=meta)
    assert run.locations == ("deck", "handlebar")
    np.testing.assert_allclose(run.channels["handlebar"], STANDARD_GRAVITY * acc["az_bar"], atol=1e-12)


def test_tdms_with_time_channel(tmp_path):
    run = read_run(_tdms_run(tmp_path))
    assert run.sample_rate_hz == FS
    np.testing.assert_allclose(run.channels["rear_hub"], accelerations()["rear_hub"], atol=1e-12)


def test_tdms_time_from_wf_increment(tmp_path):
    run = read_run(_tdms_run(tmp_path, with_time=False))
    assert run.sample_rate_hz == pytest.approx(FS)
    assert any("wf_increment" in note for note in run.notes)


def test_tdms_without_nptdms_says_how_to_install(tmp_path, monkeypatch):
    path = tmp_path / "RUN.tdms"
    path.write_bytes(b"TDSm")
    path.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META))
    monkeypatch.setitem(sys.modules, "nptdms", None)  # makes `import nptdms` fail
    with pytest.raises(ImportError, match=r"needs the optional package npTDMS.*pip install 'freqscoot\[tdms\]'") as err:
        read_run(path)
    assert isinstance(err.value, FreqscootError) and err.value.value == str(path)


# --- sidecar: location, required keys ---------------------------------------------------


def test_meta_override(tmp_path):
    data = write_run(tmp_path, sim_columns(), meta=None)
    other = tmp_path / "elsewhere.toml"
    other.write_text(tomli_w.dumps({**SIM_META, "speed_kmh": 20.0}))
    run = read_run(data, meta=other)
    assert run.speed_kmh == 20.0 and run.source["meta"] == other


def test_missing_sidecar(tmp_path):
    with pytest.raises(FreqscootError, match="sidecar TOML not found") as err:
        read_run(write_run(tmp_path, sim_columns(), meta=None))
    assert err.value.field == "meta"


@pytest.mark.parametrize("typo,meant", [("unit", "units"), ("sample_rate", "sample_rate_hz"), ("speed_kph", "speed_kmh")])
def test_misspelt_sidecar_key_is_named(tmp_path, typo, meant):
    # Misspelt in place of the key it stands for (if both are there, the other is metadata).
    meta = {k: v for k, v in SIM_META.items() if k != meant}
    meta[typo] = "g" if typo == "unit" else float(SIM_META.get(meant, 1000.0))
    with pytest.raises(FreqscootError, match=f"did you mean '{meant}'") as err:
        read_run(write_run(tmp_path, sim_columns(), meta))
    assert err.value.field == typo


def test_other_sidecar_keys_are_kept(tmp_path):
    run = read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "case": "x", "seed": 3, "road_class": "B"}))
    assert run.metadata["seed"] == 3 and run.metadata["road_class"] == "B"


def test_invalid_toml(tmp_path):
    data = write_run(tmp_path, sim_columns(), meta=None)
    data.with_suffix(".toml").write_text("speed_kmh = = 3\n")
    with pytest.raises(FreqscootError, match="invalid TOML") as err:
        read_run(data)
    assert "\n" not in str(err.value) and "in quotes" not in str(err.value)


@pytest.mark.parametrize("key", ["AccX [m/s^2]", "Acceleration x (m/s^2)", "Acc X"])
def test_a_column_name_written_as_a_bare_key_is_said_to_need_quotes(tmp_path, key):
    # A header name with spaces or brackets, unquoted, read "invalid TOML (Expected '=' after a key in a
    # key/value pair (at line 5, column 6))": right, but not what to write.
    data = write_run(tmp_path, sim_columns(), meta=None)
    data.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META) + f'[channels]\n{key} = "deck"\n')
    with pytest.raises(FreqscootError, match="invalid TOML") as err:
        read_run(data)
    assert f'write it in quotes: "{key}" = "deck"' in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("key", ["speed_kmh", "tire_pressure_bar", "rider_mass_kg"])
def test_missing_required_key_is_named(tmp_path, key):
    meta = {k: v for k, v in SIM_META.items() if k != key}
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), meta))
    assert err.value.field == key
    assert "missing" in str(err.value) and "\n" not in str(err.value)
    # Not "speed_kmh = None: ...": the key is absent, and the message says what to give.
    unit = {"speed_kmh": "km/h", "tire_pressure_bar": "bar", "rider_mass_kg": "kg"}[key]
    assert str(err.value).startswith(f"{key}: missing from sidecar ") and "None" not in str(err.value)
    assert f"] {unit}" in str(err.value)


@pytest.mark.parametrize("value", [-1.0, 0.0, "fast", True])
def test_bad_required_value(tmp_path, value):
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "speed_kmh": value}))
    assert err.value.field == "speed_kmh"


@pytest.mark.parametrize("value", [0, 10.0, 1000.0])
def test_rider_mass_out_of_range_gives_the_whole_range(tmp_path, value):
    # 0 and 1000 name the same allowed range (config.SCHEMA: (20, 200] kg), not just "> 0" for 0.
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "rider_mass_kg": value}))
    assert err.value.field == "rider_mass_kg" and err.value.allowed == "must be within (20, 200] kg"


def test_bad_sample_rate_value(tmp_path):
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "sample_rate_hz": -5}))
    assert err.value.field == "sample_rate_hz"


# --- channel mapping ----------------------------------------------------------------------


def mapped_columns():
    acc = accelerations(names=("acc_z", "bar_z", "gps_speed"))
    return {"time_s": np.arange(N) / FS, **acc}


def test_channel_map_and_unmapped_note(tmp_path):
    cols = mapped_columns()
    meta = {**SIM_META, "channels": {"acc_z": "deck", "bar_z": "handlebar"}}
    run = read_run(write_run(tmp_path, cols, meta))
    assert run.locations == ("deck", "handlebar")
    np.testing.assert_allclose(run.channels["deck"], cols["acc_z"], atol=1e-8)
    assert any("'gps_speed'" in note and "not mapped" in note for note in run.notes)


def test_without_channel_table_location_columns_map_to_themselves(tmp_path):
    cols = {"time_s": np.arange(N) / FS, **accelerations(names=("deck", "other"))}
    run = read_run(write_run(tmp_path, cols))
    assert run.locations == ("deck",)
    assert any("'other'" in note for note in run.notes)


@pytest.mark.parametrize("name, location", [("handlbar", "handlebar"), ("Deck", "deck"), ("front-hub", "front_hub")])
def test_without_channel_table_a_misspelt_location_column_is_refused(tmp_path, name, location):
    """Ignoring it with a note would diagnose one channel fewer than the user recorded."""
    cols = {"time_s": np.arange(N) / FS, **accelerations(names=("rear_hub", name))}
    with pytest.raises(FreqscootError, match=f"did you mean '{location}'") as err:
        read_run(write_run(tmp_path, cols))
    assert err.value.field == "channels" and err.value.value == name


def test_unknown_location_lists_allowed(tmp_path):
    meta = {**SIM_META, "channels": {"acc_z": "seat"}}
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, mapped_columns(), meta))
    assert err.value.field == "channels.acc_z"
    assert all(loc in str(err.value) for loc in LOCATIONS)


def test_mapped_column_missing_from_csv(tmp_path):
    meta = {**SIM_META, "channels": {"acc_x": "deck"}}
    with pytest.raises(FreqscootError, match="'acc_x' not in RUN.csv") as err:
        read_run(write_run(tmp_path, mapped_columns(), meta))
    assert err.value.field == "channels.acc_x"


def test_location_mapped_twice_is_a_multiaxis_sensor_needing_gravity(tmp_path):
    # Two columns on one location form one multi-axis sensor (issue #9); zero-mean axes carry
    # no gravity, so the up direction must be given.
    meta = {**SIM_META, "channels": {"acc_z": "deck", "bar_z": "deck"}}
    with pytest.raises(FreqscootError, match=r"gravity removed.*\[orientation\] deck") as err:
        read_run(write_run(tmp_path, mapped_columns(), meta))
    assert err.value.field == "orientation.deck"


def test_no_channel_at_all(tmp_path):
    with pytest.raises(FreqscootError, match="no accelerometer channel") as err:
        read_run(write_run(tmp_path, mapped_columns()))
    assert err.value.field == "channels"


def test_time_column_cannot_be_a_channel(tmp_path):
    meta = {**SIM_META, "channels": {"time_s": "deck"}}
    with pytest.raises(FreqscootError, match="time column"):
        read_run(write_run(tmp_path, mapped_columns(), meta))


# --- units ------------------------------------------------------------------------------------


def test_global_g_units(tmp_path):
    acc = accelerations()
    cols = {"time_s": np.arange(N) / FS, **{k: v / STANDARD_GRAVITY for k, v in acc.items()}}
    run = read_run(write_run(tmp_path, cols, {**SIM_META, "units": "g"}))
    for loc in LOCATIONS:
        np.testing.assert_allclose(run.channels[loc], acc[loc], atol=1e-7)
    assert any("converted from g" in note and "9.80665" in note for note in run.notes)


def test_per_channel_units_by_column_location_and_default(tmp_path):
    acc = accelerations(names=("acc_z", "bar_z", "front", "rear"))
    cols = {"time_s": np.arange(N) / FS, **acc}
    meta = {
        **SIM_META,
        "channels": {"acc_z": "deck", "bar_z": "handlebar", "front": "front_hub", "rear": "rear_hub"},
        "units": {"acc_z": "g", "handlebar": "m/s^2", "default": "g"},
    }
    run = read_run(write_run(tmp_path, cols, meta))
    g = STANDARD_GRAVITY
    np.testing.assert_allclose(run.channels["deck"], g * acc["acc_z"], atol=1e-7)
    np.testing.assert_allclose(run.channels["handlebar"], acc["bar_z"], atol=1e-7)
    np.testing.assert_allclose(run.channels["front_hub"], g * acc["front"], atol=1e-7)
    np.testing.assert_allclose(run.channels["rear_hub"], g * acc["rear"], atol=1e-7)


@pytest.mark.parametrize(
    ("units", "field"),
    [("ft/s2", "units"), (3, "units"), ({"deck": "Gal"}, "units.deck"), ({"nonexistent": "g"}, "units.nonexistent")],
)
def test_bad_units(tmp_path, units, field):
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "units": units}))
    assert err.value.field == field


def test_sidecar_units_accept_what_headers_accept(tmp_path):
    """One table of acceleration units serves the sidecar and the headers: every spelling the error
    lists is read (the error listed 'm/s2' and 'g' but the sidecar took 'm/s^2' too, and not 'ms^-2',
    which a header may carry)."""
    from freqscoot.measured.formats import ACCEL_UNITS

    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "units": "ft/s2"}))
    listed = str(err.value)
    ref = read_run(write_run(tmp_path, sim_columns(), SIM_META, name="REF"))
    for k, (spelling, factor) in enumerate(ACCEL_UNITS.items()):
        assert repr(spelling) in listed
        run = read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "units": spelling}, name=f"U{k}"))
        np.testing.assert_allclose(run.channels["deck"], factor * ref.channels["deck"], rtol=1e-9, atol=1e-12)


# --- time column ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["time", "t"])
def test_time_column_fallbacks(tmp_path, name):
    cols = {name: np.arange(N) / FS, **accelerations()}
    run = read_run(write_run(tmp_path, cols))
    assert run.sample_rate_hz == FS


def test_time_column_override(tmp_path):
    cols = {"stamp": np.arange(N) / FS, **accelerations()}
    run = read_run(write_run(tmp_path, cols, {**SIM_META, "time_column": "stamp"}))
    assert run.sample_rate_hz == FS and "stamp" not in run.channels


def test_time_column_override_missing(tmp_path):
    with pytest.raises(FreqscootError) as err:
        read_run(write_run(tmp_path, sim_columns(), {**SIM_META, "time_column": "stamp"}))
    assert err.value.field == "time_column"


def test_no_time_column_uses_sample_rate(tmp_path):
    run = read_run(write_run(tmp_path, accelerations()))
    assert run.sample_rate_hz == FS
    np.testing.assert_allclose(run.time_s, np.arange(N) / FS)
    assert any("no time column" in note for note in run.notes)


def test_no_time_column_and_no_sample_rate(tmp_path):
    meta = {k: v for k, v in SIM_META.items() if k != "sample_rate_hz"}
    with pytest.raises(FreqscootError, match="no time column") as err:
        read_run(write_run(tmp_path, accelerations(), meta))
    assert err.value.field == "time_column"


# --- file-level errors ----------------------------------------------------------------------------


def test_unsupported_format(tmp_path):
    path = tmp_path / "RUN.xlsx"
    path.write_bytes(b"")
    with pytest.raises(FreqscootError, match=r"\.csv, \.mat, \.tdms"):
        read_run(path)


def test_missing_data_file(tmp_path):
    with pytest.raises(FreqscootError, match="not found"):
        read_run(tmp_path / "nope.csv")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("time_s,deck\n", "no data rows"),
        ("time_s,deck,deck\n0,1,2\n0.001,2,3\n", "each column once"),
        # One row too long: said in the words of the uniform case (it read "cannot be read (ValueError: ...)").
        ("time_s,deck\n0,1\n0.001,2,3\n0.002,3\n", "rows have 2 to 3 values but the header names 2 columns$"),
        ("time_s,deck,handlebar\n0,1\n0.001,2\n", "header names 3"),
    ],
)
def test_malformed_csv(tmp_path, text, match):
    path = tmp_path / "RUN.csv"
    path.write_text(text)
    path.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META))
    with pytest.raises(FreqscootError, match=match) as err:
        read_run(path)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("extra, match", [
    (",7,8", r"CSV row at line 252 has 4 values but the header names 2 columns"),
    (",7", r"CSV data row 250 \(counted from 1, after the header, comments and blank lines\) has more values than the "
           r"2 columns the header names"),
])
def test_a_long_row_past_the_sampled_head_names_its_line(tmp_path, extra, match):
    # Past the 200 lines sniffed, it read "cannot be read (ParserError: Error tokenizing data. C error:
    # Expected 3 fields in line 252, saw 4)" -- the parser's count, one more than the header's (session 14).
    rows = [f"{k / 1000:g},{k % 7}" for k in range(300)]
    rows[249] += extra
    path = tmp_path / "RUN.csv"
    path.write_text("# logger\ntime_s,deck\n" + "\n".join(rows) + "\n")
    path.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META))
    with pytest.raises(FreqscootError, match=match) as err:
        read_run(path)
    assert "\n" not in str(err.value) and "fix or delete that row" in str(err.value)


def test_comments_and_bom_are_tolerated(tmp_path):
    path = write_run(tmp_path, sim_columns())
    path.write_bytes(b"\xef\xbb\xbf# logger v2\n" + path.read_bytes())
    assert read_run(path).locations == LOCATIONS


def test_blank_field_is_reported_as_missing_sample(tmp_path):
    path = write_run(tmp_path, sim_columns())
    lines = path.read_text().splitlines()
    fields = lines[11].split(",")
    fields[3] = ""  # deck, sample 10
    lines[11] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    run = read_run(path)   # issue #9: a gap, not a refusal
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert "first at sample 10" in gap and "deck" in gap


def test_resolution_check_on_read(tmp_path):
    path = write_run(tmp_path, sim_columns())
    with pytest.raises(FreqscootError, match="record too short") as err:
        read_run(path, resolution_hz=0.1)  # needs 16384 samples = 16.4 s
    assert err.value.field == "resolution_hz"
    assert read_run(path, resolution_hz=4.0).notes == ()
    # 1 Hz fits, but only 6 segments: noted, not rejected.
    (note,) = read_run(path, resolution_hz=1.0).notes
    assert "only 6 Welch segment(s)" in note


def test_real_simulate_output_reads_cleanly(tmp_path):
    # Contract with the core: `freqscoot simulate` writes a valid run, with nothing to note.
    cli = pytest.importorskip("freqscoot.cli")
    out = tmp_path / "RUN.csv"
    cli.main(["simulate", "--config", "paper-2.5bar-23kmh", "--duration", "20", "--fs", "500",
              "--seed", "1", "--out", str(out)])
    before = (digest(out), digest(out.with_suffix(".toml")))
    run = read_run(out, resolution_hz=0.5)
    assert (digest(out), digest(out.with_suffix(".toml"))) == before
    assert run.locations == LOCATIONS and run.sample_rate_hz == 500.0 and run.n_samples == 10_000
    assert run.notes == ()
    assert run.metadata["seed"] == 1 and run.speed_kmh == 23.0


def test_a_column_empty_in_every_row_is_named(tmp_path):
    # "0," in every row reads as one value and a trailing separator: the message said only that the
    # rows have 1 value for 2 columns; it now asks whether the last column is empty.
    from freqscoot.measured.formats import read_text_table

    p = tmp_path / "speed.csv"
    p.write_text("time_s,speed_kmh\n" + "".join(f"{k},\n" for k in range(20)))
    with pytest.raises(FreqscootError, match="is the column 'speed_kmh' empty in every row"):
        read_text_table(p, what="speed", field="--speed")


def test_a_declared_rate_off_the_clock_is_refused_with_a_fix_that_works(tmp_path):
    # A phone's nominal rate is not its clock's (200 Hz declared, 197.8 Hz recorded): the error says
    # what to do, and what it says is accepted.
    path = write_run(tmp_path, sim_columns(), {**SIM_META, "sample_rate_hz": FS * 1.015})
    with pytest.raises(FreqscootError) as err:
        read_run(path)
    assert err.value.field == "sample_rate_hz" and "leave" in str(err.value)
    meta = dict(SIM_META)
    del meta["sample_rate_hz"]
    assert read_run(write_run(tmp_path, sim_columns(), meta, name="NORATE")).sample_rate_hz == pytest.approx(FS)


def test_a_jittery_clock_off_its_declared_rate_is_refused_with_fixes_that_work(tmp_path):
    # The jittery-clock path (a phone's): the rate it suggests for --fs is accepted.
    cols = sim_columns()
    cols["time_s"] = cols["time_s"] + np.random.default_rng(1).uniform(-2e-4, 2e-4, N)
    path = write_run(tmp_path, cols, {**SIM_META, "sample_rate_hz": 1015.0})
    with pytest.raises(FreqscootError) as err:
        read_run(path)
    msg = str(err.value)
    assert err.value.field == "sample_rate_hz" and "leave it out" in msg
    fs = float(msg.split("give --fs ")[1].split()[0])
    assert read_run(path, fs=fs).sample_rate_hz == pytest.approx(fs)


@pytest.mark.parametrize("extra,needle", [
    ('units = "g"\n[units]\ntime_s = "s"\n', "'units' is both a value and the table [units] on line"),
    ("speed_kmh = 12.0\n", "speed_kmh is given twice (line"),
])
def test_a_key_given_twice_is_said_to_be(tmp_path, extra, needle):
    # It read "invalid TOML (Cannot overwrite a value (at line 10, column 7))" and nothing more; the
    # sidecar's comments offer both `units = "g"` and a [units] table.
    data = write_run(tmp_path, sim_columns(), meta=None)
    data.with_suffix(".toml").write_text(tomli_w.dumps(SIM_META) + extra)
    with pytest.raises(FreqscootError, match="invalid TOML") as err:
        read_run(data)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_an_empty_gnss_log_points_to_the_sidecar_speed(tmp_path):
    # A phone's GNSS log of a ride without a fix is a header alone; the ride reads with a speed_kmh.
    data = write_run(tmp_path, sim_columns())
    gnss = tmp_path / "S_GNSS.csv"
    gnss.write_text("TimestampGNSS [ns];Speed [m/s];\n")
    with pytest.raises(FreqscootError) as err:
        read_run(data, speed=gnss)
    assert err.value.field == "--speed" and "Give the speed as speed_kmh in the sidecar and leave --speed out" in str(err.value)
    assert read_run(data).speed_kmh == SIM_META["speed_kmh"]
