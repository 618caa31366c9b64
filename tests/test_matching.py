"""Mode matching by the mass-weighted MAC (freqscoot.model.matching)."""

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import freqscoot as fs
from freqscoot.model.matching import assign, mac, mac_matrix, match_modes


def test_mac_limits():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 3)) + 1j * rng.normal(size=(6, 3))
    M = mac(a, a * (2 - 3j))            # a shape times any complex scale is the same shape
    assert np.allclose(np.diag(M), 1.0)
    assert np.all((M >= -1e-12) & (M <= 1 + 1e-12))
    e = np.eye(4)
    assert np.allclose(mac(e, e), np.eye(4))   # orthogonal shapes: MAC 0 off the diagonal
    assert mac(np.zeros((3, 1)), e[:3, :1])[0, 0] == 0.0


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 6), st.integers(0, 3), st.integers(0, 2**31 - 1))
def test_assignment_is_the_brute_force_optimum(n_rows, extra_cols, seed):
    M = np.random.default_rng(seed).uniform(size=(n_rows, n_rows + extra_cols))
    cols = assign(M)
    best = max(sum(M[i, p[i]] for i in range(n_rows))
               for p in itertools.permutations(range(M.shape[1]), n_rows))
    assert len(set(cols)) == n_rows
    assert np.isclose(sum(M[i, cols[i]] for i in range(n_rows)), best)


def test_case_matches_itself_in_any_order():
    ms = fs.modes("paper-2.5bar-23kmh")
    shuffled = ms[::-1]
    for m in match_modes(ms, shuffled):
        assert m.mode is m.reference or m.mode.label == m.reference.label
        assert m.mac > 0.999


def test_variant_with_extra_dofs_keeps_the_physical_modes():
    base = fs.modes("paper-2.5bar-23kmh")
    variant = fs.modes("design-suspension-isolation")
    M = mac_matrix(base, variant)
    assert M.shape == (len(base), len(variant))
    pitch = [m for m in match_modes(base, variant) if m.reference.label == "pitch"][0]
    assert pitch.mode is not None and abs(pitch.mode.frequency_hz - pitch.reference.frequency_hz) < 1.5
