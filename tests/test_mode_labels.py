"""Mode labels by character: never duplicated, mixed near a veering; metrics and sweeps follow
the base design's modes by shape (MAC)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import linear_sum_assignment

import freqscoot as fs
from freqscoot.metrics import evaluate
from freqscoot.model.matching import assign_rows, match_modes
from freqscoot.model.modes import MIX_MARGIN, by_character

CASE = "paper-2.5bar-23kmh"


def check_labels(ms):
    labels = [m.label for m in ms]
    assert len(set(labels)) == len(labels), labels
    assert len({m.character for m in ms}) == len(ms)
    by_label = {m.label: m for m in ms}
    for m in ms:
        assert m.label.split("+")[0] == m.character
        assert sum(m.shares.values()) == pytest.approx(1.0, abs=1e-4)
        if m.mixed:
            a, b = m.label.split("+")
            partner = by_label.get(f"{b}+{a}")
            assert partner is not None and partner.mixed, labels      # mixed modes come in pairs
            assert m.note and b in m.note
            margin = m.shares[a] + partner.shares[b] - m.shares[b] - partner.shares[a]
            assert margin < MIX_MARGIN
        else:
            assert not m.note


#: The rider of the issue's example: 80 kg values fixed (explicit values win over the derived
#: ones), which put the pitch / upper-body veering at 70-80 kg (docs/modes.md).
FIXED_RIDER = {"rider.pitch_inertia_kgm2": 3.0, "rider.ankle_stiffness_Nm_rad": 2550.0}


@pytest.mark.parametrize("fixed, lo, hi", [(True, 70.0, 80.0), (False, 50.0, 70.0)],
                         ids=["issue-example-fixed-rider", "derived-rider"])
def test_labels_through_the_pitch_upper_body_veering(fixed, lo, hi):
    cfg = fs.load_config(CASE).replace(**(FIXED_RIDER if fixed else {}))
    seen_mixed = []
    for M in np.arange(lo, hi + 0.5, 1.0):
        ms = fs.modes(cfg.replace(rider_mass_kg=float(M)))
        check_labels(ms)
        low = sorted(ms, key=lambda m: m.frequency_hz)[:2]
        assert {m.character for m in low} == {"pitch", "rider_upper"}
        if low[0].mixed:
            seen_mixed.append(M)
            assert low[1].mixed
    # Mixed inside the range, plain at both ends (docs/modes.md).
    assert seen_mixed and lo < min(seen_mixed) and max(seen_mixed) < hi


@settings(max_examples=40, deadline=None)
@given(mass=st.floats(4, 30), cg=st.floats(0.3, 0.7), ankle=st.floats(500, 6000), rider=st.floats(45, 130),
       pressure=st.floats(1.5, 2.5), damp=st.floats(20, 800), inertia=st.floats(0.3, 5.0))
def test_labels_unique_and_reciprocal_under_random_designs(mass, cg, ankle, rider, pressure, damp, inertia):
    cfg = fs.load_config(CASE).replace(**{"frame.mass_kg": mass, "frame.cg_x_m": cg, "rider.ankle_stiffness_Nm_rad": ankle,
                                          "rider_mass_kg": rider, "tire_pressure_bar": pressure,
                                          "tires.damping_rear_Ns_m": damp, "frame.pitch_inertia_kgm2": inertia})
    check_labels(fs.modes(cfg))


def test_design_options_labels():
    check_labels(fs.modes("design-suspension-isolation"))


@settings(max_examples=60, deadline=None)
@given(r=st.integers(1, 4), extra=st.integers(0, 3), seed=st.integers(0, 2 ** 31 - 1))
def test_batched_assignment_is_optimal(r, extra, seed):
    M = np.random.default_rng(seed).uniform(0, 1, (5, r, r + extra))
    idx = assign_rows(M)
    for b in range(M.shape[0]):
        rows, cols = linear_sum_assignment(-M[b])
        assert len(set(idx[b])) == r
        assert M[b, np.arange(r), idx[b]].sum() == pytest.approx(M[b, rows, cols].sum(), abs=1e-12)


def test_metric_mode_columns_follow_the_base_modes_by_shape():
    """mode.*_hz = the variant's mode that match_modes pairs with the base's, through the veering."""
    base = fs.modes(CASE)
    ref = by_character(base)
    masses = np.linspace(60.0, 100.0, 9)
    r = evaluate(CASE, {"rider_mass_kg": masses})
    for i, M in enumerate(masses):
        ms = fs.modes(fs.load_config(CASE).replace(rider_mass_kg=float(M)))
        pairs = {mm.reference.character: mm for mm in match_modes(base, ms, min_mac=0.0)}
        for ch in ("pitch", "front_wheel", "rear_wheel"):
            assert r[f"mode.{ch}_hz"][i] == pytest.approx(pairs[ch].mode.frequency_hz, rel=1e-9), (M, ch)
            assert r[f"mode.{ch}_mac"][i] == pytest.approx(pairs[ch].mac, abs=1e-6)
    assert r["mode.pitch_mac"][4] == pytest.approx(1.0)          # the base itself (80 kg)
    assert ref["pitch"].frequency_hz == pytest.approx(r["mode.pitch_hz"][4])


def test_sweep_says_which_mode_a_column_follows_and_flags_the_veering():
    from freqscoot.sweeps import sweep

    ds = sweep(CASE, grid={"rider_mass_kg": np.linspace(60, 100, 5)})
    assert "pitch mode" in ds["mode.pitch_hz"].attrs["follows"]
    assert "veering" in ds["mode.pitch_hz"].attrs and "pitch" in ds.attrs["mode_veering"]
    # The wheel modes keep their shape over the rider masses: no flag.
    assert "veering" not in ds["mode.front_wheel_hz"].attrs
    narrow = sweep(CASE, grid={"speed_kmh": [15.0, 25.0]})           # speed does not change the modes
    assert "mode_veering" not in narrow.attrs
