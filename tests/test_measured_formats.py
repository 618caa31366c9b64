"""Files as people export them (issue #9 item 3, 6): encodings, layouts, mistakes caught; fuzzed readers."""

from __future__ import annotations

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from freqscoot.errors import FreqscootError
from freqscoot.measured import read_run, read_sidecar
from freqscoot.measured.formats import base_name, decode_bytes, header_unit, read_text_table
from freqscoot.measured.speed import read_speed_file

OP = {"speed_kmh": 20.0, "tire_pressure_bar": 2.5, "rider_mass_kg": 80.0}


def _signal(n=2000, fs=500.0, seed=0):
    t = np.arange(n) / fs
    return t, np.random.default_rng(seed).standard_normal((3, n))


def _write(tmp_path, text: str | bytes, meta: dict, name="RUN.csv"):
    path = tmp_path / name
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    path.with_suffix(".toml").write_text(tomli_w.dumps(meta))
    return path


@pytest.mark.parametrize(("name", "base", "unit"), [
    ("AccX [m/s^2]", "AccX", "m/s^2"), ("Acceleration z (m/s^2)", "Acceleration z", "m/s^2"),
    ("acc_z [g]", "acc_z", "g"), ("a_z/g", "a_z", "g"), ("TimestampAcc [ns]", "TimestampAcc", "ns"),
    ("Time (s)", "Time", "s"), ("time_ms", "time_ms", "ms"), ("speed_kmh", "speed_kmh", "km/h"), ("deck", "deck", None),
])
def test_header_units(name, base, unit):
    assert base_name(name) == base and header_unit(name) == unit


@pytest.mark.parametrize("encoding", ["utf-8-sig", "utf-16", "cp1252"])
def test_encodings_as_exported(tmp_path, encoding):
    t, x = _signal()
    rows = "\n".join(f"{a:.6f};{b:.6f}".replace(".", ",") for a, b in zip(t, x[0]))
    text = "Logger: Ω-µ test, 20 °C\ntime [s];a_z [m/s²]\n" + rows + "\n"
    if encoding == "cp1252":
        text = text.replace("Ω", "O")     # not in cp1252
    path = _write(tmp_path, text.encode(encoding), {**OP, "channels": {"a_z": "deck"}})
    run = read_run(path)
    assert run.n_samples == t.size and run.sample_rate_hz == pytest.approx(500.0)
    np.testing.assert_allclose(run.channels["deck"], x[0] - x[0].mean(), atol=1e-6)


def test_tab_delimited_with_decimal_comma_and_ms_clock(tmp_path):
    t, x = _signal()
    rows = "\n".join(f"{round(a * 1000)}\t{b:.6f}".replace(".", ",") for a, b in zip(t, x[0]))
    run = read_run(_write(tmp_path, "time_ms\tdeck\n" + rows + "\n", OP))
    assert run.sample_rate_hz == pytest.approx(500.0) and run.n_samples == t.size


def test_g_units_from_the_header(tmp_path):
    t, x = _signal()
    rows = "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(t, x[0]))
    run = read_run(_write(tmp_path, "time_s,acc_z [g]\n" + rows + "\n", {**OP, "channels": {"acc_z": "deck"}}))
    np.testing.assert_allclose(np.std(run.channels["deck"]), 9.80665 * np.std(x[0]), rtol=1e-6)


def test_sidecar_unit_contradicting_the_header_is_refused(tmp_path):
    t, x = _signal()
    rows = "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(t, x[0]))
    with pytest.raises(FreqscootError, match="contradicts the header"):
        read_run(_write(tmp_path, "time_s,acc_z [g]\n" + rows + "\n", {**OP, "units": "m/s2",
                                                                     "channels": {"acc_z": "deck"}}))


# --- common mistakes caught, not diagnosed ---------------------------------------------------------


def test_g_data_read_as_m_s2_warns_naming_units_g(tmp_path):
    t, x = _signal()
    acc = 0.05 * x + np.array([[0.26], [0.0], [0.966]])        # gravity 1 (in g) on a 15° tilt
    rows = "\n".join(f"{a:.6f},{b:.6f},{c:.6f},{d:.6f}" for a, b, c, d in zip(t, *acc))
    run = read_run(_write(tmp_path, "time_s,ax,ay,az\n" + rows + "\n",
                          {**OP, "channels": {"ax": "deck", "ay": "deck", "az": "deck"}}))
    (warn,) = [n for n in run.notes if n.kind == "units"]
    assert 'units = "g"' in warn


