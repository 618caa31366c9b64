"""The second-order-section modal sum against a direct solve, for any mix of real and complex poles."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from freqscoot.model.response import ModalForm, _complex, _pair_sum, road_power, road_response

F = np.geomspace(0.3, 300.0, 97)


def _system(seed: int, n_complex: int, n_real_pairs: int, same_wd: bool = False):
    """Random stable real (A, B_u, B_u̇, C, D_u, D_u̇) with the requested pole mix;
    ``same_wd``: every complex pair has the same damped frequency (equal |Im λ|)."""
    rng = np.random.default_rng(seed)
    blocks = []
    wd = rng.uniform(2, 1500)
    for _ in range(n_complex):
        wn, zeta = rng.uniform(2, 1500), rng.uniform(0.005, 0.9)
        s, w = -zeta * wn, wn * np.sqrt(1 - zeta ** 2)
        if same_wd:
            s, w = -rng.uniform(0.5, 200), wd
        blocks.append(np.array([[s, w], [-w, s]]))
    for _ in range(2 * n_real_pairs):
        blocks.append(np.array([[-rng.uniform(1, 2000)]]))
    m = sum(b.shape[0] for b in blocks)
    J = np.zeros((m, m))
    i = 0
    for b in blocks:
        J[i:i + b.shape[0], i:i + b.shape[0]] = b
        i += b.shape[0]
    # A well-conditioned similarity (cond ≤ 4), so the reference solve is itself accurate.
    P = np.linalg.qr(rng.normal(size=(m, m)))[0] * rng.uniform(0.5, 2.0, size=m)
    A = P @ J @ np.linalg.inv(P)
    ny = 3
    return (A, rng.normal(size=(m, 2)), rng.normal(size=(m, 2)), rng.normal(size=(ny, m)),
            rng.normal(size=(ny, 2)), rng.normal(size=(ny, 2)))


def _modal(A, Bu, Bd, C, Du, Dd) -> ModalForm:
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    return ModalForm(lam, V, C @ V, W @ Bu, W @ Bd, Du + 0j, Dd + 0j)


def _direct(A, Bu, Bd, C, Du, Dd):
    """H(s) = C (sI − A)⁻¹ (B_u + s B_u̇) + D_u + s D_u̇ by a dense solve per frequency (nf, ny, 2)."""
    s = 2j * np.pi * F
    eye = np.eye(A.shape[0])
    X = np.linalg.solve(s[:, None, None] * eye - A, Bu + s[:, None, None] * Bd)
    return C @ X + Du + s[:, None, None] * Dd


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n_complex=st.integers(0, 4), n_real_pairs=st.integers(0, 3))
def test_pair_sum_equals_direct_solve(seed, n_complex, n_real_pairs):
    if n_complex + n_real_pairs == 0:
        n_complex = 1
    sys_ = _system(seed, n_complex, n_real_pairs)
    H = _complex(_pair_sum(_modal(*sys_), F))
    ref = _direct(*sys_)
    scale = np.max(np.abs(ref), axis=0, keepdims=True)
    assert np.max(np.abs(H - ref) / scale) < 1e-9


def test_road_power_is_the_squared_road_response_in_single_precision():
    sys_ = _system(7, 3, 1)
    mf = _modal(*sys_)
    tau = np.array([0.0, 0.031, 0.125])
    mf_b = ModalForm(*(np.broadcast_to(x, (3,) + x.shape) for x in
                       (mf.eigenvalues, mf.vectors, mf.CV, mf.WBu, mf.WBd, mf.Du, mf.Dd)))
    h = road_response(mf_b, F, tau)                                       # (3, nf, ny)
    S = road_power(mf_b, F, tau)                                          # (3, ny, nf) float32
    ref = np.swapaxes(np.abs(h) ** 2, -1, -2)
    assert S.dtype == np.float32
    assert np.max(np.abs(S - ref) / ref.max(axis=-1, keepdims=True)) < 1e-4
    # τ = 0: the two inputs simply add.
    H = _complex(_pair_sum(mf, F))
    assert np.allclose(h[0], H[..., 0] + H[..., 1])


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_pair_sum_does_not_depend_on_the_solver_s_eigenvalue_order(seed):
    """Conjugates need not arrive adjacent: any permutation of the modes gives the same response,
    also when several pairs share one damped frequency (|Im λ| ties)."""
    sys_ = _system(seed % 1000, 3, 2, same_wd=seed % 2 == 0)
    mf = _modal(*sys_)
    p = np.random.default_rng(seed).permutation(mf.eigenvalues.size)
    shuffled = ModalForm(mf.eigenvalues[p], mf.vectors[:, p], mf.CV[:, p], mf.WBu[p], mf.WBd[p], mf.Du, mf.Dd)
    H0, H1 = _complex(_pair_sum(mf, F)), _complex(_pair_sum(shuffled, F))
    assert np.max(np.abs(H1 - H0)) <= 1e-9 * np.max(np.abs(H0))
