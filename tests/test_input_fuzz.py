"""Regression tests from the input fuzz campaign (session 12): odd files as phones, IMU loggers
and lab DAQs write them must end in one clear :class:`FreqscootError` line (field, value,
allowed), never a traceback, and never in a silently wrong reading."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomli_w

from freqscoot.errors import FreqscootError
from freqscoot.measured import read_run

FS = 400.0       # [Hz]
N = 4000         # 10 s
OP = {"speed_kmh": 20.0, "tire_pressure_bar": 2.5, "rider_mass_kg": 80.0}


def triaxial_columns(n: int = N, seed: int = 0) -> dict[str, np.ndarray]:
    """A tilted triaxial sensor with gravity (seeded noise + 9.81 m/s² mostly on z)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / FS
    g = np.array([0.5, 1.0, 9.74])
    return {"time_s": t, **{f"a{k}": g[i] + rng.standard_normal(n) for i, k in enumerate("xyz")},
            "a_abs": np.full(n, 9.81) + rng.standard_normal(n)}


def write(directory: Path, columns: dict, meta: dict, name: str = "RUN") -> Path:
    path = directory / f"{name}.csv"
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",", fmt="%.9g",
               header=",".join(columns), comments="")
    path.with_suffix(".toml").write_text(tomli_w.dumps(meta))
    return path


def one_line(err) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


# --- triaxial sensors ---------------------------------------------------------------------------

def test_four_columns_on_one_location_are_refused_naming_the_fourth(tmp_path):
    # phyphox's export has a fourth "Absolute acceleration" column; mapped to the deck too it
    # crashed in the levelled frame's cross product ("dimension must be 2 or 3").
    meta = {**OP, "channels": {"ax": "deck", "ay": "deck", "az": "deck", "a_abs": "deck"}}
    with pytest.raises(FreqscootError, match="a location takes one column, or the two or three axes") as err:
        read_run(write(tmp_path, triaxial_columns(), meta))
    assert err.value.field == "channels.a_abs" and "'a_abs'" in one_line(err)


@pytest.mark.parametrize("orientation", [["a", "b", "c"], [True, False, True], [{"x": 1}, 0.0, 1.0]])
def test_non_numeric_orientation_is_one_line(tmp_path, orientation):
    # A TOML list of strings crashed with "could not convert string to float: 'a'".
    meta = {**OP, "channels": {"ax": "deck", "ay": "deck", "az": "deck"}, "orientation": {"deck": orientation}}
    with pytest.raises(FreqscootError, match="must be 3 finite numbers") as err:
        read_run(write(tmp_path, triaxial_columns(), meta))
    assert err.value.field == "orientation.deck"


def test_orientation_value_reads_as_given(tmp_path):
    # The value was printed as [np.float64(0.0), np.float64(0.0), np.float64(0.0)].
    meta = {**OP, "channels": {"ax": "deck", "ay": "deck", "az": "deck"}, "orientation": {"deck": [0.0, 0.0, 0.0]}}
    with pytest.raises(FreqscootError) as err:
        read_run(write(tmp_path, triaxial_columns(), meta))
    assert "orientation.deck = [0.0, 0.0, 0.0]: must be 3 finite numbers" in one_line(err)


# --- sample magnitudes ----------------------------------------------------------------------------

def simple_columns(n: int = N, seed: int = 1) -> dict[str, np.ndarray]:
    x = np.random.default_rng(seed).standard_normal((2, n))
    return {"time_s": np.arange(n) / FS, "deck": x[0], "handlebar": x[1]}