def test_single_axis_offset_of_one_warns_naming_units_g(tmp_path):
    t, x = _signal()
    rows = "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(t, 1.0 + 0.05 * x[0]))
    run = read_run(_write(tmp_path, "time_s,deck\n" + rows + "\n", OP))
    assert any(n.kind == "units" and 'units = "g"' in n for n in run.notes)


def test_spectrum_given_as_a_run(tmp_path):
    from freqscoot.cli import main
    out = tmp_path / "psd.csv"
    assert main(["psd", "--config", "paper-2.5bar-23kmh", "--fmax", "50", "--df", "0.5", "--csv", str(out)]) == 0
    out.with_suffix(".toml").write_text(tomli_w.dumps({**OP, "sample_rate_hz": 1000.0}))
    with pytest.raises(FreqscootError, match="this is a spectrum, not a time record"):
        read_run(out)


def test_decimal_commas_in_a_comma_separated_file_say_what_to_change(tmp_path):
    t, x = _signal()
    rows = "\n".join(f"{a:.6f},{b:.6f}".replace(".", ",") for a, b in zip(t, x[0]))
    with pytest.raises(FreqscootError, match="decimal commas in a comma-separated file: export with ';'"):
        read_run(_write(tmp_path, "time_s,deck\n" + rows.replace(";", ",") + "\n", OP))
    # Written by a locale that drops the decimals of whole numbers ("0" for 0,000000), the rows have
    # 3 or 4 fields: that read "cannot be read (ValueError: rows have 3 to 4 values; ...)", no advice.
    rows = "\n".join(f"{a:g},{b:.6f}".replace(".", ",") for a, b in zip(t, x[0]))
    with pytest.raises(FreqscootError, match="rows have 3 to 4 values but the header names 2 columns; the values "
                       "look like decimal commas in a comma-separated file: export with ';'") as err:
        read_run(_write(tmp_path, "time_s,deck\n" + rows + "\n", OP))
    assert "ValueError" not in str(err.value)


def test_clipping_refused_in_a_resampled_triaxial_run(tmp_path):
    t, x = _signal()
    t = t + 0.02 / 500 * np.random.default_rng(1).standard_normal(t.size)    # jitter: the resampling path
    az = np.clip(9.81 + 3 * x[2], None, 12.0)                                # flat tops at the range
    rows = "\n".join(f"{a:.7f},{b:.5f},{c:.5f},{d:.5f}" for a, b, c, d in zip(t, 0.1 * x[0], 0.1 * x[1], az))
    with pytest.raises(FreqscootError, match="clipped.*re-measure with a larger range"):
        read_run(_write(tmp_path, "time_s,ax,ay,az\n" + rows + "\n",
                        {**OP, "channels": {"ax": "deck", "ay": "deck", "az": "deck"}}))


def test_short_segments_dropped_with_a_note(tmp_path):
    t, x = _signal(n=20000, fs=1000.0)
    v = x[0].copy()
    v[[3000, 3500]] = np.nan                   # a 0.5 s piece between two NaN: shorter than a 2 s window
    rows = "\n".join(f"{a:.6f},{'' if np.isnan(b) else f'{b:.6f}'}" for a, b in zip(t, v))
    run = read_run(_write(tmp_path, "time_s,deck\n" + rows + "\n", OP), resolution_hz=0.5)
    assert any(n.kind == "gap" and "shorter than one Welch window" in n for n in run.notes)
    assert len(run.segment_ranges) == 2 and run.n_samples == 20000 - 2 - 499


def test_inspect_prints_what_would_be_read(tmp_path, capsys):
    from freqscoot.cli import main
    t, x = _signal()
    rows = "\n".join(f"{round(a * 1e9) + 10**15};{b:.5f};{c:.5f};{9.81 + d:.5f};" for a, b, c, d in zip(t, *x))
    path = _write(tmp_path, "Sensor: x\nVendor: y\nTimestampAcc [ns]; AccX [m/s^2]; AccY [m/s^2]; AccZ [m/s^2]\n" + rows,
                  {"tire_pressure_bar": 2.5, "rider_mass_kg": 80.0, "speed_kmh": 20.0,
                   "channels": {"AccX": "deck", "AccY": "deck", "AccZ": "deck"}})
    assert main(["inspect", str(path)]) == 0
    out = capsys.readouterr().out
    assert "column 'TimestampAcc [ns]' (time column): unit ns" in out and "rate: 500 Hz" in out and "note [tilt]" in out


