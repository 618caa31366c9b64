"""Data checks of measured runs: each error and note path, through files and directly."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy import signal

from freqscoot.errors import FreqscootError
from freqscoot.measured import (
    CLIP_MIN_RUN,
    MAX_CLIPPED_FRACTION,
    STANDARD_GRAVITY,
    check_clipping,
    check_duration,
    check_record,
    check_sample_rate,
    check_uniform_sampling,
    check_unmapped_columns,
    find_flat_tops,
    read_run,
    remove_offset,
)

try:  # tests/ as a rootdir-inserted folder (pytest default) or as a package
    from test_measured_io import FS, N, SIM_META, accelerations, sim_columns, write_run
except ImportError:  # pragma: no cover
    from tests.test_measured_io import FS, N, SIM_META, accelerations, sim_columns, write_run


def one_line(err) -> str:
    msg = str(err.value)
    assert "\n" not in msg
    return msg


# --- NaN / Inf ---------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_channel_sample_splits_the_run(tmp_path, bad):
    # Issue #9: a dropped sample no longer refuses the run; it is a gap, said in a note.
    cols = sim_columns()
    cols["handlebar"][123] = bad
    run = read_run(write_run(tmp_path, cols))
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert "first at sample 123" in gap and "handlebar" in gap and gap.numbers["n_nonfinite"] == 1
    assert len(run.segment_ranges) == 2 and run.n_samples == N - 1


def test_non_finite_mapped_channel_names_column(tmp_path):
    cols = {"time_s": np.arange(N) / FS, **accelerations(names=("acc_z",))}
    cols["acc_z"][5] = np.nan
    run = read_run(write_run(tmp_path, cols, {**SIM_META, "channels": {"acc_z": "deck"}}))
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert "deck (column 'acc_z')" in gap


def test_non_finite_time(tmp_path):
    cols = sim_columns()
    cols["time_s"][7] = np.nan
    run = read_run(write_run(tmp_path, cols))
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert "first at sample 7" in gap and "time_s" in gap


def test_nothing_usable_says_how_much(tmp_path):
    cols = sim_columns()
    cols["deck"][:] = np.nan
    with pytest.raises(FreqscootError, match=r"nothing usable: 0 of 4000 samples") as err:
        read_run(write_run(tmp_path, cols))
    one_line(err)


# --- timestamps ------------------------------------------------------------------------------


def test_duplicate_timestamp(tmp_path):
    cols = sim_columns()
    cols["time_s"][50] = cols["time_s"][49]
    with pytest.raises(FreqscootError, match="duplicate timestamp") as err:
        read_run(write_run(tmp_path, cols))
    assert err.value.field == "time_s"
    assert "sample 50" in one_line(err)


def test_backwards_timestamp(tmp_path):
    cols = sim_columns()
    cols["time_s"][[60, 61]] = cols["time_s"][[61, 60]]
    with pytest.raises(FreqscootError, match="backwards"):
        read_run(write_run(tmp_path, cols))


def test_dropped_sample_is_a_gap(tmp_path):
    cols = {k: np.delete(v, 2000) for k, v in sim_columns().items()}
    run = read_run(write_run(tmp_path, cols))
    (gap,) = [n for n in run.notes if n.kind == "gap"]
    assert gap.numbers["n_time_gaps"] == 1 and run.segment_ranges == ((0, 2000), (2000, N - 1))


def test_printed_timestamp_rounding_is_not_jitter(tmp_path):
    # 300 Hz: 1/300 s is not representable with 6 decimals; the rounding is 0.015 % of
    # an interval, far below MAX_TIMING_JITTER.
    fs = 300.0
    cols = sim_columns(n=1200, fs=fs)
    run = read_run(write_run(tmp_path, cols, {**SIM_META, "sample_rate_hz": fs}, time_fmt="%.6f"))
    assert run.sample_rate_hz == fs and run.notes == ()


def test_jitter_threshold_directly():
    t = np.arange(1000) / FS
    t[500] += 0.005 / FS  # half a percent of an interval: accepted
    assert check_uniform_sampling(t) == []
    t[500] += 0.01 / FS
    with pytest.raises(FreqscootError, match="off the grid"):
        check_uniform_sampling(t)
    assert check_uniform_sampling(t, max_jitter=0.02) == []


# --- sample rate vs sidecar -------------------------------------------------------------------------


def test_sample_rate_disagreeing_with_sidecar(tmp_path):
    with pytest.raises(FreqscootError, match="disagrees with the time_s column") as err:
        read_run(write_run(tmp_path, sim_columns(fs=500.0)))  # sidecar says 1000 Hz
    assert err.value.field == "sample_rate_hz" and err.value.value == FS


def test_slightly_off_sample_rate_is_noted_and_time_column_wins(tmp_path):
    run = read_run(write_run(tmp_path, sim_columns(fs=995.0)))
    assert run.sample_rate_hz == pytest.approx(995.0, rel=1e-6)
    assert any("using time_s" in note for note in run.notes)


def test_sample_rate_rules_directly():
    t = np.arange(1001) / 1000.0
    assert check_sample_rate(t, None) == (pytest.approx(1000.0), [])
    assert check_sample_rate(t * (1 + 1e-6), 1000.0) == (1000.0, [])  # rounding-level: nominal kept
    rate, notes = check_sample_rate(t, 1005.0)
    assert rate == pytest.approx(1000.0) and len(notes) == 1
    with pytest.raises(FreqscootError):
        check_sample_rate(t, 1020.0)


# --- clipping -----------------------------------------------------------------------------------


def test_gaussian_noise_is_not_clipped():
    x = np.random.default_rng(3).standard_normal(100_000)
    assert check_clipping("deck", x) == []
    tops = find_flat_tops(x)
    assert tops["max"][1:] == (0, 0) and tops["min"][1:] == (0, 0)


def test_two_equal_extremes_are_not_a_flat_top():
    x = np.random.default_rng(4).standard_normal(1000)
    x[10:12] = 9.0  # run of 2 < CLIP_MIN_RUN
    assert CLIP_MIN_RUN == 3 and check_clipping("deck", x) == []


def test_mild_clipping_is_a_note(tmp_path):
    cols = sim_columns()
    cols["deck"][100:103] = 8.0  # one flat top of 3 samples = 0.075 % of 4000
    run = read_run(write_run(tmp_path, cols))
    (note,) = [n for n in run.notes if "clipping" in n]
    assert note.startswith("deck: possible clipping, 3 samples") and "+8" in note


def band_limited(n: int, seed: int) -> np.ndarray:
    """Unit-variance noise low-passed at 50 Hz, oversampled like any logged signal."""
    sos = signal.butter(4, 50.0, fs=FS, output="sos")
    x = signal.sosfiltfilt(sos, np.random.default_rng(seed).standard_normal(n))
    return (x - x.mean()) / x.std()


def test_heavy_clipping_is_an_error(tmp_path):
    cols = sim_columns()
    cols["rear_hub"] = np.clip(band_limited(N, 8), -2.0, 2.0)  # ~4.6 % of a unit Gaussian
    with pytest.raises(FreqscootError, match="sensor saturated") as err:
        read_run(write_run(tmp_path, cols))
    assert err.value.field == "rear_hub"
    one_line(err)


def test_clipping_fraction_threshold_directly():
    x = np.random.default_rng(5).standard_normal(10_000)
    limit = int(MAX_CLIPPED_FRACTION * x.size)  # 10 samples
    x[:limit] = 10.0
    assert len(check_clipping("deck", x)) == 1  # exactly at the limit: a note
    x[limit] = 10.0
    with pytest.raises(FreqscootError):
        check_clipping("deck", x)
    assert len(check_clipping("deck", x, max_fraction=0.01)) == 1


def test_constant_channel_is_an_error(tmp_path):
    cols = sim_columns()
    cols["front_hub"] = np.full(N, 9.81)
    with pytest.raises(FreqscootError, match="dead or disconnected") as err:
        read_run(write_run(tmp_path, cols))
    assert err.value.field == "front_hub"


# --- DC / gravity offset ---------------------------------------------------------------------------


def test_gravity_offset_removed_and_noted(tmp_path):
    cols = sim_columns()
    cols["deck"] = cols["deck"] + 9.79
    run = read_run(write_run(tmp_path, cols))
    assert "deck: removed DC offset of 9.79 m/s² (gravity)" in run.notes
    assert abs(run.channels["deck"].mean()) < 1e-9


def test_gravity_offset_in_g_units(tmp_path):
    acc = accelerations()
    cols = {"time_s": np.arange(N) / FS, **{k: v / STANDARD_GRAVITY for k, v in acc.items()}}
    cols["deck"] = cols["deck"] - 1.0  # axis pointing down
    run = read_run(write_run(tmp_path, cols, {**SIM_META, "units": "g"}))
    assert "deck: removed DC offset of -9.81 m/s² (gravity)" in run.notes
    np.testing.assert_allclose(run.channels["deck"], acc["deck"], atol=1e-7)


def test_offset_rules_directly():
    x = np.random.default_rng(6).standard_normal(5000)
    x -= x.mean()
    centred, notes = remove_offset("deck", x + 0.5)
    assert notes == ["deck: removed DC offset of 0.5 m/s² (sensor offset)"]
    np.testing.assert_allclose(centred, x, atol=1e-12)
    # Below OFFSET_NOTE_FRACTION of the standard deviation: removed silently.
    centred, notes = remove_offset("deck", x + 0.01)
    assert notes == [] and abs(centred.mean()) < 1e-12


# --- unmapped columns ------------------------------------------------------------------------------


def test_unmapped_columns_note():
    assert check_unmapped_columns(["time_s", "deck", "temp"], ["time_s", "deck"]) == [
        "ignored column(s) not mapped to a location: 'temp' (map them in the sidecar's [channels] table)"
    ]
    assert check_unmapped_columns(["time_s", "deck"], ["time_s", "deck"]) == []


# --- duration ----------------------------------------------------------------------------------------


def test_check_duration_too_short():
    run = SimpleNamespace(time_s=np.arange(3000) / FS, sample_rate_hz=FS)
    with pytest.raises(FreqscootError, match="record too short for the resolution asked") as err:
        check_duration(run, 0.25)
    assert err.value.field == "resolution_hz" and err.value.value == 0.25
    assert "needs at least 4.096 s" in one_line(err)


def test_check_duration_ok_and_few_segments(tmp_path):
    run = read_run(write_run(tmp_path, sim_columns()))
    assert check_duration(run, 2.0) == []  # 512-sample segments: 14 of them
    (note,) = check_duration(run, 0.5)  # 2048-sample segments: 2 at 50 % overlap
    assert "only 2 Welch segment(s)" in note and "dof 3.89" in note


# --- orchestration ------------------------------------------------------------------------------------


def test_check_record_collects_notes_in_order():
    t = np.arange(N) / FS
    acc = accelerations(names=("deck", "handlebar"))
    acc["deck"] = acc["deck"] + STANDARD_GRAVITY
    acc["handlebar"][:3] = 50.0
    out = check_record(t, acc, declared_rate_hz=FS)
    assert out.sample_rate_hz == FS and list(out.channels) == ["deck", "handlebar"]
    assert out.notes[0].startswith("deck: removed DC offset")
    assert out.notes[1].startswith("handlebar: possible clipping")
    assert all(abs(x.mean()) < 1e-9 for x in out.channels.values())


def test_short_excursions_at_the_limit_are_clipping(tmp_path):
    """At 2 kHz a saturated hub sensor's excursions are mostly one or two samples long (no flat
    run of 3): the samples pile up at the limit, and the pile-up test counts them all."""
    x = np.random.default_rng(11).standard_normal(200_000)        # white: single-sample peaks
    clipped = np.clip(x, -2.5, 2.5)                                # 1.2 % at the limits
    tops = find_flat_tops(clipped)
    assert tops["max"][2] == np.count_nonzero(x >= 2.5) and tops["min"][2] == np.count_nonzero(x <= -2.5)
    with pytest.raises(FreqscootError, match="sensor saturated"):
        check_clipping("front_hub", clipped)


def test_quantised_peaks_are_not_a_pile_up():
    """A quantised, unsaturated signal may repeat its extreme code a few times; its tail still
    thins outwards, so no pile-up (a coarse 0.05 σ step, 100 000 samples, ten seeds)."""
    for seed in range(10):
        x = np.round(np.random.default_rng(seed).standard_normal(100_000) / 0.05) * 0.05
        assert check_clipping("deck", x) == [], seed