@pytest.mark.parametrize("value, count", [(1e23, 1), (1e200, N)])
def test_absurd_acceleration_is_refused_naming_channel_and_sample(tmp_path, value, count):
    # One cell of 1e23 was diagnosed without a word; a deck scaled by 1e200 overflowed the
    # spectra and crashed the CLI's summary (TypeError on a None error) after writing the JSON.
    cols = simple_columns()
    if count == 1:
        cols["deck"][1234] = value
    else:
        cols["deck"] = cols["deck"] * value
    with pytest.raises(FreqscootError, match=r"accelerations must be within ±1e\+07 m/s²") as err:
        read_run(write(tmp_path, cols, OP))
    assert err.value.field == "deck"
    text = one_line(err)
    assert f"{count} sample(s) beyond" in text
    if count == 1:
        assert "1e+23 m/s² at sample 1234" in text


def test_magnitude_bound_applies_after_the_unit(tmp_path):
    # 1.5e6 in g is 1.47e7 m/s², beyond; the same number in m/s² is within.
    cols = simple_columns()
    cols["deck"][10] = 1.5e6
    run = read_run(write(tmp_path, cols, OP))
    assert run.n_samples == N
    with pytest.raises(FreqscootError, match="accelerations must be within"):
        read_run(write(tmp_path, cols, {**OP, "units": "g"}))


# --- command-line band options ------------------------------------------------------------------------

@pytest.mark.parametrize("opts, field", [(["--fmin", "nan"], "--fmin"), (["--fmax", "0.5"], "--fmax"),
                                         (["--fmin", "50", "--fmax", "20"], "--fmax"),
                                         # named "band = (1.0, 300.0)" / the band (session 14), as diagnose names them
                                         (["--fmax", "300"], "--fmax"), (["--resolution", "50"], "--resolution")])
def test_calibrate_run_band_options_name_the_option(tmp_path, capsys, opts, field):
    # calibrate --run passed a NaN/reversed band on to the fit; now it is refused before reading.
    from freqscoot.cli import main

    csv = write(tmp_path, simple_columns(), OP)
    rc = main(["calibrate", "--run", str(csv), "--free", "speed_kmh", "--out", str(tmp_path / "new.toml"), *opts])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].startswith(f"freqscoot: error: {field} = ") and "Traceback" not in "".join(err)
    assert not (tmp_path / "new.toml").exists()