# --- fuzzing: any corruption ends in a one-line FreqscootError, never a traceback ---------------------

_T, _X = _signal(n=300)
VALID_CSV = ("time_s;deck;handlebar\n" + "\n".join(f"{a:.6f};{b:.5f};{c:.5f}" for a, b, c in zip(_T, _X[0], _X[1]))
             + "\n").encode()
VALID_TOML = tomli_w.dumps({**OP, "channels": {"deck": "deck"}, "units": {"default": "m/s2"}}).encode()
VALID_SPEED = ("TimestampGNSS [ns]; Speed [m/s];\n" + "\n".join(f"{i * 10**9}; {5 + 0.1 * i:.3f};" for i in range(20))
               + "\n").encode()


def _corrupt(data: bytes):
    """Random edits: overwrite, insert or delete bytes (any value, so also invalid UTF-8), or truncate."""
    edit = st.tuples(st.sampled_from(["set", "insert", "delete", "truncate"]), st.integers(0, len(data) - 1),
                     st.binary(min_size=1, max_size=4))
    return st.lists(edit, min_size=1, max_size=6).map(lambda edits: _apply(data, edits))


def _apply(data: bytes, edits) -> bytes:
    b = bytearray(data)
    for op, i, chunk in edits:
        i = min(i, max(len(b) - 1, 0))
        if op == "set":
            b[i:i + len(chunk)] = chunk
        elif op == "insert":
            b[i:i] = chunk
        elif op == "delete":
            del b[i:i + len(chunk)]
        else:
            del b[i:]
    return bytes(b)


def _one_line_or_fine(call):
    try:
        call()
    except FreqscootError as exc:
        assert "\n" not in str(exc)


FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _fuzz_csv(tmp_path, data):
    path = tmp_path / "RUN.csv"
    path.write_bytes(data)
    path.with_suffix(".toml").write_bytes(VALID_TOML)
    return [lambda: read_run(path)]


def _fuzz_toml(tmp_path, data):
    path = tmp_path / "RUN.csv"
    path.write_bytes(VALID_CSV)
    path.with_suffix(".toml").write_bytes(data)
    return [lambda: read_sidecar(path.with_suffix(".toml")), lambda: read_run(path)]


def _fuzz_speed(tmp_path, data):
    path = tmp_path / "speed.csv"
    path.write_bytes(data)
    return [lambda: read_speed_file(path)]


@pytest.mark.parametrize(("valid", "readers"), [(VALID_CSV, _fuzz_csv), (VALID_TOML, _fuzz_toml),
                                                (VALID_SPEED, _fuzz_speed)], ids=["csv", "toml", "speed"])
@FUZZ
@given(draw=st.data())
def test_fuzz_readers(tmp_path, valid, readers, draw):
    for call in readers(tmp_path, draw.draw(_corrupt(valid))):
        _one_line_or_fine(call)


def test_decoding_never_fails():
    for raw in (b"\xff\xfe\x00", b"\x81\x8d\x8f\x90\x9d", b"\xef\xbb\xbf\xff", bytes(range(256))):
        text, _ = decode_bytes(raw)
        assert isinstance(text, str)


def test_uncorrupted_files_read():
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "speed.csv"
        p.write_bytes(VALID_SPEED)
        prof = read_speed_file(p)
        assert prof.speed_m_s[0] == pytest.approx(5.0) and prof.time_s[-1] == pytest.approx(19.0)
        assert read_text_table(p).columns["Speed [m/s]"].size == 20


def test_sensor_logger_location_as_speed_trace(tmp_path):
    rows = "\n".join(f"{1698501144401773000 + i * 10**9},{i + 0.2:.6f},40.0,-111.6,1400,{-1 if i == 3 else 5.0},90,5"
                     for i in range(10))
    p = tmp_path / "Location.csv"
    p.write_text("time,seconds_elapsed,latitude,longitude,altitude,speed,bearing,horizontalAccuracy\n" + rows + "\n")
    prof = read_speed_file(p)
    assert prof.time_s[0] == pytest.approx(0.2) and prof.time_s.size == 9      # the invalid fix is dropped
    assert np.all(prof.speed_m_s == 5.0)