def test_calibrate_run_fmin_alone_caps_the_default_top(tmp_path, capsys):
    # --fmin 5 on a 100 Hz run was refused as the band (5, 100) the user never asked for (session 14).
    from freqscoot.cli import main

    cols = simple_columns()
    cols = {k: v[::4] for k, v in cols.items()}                 # 100 Hz, 40 s
    csv = write(tmp_path, cols, OP)
    rc = main(["calibrate", "--run", str(csv), "--free", "tires.damping_front_Ns_m", "--out", str(tmp_path / "new.toml"),
               "--fmin", "5"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "over 5" in err and "-39.8" in err


def test_calibrate_run_band_above_the_road_cut_off_says_why(tmp_path, capsys):
    # It read "band = 'up to 62.7 Hz': holds fewer than 8 Welch bins", without the cause or the fix.
    from freqscoot.cli import main

    csv = write(tmp_path, simple_columns(), OP)
    rc = main(["calibrate", "--run", str(csv), "--free", "tires.damping_front_Ns_m", "--out", str(tmp_path / "new.toml"),
               "--fmin", "70"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("freqscoot: error: band = ")
    assert "road cut-off" in err[0] and "--fmin" in err[0] and "lowest speed_kmh" in err[0]
    assert not (tmp_path / "new.toml").exists()


# --- operating point the model cannot compare -----------------------------------------------------------

def test_speed_below_any_road_input_in_the_band_is_one_line(tmp_path):
    # speed_kmh = 0.001 is inside the sidecar's (0, 200] km/h, but the model's road band ends at
    # v/λ_min = 0.003 Hz: the road-level fit raised ZeroDivisionError (np.average, zero weights).
    from freqscoot.diagnosis import diagnose

    run = read_run(write(tmp_path, simple_columns(), {**OP, "speed_kmh": 0.001}))
    with pytest.raises(FreqscootError, match=r"road input ends at v/λ_min = 0.00278 Hz") as err:
        diagnose(run)
    assert err.value.field == "speed_kmh" and "6 km/h" in one_line(err)


# --- scattered gaps -------------------------------------------------------------------------------------

@pytest.mark.parametrize("every, longest", [(2, 1), (3, 2)])
def test_scattered_nan_is_nothing_usable_not_a_zero_length_record(tmp_path, every, longest):
    # Every other (third) sample NaN left single-sample segments: NumPy's 'Mean of empty slice'
    # warnings, then "resolution_hz = 0.5: record too short ...: 0 samples = 0 s".
    import warnings

    cols = simple_columns()
    cols["deck"][::every] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(FreqscootError, match=rf"nothing usable: .* in runs of at most {longest} ") as err:
            read_run(write(tmp_path, cols, OP), resolution_hz=0.5)
    assert err.value.field == "path" and "first at sample 0, counted from 0: deck" in one_line(err)


# --- sidecar values -------------------------------------------------------------------------------------

def test_sidecar_with_utf8_bom_is_read(tmp_path):
    # Windows Notepad saves UTF-8 with a byte-order mark: "invalid TOML (Invalid statement (at line 1, column 1))".
    path = write(tmp_path, simple_columns(), OP)
    meta = path.with_suffix(".toml")
    meta.write_bytes(b"\xef\xbb\xbf" + meta.read_bytes())
    before = meta.read_bytes()
    assert read_run(path).speed_kmh == OP["speed_kmh"]
    assert meta.read_bytes() == before


def test_sidecar_in_utf16_is_read_and_a_binary_one_is_said_not_to_be_text(tmp_path):
    # Notepad's "Unicode" (UTF-16 with a mark) read "invalid TOML ('utf-8' codec can't decode byte 0xff
    # in position 0: invalid start byte)", though the data file beside it is read in UTF-16 (session 14).
    path = write(tmp_path, simple_columns(), OP)
    meta = path.with_suffix(".toml")
    meta.write_text(meta.read_text(), encoding="utf-16")
    assert read_run(path).speed_kmh == OP["speed_kmh"]
    meta.write_bytes(b"\xd5\x01\x9c garbage")
    with pytest.raises(FreqscootError, match="is not text: byte 0 is not UTF-8") as err:
        read_run(path)
    assert err.value.field == "meta" and "codec" not in one_line(err)


@pytest.mark.parametrize("key, value, allowed", [
    ("sample_rate_hz", "400", "must be a number [Hz]"),            # a string was taken as 400 Hz
    ("start_time", "yesterday", "must be an ISO 8601 date-time"),   # only checked once a GPX came
    ("start_time", 5, "must be an ISO 8601 date-time"),
    ("gyro", {}, "maps no column"),                                 # an empty [gyro] did nothing
    ("gyro", {"units": "deg/s"}, "maps no column"),
])
def test_sidecar_value_of_wrong_kind_is_refused(tmp_path, key, value, allowed):
    with pytest.raises(FreqscootError, match=allowed.replace("[", r"\[").replace("]", r"\]")) as err:
        read_run(write(tmp_path, simple_columns(), {**OP, key: value}))
    assert err.value.field == key
    one_line(err)


def test_speed_column_without_unit_reads_as_missing_not_none(tmp_path):
    # "units.v = None: a speed column needs its unit" read like a given None.
    cols = {**simple_columns(), "v": np.full(N, 20.0)}
    with pytest.raises(FreqscootError) as err:
        read_run(write(tmp_path, cols, {**OP, "channels": {"deck": "deck", "v": "speed"}}))
    assert one_line(err).startswith("units.v: a speed column needs its unit")


# --- time columns not read ------------------------------------------------------------------------------

@pytest.mark.parametrize("name, allowed", [("time [min]", "its unit 'min' is not one freqscoot reads"),
                                           ("TIME", "is not named time_s, time, t (case matters)")])
def test_time_column_not_read_is_refused_not_rebuilt_from_the_rate(tmp_path, name, allowed):
    # With sample_rate_hz in the sidecar the column was ignored ("ignored column(s) ...") and the
    # clock rebuilt from the rate: the record's own gaps and jitter were lost without an error.
    cols = simple_columns()
    cols[name] = cols.pop("time_s") / (60.0 if "min" in name else 1.0)
    with pytest.raises(FreqscootError, match=allowed.replace("(", r"\(").replace(")", r"\)")) as err:
        read_run(write(tmp_path, cols, {**OP, "sample_rate_hz": FS}))
    assert err.value.field == "time_column" and repr(name) in one_line(err)


def test_time_column_named_with_an_unread_unit_is_refused(tmp_path):
    # time_column = "time [min]" read minutes as seconds (factor 1), 60x the rate.
    cols = simple_columns()
    cols["time [min]"] = cols.pop("time_s") / 60.0
    with pytest.raises(FreqscootError, match="the unit 'min' of column 'time \\[min\\]' is not one") as err:
        read_run(write(tmp_path, cols, {**OP, "time_column": "time [min]"}))
    assert err.value.field == "time_column"


# --- speed trace shorter than the run --------------------------------------------------------------------

def test_samples_outside_a_short_speed_trace_are_not_called_slow(tmp_path):
    # A trace cut at 4 s (of a 10 s run) at 20 km/h: the samples after it were noted as
    # "6000 sample(s) below 6 km/h", a speed they never had.
    csv = write(tmp_path, simple_columns(), OP)
    trace = tmp_path / "speed.csv"
    trace.write_text("time_s,speed_kmh\n" + "".join(f"{t:g},20\n" for t in np.arange(0.0, 4.01, 0.5)))
    run = read_run(csv, speed=trace)
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert "below 6 km/h" not in gap
    # The note says the 1 s the trace's end fix is held for, which the usable span shows.
    assert ("more than 1 s outside the speed trace's time span (0-4 s on the run's clock; within 1 s of its ends "
            "they take the end fix's speed)") in gap
    assert gap.numbers["usable_s"] == pytest.approx(5.0, abs=0.01)     # 0-4 s + 1 s of tolerance
    assert run.speed_stats["share_excluded"] == pytest.approx(0.5, abs=0.01)


# --- damaged TDMS -----------------------------------------------------------------------------------

def test_damaged_tdms_prints_no_nptdms_log_lines(tmp_path, capfd):
    # npTDMS logged "[nptdms.reader WARNING] Last segment ..." to stderr next to the one-line error.
    pytest.importorskip("nptdms")
    from nptdms import ChannelObject, TdmsWriter

    from freqscoot.cli import main

    rng = np.random.default_rng(2)
    path = tmp_path / "RUN.tdms"
    with TdmsWriter(path) as w:
        for k in range(2):
            w.write_segment([ChannelObject("g", "time_s", (np.arange(N) + k * N) / FS),
                             ChannelObject("g", "deck", rng.standard_normal(N))])
    path.write_bytes(path.read_bytes()[:-N * 8 - 100])          # the second segment's deck cut short
    path.with_suffix(".toml").write_text(tomli_w.dumps(OP))
    rc = main(["inspect", str(path)])
    err = capfd.readouterr().err
    assert rc == 2 and "nptdms" not in err.lower()
    assert err.strip().splitlines()[-1].startswith("freqscoot: error: time_s = '7987 samples'")


def test_inf_time_cell_is_a_gap_of_a_finite_record(tmp_path):
    # A 1 MB line of digits in the time column parses as inf: the note said "20 s usable of inf s".
    cols = simple_columns()
    cols["time_s"][2000] = np.inf
    run = read_run(write(tmp_path, cols, OP))
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert gap.numbers["record_s"] == pytest.approx(N / FS) and "inf" not in gap


# --- property: any mutation of a valid run reads or fails in one line, the files untouched ----------------

def _small_run_bytes() -> tuple[bytes, bytes]:
    rng = np.random.default_rng(7)
    n = 600                                                    # 3 s at 200 Hz
    rows = "".join(f"{k / 200.0:.3f},{a:.6g},{b:.6g}\n" for k, (a, b) in enumerate(rng.standard_normal((n, 2))))
    meta = tomli_w.dumps({**OP, "sample_rate_hz": 200.0, "channels": {"deck": "deck", "bar": "handlebar"}})
    return ("time_s,deck,bar\n" + rows).encode(), meta.encode()


_TOKENS = [b"nan", b"inf", b"-inf", b"", b"1e999", b"1e300", b"x", b";", b"\t", b'"', b"#", b"\xff", b"1,5", b"\x00",
           b"\r\n", b"\n\n", b"0", b"-0", b"1e-320", b"deck", b"time_s", b"[", b"=", b"\xef\xbb\xbf"]


def _mutate(data: bytes, ops) -> bytes:
    for kind, where, token, length in ops:
        i = int(where * len(data))
        if kind == "insert":
            data = data[:i] + token + data[i:]
        elif kind == "replace":
            data = data[:i] + token + data[i + length:]
        elif kind == "delete":
            data = data[:i] + data[i + length:]
        elif kind == "truncate":
            data = data[:i]
        else:                                                  # duplicate a stretch
            data = data[:i + length] + data[i:]
    return data


def test_mutated_runs_read_or_fail_in_one_line(tmp_path_factory):
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    csv0, meta0 = _small_run_bytes()
    op = st.tuples(st.sampled_from(["insert", "replace", "delete", "truncate", "duplicate"]),
                   st.floats(0.0, 1.0), st.sampled_from(_TOKENS), st.integers(1, 400))

    @settings(max_examples=120, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
    @given(csv_ops=st.lists(op, max_size=4), meta_ops=st.lists(op, max_size=2))
    def check(csv_ops, meta_ops):
        d = tmp_path_factory.mktemp("m")
        csv, meta = _mutate(csv0, csv_ops), _mutate(meta0, meta_ops)
        (d / "RUN.csv").write_bytes(csv)
        (d / "RUN.toml").write_bytes(meta)
        try:
            run = read_run(d / "RUN.csv")
        except FreqscootError as err:
            assert "\n" not in str(err) and str(err).startswith(str(err.field))
        else:
            assert run.n_samples >= 4 and all(np.all(np.isfinite(x)) for x in run.channels.values())
        assert (d / "RUN.csv").read_bytes() == csv and (d / "RUN.toml").read_bytes() == meta

    check()


def test_inf_cell_of_a_triaxial_sensor_is_a_gap_without_numpy_warnings(tmp_path):
    # "RuntimeWarning: invalid value encountered in matmul" (two lines on stderr) for one inf cell.
    import warnings

    cols = triaxial_columns()
    cols["ax"][100] = np.inf      # the frame's ê_y has no x component: 0·inf
    meta = {**OP, "channels": {"ax": "deck", "ay": "deck", "az": "deck"}, "orientation": {"deck": [0.05, 0.1, 1.0]}}
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        run = read_run(write(tmp_path, cols, meta))
    assert len(run.segment_ranges) == 2 and np.all(np.isfinite(run.channels["deck"]))


@pytest.mark.parametrize("name", ["Deck (m/s²)", "dek [g]"])
def test_location_with_a_unit_in_the_header_names_the_location_it_resembles(tmp_path, name):
    # Was "channels: no accelerometer channel in RUN.csv" with no hint, while 'deck [g]' got one.
    cols = simple_columns()
    cols[name] = cols.pop("deck")
    cols.pop("handlebar")
    with pytest.raises(FreqscootError, match="did you mean 'deck'") as err:
        read_run(write(tmp_path, cols, OP))
    assert err.value.field == "channels" and err.value.value == name


@pytest.mark.parametrize("name, factor", [("deck (m/s²)", 1.0), ("deck [g]", 9.80665), ("deck [mg]", 9.80665e-3)])
def test_location_named_with_its_unit_is_that_channel_in_that_unit(tmp_path, name, factor):
    # 'deck [g]' was refused with "did you mean 'deck'?" although it names the location and the
    # unit; mapped in [channels], 'deck [mg]' was read as m/s² (mg was no unit freqscoot knew).
    cols = simple_columns()
    x = cols.pop("deck")
    cols[name] = x
    run = read_run(write(tmp_path, cols, OP))
    assert run.channels["deck"].std() == pytest.approx(factor * x.std(), rel=1e-6)
    unit = name.split()[-1].strip("[]")
    assert any(n.startswith(f"converted from {unit} to m/s²") for n in run.notes) == (factor != 1.0), run.notes
    meta = {**OP, "channels": {name: "deck", "handlebar": "handlebar"}}
    mapped = read_run(write(tmp_path, cols, meta, name="MAPPED"))
    assert mapped.channels["deck"].std() == pytest.approx(factor * x.std(), rel=1e-6)


def test_an_unknown_unit_in_an_acceleration_header_is_refused_not_read_as_m_s2(tmp_path):
    # A mapped 'deck [furlong]' (or any unit not known) was read as m/s² without a word.
    cols = simple_columns()
    cols["deck [furlong]"] = cols.pop("deck")
    for meta in (OP, {**OP, "channels": {"deck [furlong]": "deck"}}):
        with pytest.raises(FreqscootError, match="states a unit freqscoot does not read as an acceleration") as err:
            read_run(write(tmp_path, cols, meta))
        assert err.value.field == "units.deck [furlong]" and err.value.value == "furlong" and "mg" in one_line(err)
    # with the unit given in the sidecar the header's brackets are just a name
    run = read_run(write(tmp_path, cols, {**OP, "channels": {"deck [furlong]": "deck"}, "units": "g"}))
    assert run.channels["deck"].std() == pytest.approx(9.80665 * cols["deck [furlong]"].std(), rel=1e-6)


def test_two_columns_named_as_one_location_are_refused_naming_both(tmp_path):
    cols = simple_columns()
    cols["deck [g]"] = cols["deck"] / 9.80665
    with pytest.raises(FreqscootError, match="are both deck") as err:
        read_run(write(tmp_path, cols, OP))
    assert "'deck'" in one_line(err) and "'deck [g]'" in one_line(err)


# --- a folder where a file is expected ----------------------------------------------------------

def test_a_folder_given_as_an_input_file_is_said_to_be_one(tmp_path):
    # The data file, the sidecar, the speed trace and the gyro file given as a folder read
    # "not found", which sent the user looking for a missing file that is there.
    from freqscoot.measured.speed import read_speed_file

    folder = tmp_path / "ride.csv"
    folder.mkdir()
    with pytest.raises(FreqscootError, match="is a folder, not a data file") as err:
        read_run(folder)
    assert err.value.field == "path"
    # A session folder without a suffix (the public pavement set's 20210813_142326/) was told
    # "format must be one of .csv, .mat, .tdms, .txt", as if it were a file of another kind.
    session = tmp_path / "20210813_142326"
    session.mkdir()
    with pytest.raises(FreqscootError, match="is a folder, not a data file") as err:
        read_run(session)
    run = write(tmp_path, {"time_s": np.arange(N) / FS, "deck": np.zeros(N)}, OP)
    with pytest.raises(FreqscootError, match="is a folder, not a sidecar TOML") as err:
        read_run(run, meta=tmp_path)
    assert err.value.field == "meta"
    with pytest.raises(FreqscootError, match="is a folder, not a speed file") as err:
        read_speed_file(tmp_path)
    assert err.value.field == "--speed"
    (tmp_path / "gyro.csv").mkdir()
    run.with_suffix(".toml").write_text(tomli_w.dumps({**OP, "gyro": {"file": "gyro.csv", "gx": "deck"}}))
    with pytest.raises(FreqscootError, match="is a folder, not a gyro file") as err:
        read_run(run)
    assert err.value.field == "gyro.file"
    # what is really missing still says so
    with pytest.raises(FreqscootError, match="data file not found"):
        read_run(tmp_path / "absent.csv")


# --- resampling ---------------------------------------------------------------------------------

def test_fs_above_the_record_rate_is_refused(tmp_path):
    # A 500 Hz run at --fs 2000 was diagnosed over 1-400 Hz, above the 250 Hz its samples can
    # hold: the band (to 0.4·fs) follows the rate asked for, so resampling up is refused.
    path = write(tmp_path, simple_columns(), OP)
    with pytest.raises(FreqscootError, match="above the record's own rate, 400 Hz") as err:
        read_run(path, fs=2 * FS)
    assert err.value.field == "--fs" and "at most" in one_line(err)
    assert read_run(path, fs=FS).sample_rate_hz == FS           # its own rate, and below it, still work
    assert read_run(path, fs=FS / 2).sample_rate_hz == FS / 2


def test_a_text_cell_in_a_channel_is_noted_with_its_text(tmp_path):
    # "abc" in the deck column became a gap whose note gave the sample but not what stood there.
    path = write(tmp_path, simple_columns(), OP)
    lines = path.read_text().splitlines()
    cells = lines[101].split(",")
    cells[1] = "abc"
    lines[101] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    run = read_run(path)
    (n,) = [n for n in run.notes if "text 'abc'" in n]
    assert n.kind == "gap" and "line 102" in n and "'deck'" in n


def test_fs_leaving_too_few_samples_is_refused_naming_fs(tmp_path, capsys):
    # inspect --fs 0.001 on a 10 s run resampled to 0 samples: NumPy "Mean of empty slice" warnings,
    # "removed DC offset of nan" and "0 samples = 0 s", exit 0 (session 14).
    import warnings

    from freqscoot.cli import main

    csv = write(tmp_path, simple_columns(), OP)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FreqscootError, match=r"leaves 0 sample\(s\).*at least ([\d.]+) Hz") as err:
            read_run(csv, fs=0.001)
    assert err.value.field == "--fs" and "\n" not in str(err.value)
    least = float(str(err.value).rsplit("at least ", 1)[1].split()[0])
    assert read_run(csv, fs=least).n_samples >= 4                  # the rate it names is enough
    assert main(["inspect", str(csv), "--fs", "0.001"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("freqscoot: error: --fs = ")


def test_time_unit_from_the_sidecar_and_the_hint_when_none_is_stated(tmp_path):
    # A clock in ms under a plain "time" header was read in seconds (0.4 Hz for a 400 Hz record): the
    # error read "resolution_hz = 0.5: must be <= fs/2 = 0.2 Hz", and [units] time = "ms" was ignored.
    cols = simple_columns()
    cols = {"time": cols.pop("time_s") * 1000.0, **cols}
    csv = write(tmp_path, cols, OP)
    with pytest.raises(FreqscootError, match=r"states no unit and was read in seconds.*\[units\] time = \"ms\"") as err:
        read_run(csv, resolution_hz=0.5)
    assert err.value.field == "resolution_hz" and "0.4 Hz rate of RUN.csv" in one_line(err)
    run = read_run(write(tmp_path, cols, {**OP, "units": {"time": "ms"}}), resolution_hz=0.5)
    assert run.sample_rate_hz == pytest.approx(FS) and run.duration_s == pytest.approx(N / FS)
    with pytest.raises(FreqscootError, match="must be one of 's', 'ms'") as err:
        read_run(write(tmp_path, cols, {**OP, "units": {"time": "g"}}))
    assert err.value.field == "units.time"
    cols = {"time [ms]": cols.pop("time"), **cols}
    with pytest.raises(FreqscootError, match="contradicts the header of the time column") as err:
        read_run(write(tmp_path, cols, {**OP, "units": {"time": "s"}}))
    assert read_run(write(tmp_path, cols, OP)).sample_rate_hz == pytest.approx(FS)