def test_fs_below_the_record_rate_filters_before_decimating(tmp_path):
    # A 150 Hz tone plus a 20 Hz tone in a jittered 400 Hz record, resampled to --fs 200: the 150 Hz
    # tone lies above the new Nyquist frequency and must not fold to 50 Hz.
    fs_in, n = 400.0, 16000
    rng = np.random.default_rng(4)
    t = (np.arange(n) + 0.02 * rng.standard_normal(n)) / fs_in
    x = np.sin(2 * np.pi * 150.0 * t) + np.sin(2 * np.pi * 20.0 * t)
    rows = "\n".join(f"{a:.7f},{b:.7f}" for a, b in zip(t, x))
    run = read_run(_write(tmp_path, "time_s,deck\n" + rows + "\n", OP), fs=200.0)
    (res,) = [n_ for n_ in run.notes if n_.kind == "resampled"]
    assert run.sample_rate_hz == 200.0 and res.numbers["decimation"] == 2
    from freqscoot.spectra.welch import welch_psd
    w = welch_psd(run.channels["deck"], 200.0, resolution_hz=0.5)
    p20 = w.psd[np.argmin(abs(w.frequency_hz - 20.0))]
    p50 = w.psd[np.abs(w.frequency_hz - 50.0) < 2].max()
    assert 10 * np.log10(p50 / p20) < -40        # the FIR's stopband (Kaiser, scipy resample_poly) is deeper


def test_jitter_alone_makes_no_gap(tmp_path):
    t = (np.arange(5000) + 0.05 * np.random.default_rng(2).standard_normal(5000)) / 500.0
    x = np.random.default_rng(3).standard_normal(5000)
    rows = "\n".join(f"{a:.7f},{b:.6f}" for a, b in zip(t, x))
    run = read_run(_write(tmp_path, "time_s,deck\n" + rows + "\n", OP))
    assert [n.kind for n in run.notes if n.kind in ("gap", "resampled")] == ["resampled"]
    assert run.segment_ranges == ((0, run.n_samples),)


def test_a_nan_in_a_uniform_record_splits_it_but_keeps_the_samples_as_recorded(tmp_path):
    """A NaN makes a gap; the clock is still uniform, so nothing is interpolated (no spline,
    no 'resampled' note): the output is the recorded samples less the NaN, mean removed."""
    n, fs = 4000, 500.0
    x = np.random.default_rng(5).standard_normal(n)
    cells = [f"{v:.6f}" for v in x]
    cells[1500] = "nan"
    rows = "\n".join(f"{k / fs:.6f},{c}" for k, c in enumerate(cells))
    run = read_run(_write(tmp_path, "time_s,deck\n" + rows + "\n", OP))
    assert [n_.kind for n_ in run.notes if n_.kind in ("gap", "resampled")] == ["gap"]
    kept = np.round(np.delete(x, 1500), 6)
    np.testing.assert_allclose(run.channels["deck"], kept - kept.mean(), rtol=0, atol=1e-12)


def test_a_text_cell_in_a_data_row_is_that_samples_gap_not_a_header(tmp_path):
    """One non-numeric cell among the first rows (a logger's 'ovf', a hand edit) must not turn
    every line above it into preamble: the header stays the header, the cell is a gap."""
    t, x = _signal(n=4000, fs=500.0)
    lines = [f"{a:.6f},{b:.6f},{c:.6f},{d:.6f}" for a, b, c, d in zip(t, *x)]
    lines[99] = lines[99].rsplit(",", 1)[0] + ",abc"
    path = _write(tmp_path, "time_s,front_hub,rear_hub,deck\n" + "\n".join(lines) + "\n", OP)
    table = read_text_table(path)
    assert table.preamble == () and list(table.columns) == ["time_s", "front_hub", "rear_hub", "deck"]
    assert np.isnan(table.columns["deck"][99]) and np.isfinite(table.columns["deck"][98])
    run = read_run(path)
    assert any(n.kind == "gap" and "1 NaN/Inf/missing sample(s) (first at sample 99" in n for n in run.notes)


def test_a_spreadsheet_error_cell_is_a_gap_and_keeps_the_rest_of_its_row(tmp_path):
    """Excel writes '#DIV/0!' or '#N/A' into a CSV: a '#' after data is a text cell, not a comment
    that ends the line (the parser's comment character took the later cells of the row with it,
    without a word), and whole-line comments still are comments."""
    t, x = _signal(n=4000, fs=500.0)
    lines = [f"{a:.6f},{b:.6f},{c:.6f},{d:.6f}" for a, b, c, d in zip(t, *x)]
    lines[200] = f"{t[200]:.6f},#DIV/0!,{x[1][200]:.6f},{x[2][200]:.6f}"
    lines[300] = f"{t[300]:.6f},{x[0][300]:.6f},#N/A,{x[2][300]:.6f}"
    text = "# exported from a spreadsheet\ntime_s,front_hub,rear_hub,deck\n" + "\n".join(lines[:150]) + \
        "\n# a comment line among the data\n" + "\n".join(lines[150:]) + "\n"
    table = read_text_table(_write(tmp_path, text, OP))
    assert list(table.columns) == ["time_s", "front_hub", "rear_hub", "deck"] and table.columns["deck"].size == 4000
    assert np.isnan(table.columns["front_hub"][200]) and np.isnan(table.columns["rear_hub"][300])
    assert table.columns["rear_hub"][200] == pytest.approx(round(x[1][200], 6))
    assert table.columns["deck"][300] == pytest.approx(round(x[2][300], 6))
    # Named with its line in the file (data row 201 after two comment lines and the header); '#N/A'
    # is one of the parser's missing-value spellings, a gap without a text note, as 'NA' is.
    assert table.text_cells["front_hub"] == (204, "#DIV/0!") and "rear_hub" not in table.text_cells


@pytest.mark.parametrize("text, needle", [
    # Rows separated by spaces under a comma header (it said "has a header but no data rows", field `path`).
    ("time_s,speed_kmh\n" + "".join(f"{0.5 * i} {15 + i % 3}\n" for i in range(40)),
     "row 2 of the speed file ('0.0 15') is separated by spaces; write values separated by ',', ';' or a tab"),
    # A text cell in a two-column row (it took that row for the header: "no time column; columns: 1, abc").
    ("time_s,speed_kmh\n0,10\n1,abc\n2,20\n", "row 3, column 'speed_kmh': 'abc' is not a number"),
    ("# exported\ntime_s,speed_kmh\n\n0,10\n1,12\nx2,20\n3,12\n", "row 6, column 'time_s': 'x2' is not a number"),
    ("time_s,speed_kmh\n", "speed file has a header but no data rows"),
])
def test_speed_file_errors_name_the_option_the_row_and_what_is_allowed(tmp_path, text, needle):
    from freqscoot.spectra.speed_mixture import read_speed_profile

    path = tmp_path / "sp.csv"
    path.write_text(text)
    with pytest.raises(FreqscootError) as e:
        read_speed_file(path)
    assert str(e.value).startswith(f"--speed = '{path}': ") and needle in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(FreqscootError) as e:             # the same file given as a speed profile
        read_speed_profile(path)
    assert str(e.value).startswith(f"--speed-profile = '{path}': ") and needle in str(e.value)


def test_a_missing_fix_is_an_empty_field_and_a_runs_text_cell_stays_a_gap(tmp_path):
    path = tmp_path / "sp.csv"
    path.write_text("time_s,speed_kmh\n0,10\n1,\n2,20\n3,NaN\n4,12\n")
    prof = read_speed_file(path)
    np.testing.assert_allclose(prof.time_s, [0, 2, 4])
    np.testing.assert_allclose(prof.speed_m_s * 3.6, [10, 20, 12])
    table = read_text_table(path)
    assert table.text_cells == {}
    path.write_text("time_s,deck\n0,1\n1,abc\n2,3\n")
    table = read_text_table(path)
    assert list(table.columns) == ["time_s", "deck"] and table.text_cells == {"deck": (3, "abc")}
    assert np.isnan(table.columns["deck"][1])


def test_a_header_written_as_a_comment_is_said_to_be_one(tmp_path):
    # numpy.savetxt(..., header="time_s,deck") writes "# time_s,deck": the reader skips '#' lines, and
    # said the file "needs a header row naming the columns", above the header the user sees.
    t, x = _signal()
    rows = "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(t, x[0]))
    with pytest.raises(FreqscootError, match=r"line 1 \('# time_s,deck'\) would be one, but its '#' makes it a "
                       "comment: remove the '#'") as err:
        read_run(_write(tmp_path, "# time_s,deck\n" + rows + "\n", OP))
    assert "\n" not in str(err.value)
    # A comment that is not a header (another number of fields) is not named.
    with pytest.raises(FreqscootError, match="needs a header row") as err:
        read_run(_write(tmp_path, "# logged by a phone\n" + rows + "\n", OP))
    assert "would be one" not in str(err.value)
