"""Matching modes of two designs by shape: the modal assurance criterion (MAC).

A mode of a design variant is the "same physical mode" as a mode of the base design when
their shapes agree, whatever their frequency rank or label. The agreement is the MAC
(Allemang & Brown 1982; Allemang 2003, *The modal assurance criterion — twenty years of
use and abuse*, Sound and Vibration 37(8)),

    MAC(φ_a, φ_b) = |φ_aᴴ φ_b|² / ((φ_aᴴ φ_a)·(φ_bᴴ φ_b))          ∈ [0, 1],

evaluated here on **mass-weighted** shapes ``ψ_i = √m_i·φ_i``: the model mixes
translations [m] and rotations [rad], and an unweighted MAC would depend on the units;
with the mass weighting ``|ψ_i|²`` is the kinetic-energy share of DOF i, which
:class:`~freqscoot.model.modes.Mode` already carries (``kinetic_energy``). Shapes of
designs with different DOF sets (a variant adds a suspension or an isolation layer) are
compared on the DOFs both have.

The assignment of variant modes to base modes maximises the total MAC over one-to-one
pairings (Hungarian algorithm, :func:`scipy.optimize.linear_sum_assignment`), so two base
modes can never claim the same variant mode.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

#: MAC below which a pairing is not called the same mode [-]. Assumption: 0.5 is the
#: conventional boundary between "correlated" and "uncorrelated" shapes (Allemang 2003
#: quotes > 0.9 for consistent and < 0.05 for unrelated shapes; between them the pairing is
#: reported with its MAC so the user can judge).
MIN_MAC = 0.5


def weighted_shape(mode, dofs: Sequence[str]) -> np.ndarray:
    """Mass-weighted shape ``√(KE share)·e^{j·arg φ}`` of ``mode`` on ``dofs`` (complex, (n,)).

    ``mode`` is a :class:`~freqscoot.model.modes.Mode`; DOFs it lacks count as zero.
    """
    out = np.zeros(len(dofs), dtype=complex)
    for i, d in enumerate(dofs):
        if d in mode.shape:
            phi = complex(mode.shape[d])
            out[i] = np.sqrt(max(float(mode.kinetic_energy.get(d, 0.0)), 0.0)) * (phi / abs(phi) if phi != 0 else 0.0)
    return out


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """MAC matrix between the columns of ``a`` (n, p) and ``b`` (n, q) [-], shape (p, q).

    ``MAC_ij = |a_iᴴ b_j|² / ((a_iᴴ a_i)(b_jᴴ b_j))``; a zero column gives MAC 0.
    """
    a = np.asarray(a, dtype=complex)
    b = np.asarray(b, dtype=complex)
    num = np.abs(a.conj().T @ b) ** 2
    den = np.real(np.sum(a.conj() * a, axis=0))[:, None] * np.real(np.sum(b.conj() * b, axis=0))[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def mac_matrix(reference: Sequence, modes: Sequence) -> np.ndarray:
    """MAC between every reference mode (rows) and every mode (columns) on their common DOFs."""
    if not reference or not modes:
        return np.zeros((len(reference), len(modes)))
    common = [d for d in reference[0].shape if d in modes[0].shape]
    A = np.stack([weighted_shape(m, common) for m in reference], axis=1)
    B = np.stack([weighted_shape(m, common) for m in modes], axis=1)
    return mac(A, B)


@dataclass(frozen=True)
class ModeMatch:
    """One base mode and the variant mode that has its shape (or None)."""

    reference: object     #: the base design's Mode
    mode: object | None   #: the matched Mode of the other design, None if no MAC ≥ min_mac
    mac: float            #: MAC of the pairing [-] (0 when unmatched)


def assign(M: np.ndarray) -> np.ndarray:
    """Column assigned to each row maximising the summed MAC, −1 where none (rows > columns).

    Hungarian algorithm on ``−M`` (Kuhn 1955; :func:`scipy.optimize.linear_sum_assignment`).
    """
    M = np.asarray(M, dtype=float)
    out = np.full(M.shape[0], -1, dtype=int)
    if M.size:
        rows, cols = linear_sum_assignment(-M)
        out[rows] = cols
    return out


def match_modes(reference: Sequence, modes: Sequence, *, min_mac: float = MIN_MAC) -> list[ModeMatch]:
    """Match ``modes`` (a design variant's) to ``reference`` (the base design's) by shape.

    Parameters
    ----------
    reference, modes : sequence of Mode
        As returned by :func:`freqscoot.modes`.
    min_mac : float
        Pairings with a lower MAC [-] are reported as unmatched (``mode=None``).

    Returns
    -------
    list of ModeMatch
        One per reference mode, in the reference's order.
    """
    M = mac_matrix(reference, modes)
    cols = assign(M)
    out = []
    for i, ref in enumerate(reference):
        j = int(cols[i])
        if j >= 0 and M[i, j] >= min_mac:
            out.append(ModeMatch(ref, modes[j], float(M[i, j])))
        else:
            out.append(ModeMatch(ref, None, float(M[i, j]) if j >= 0 else 0.0))
    return out


def assign_rows(M: np.ndarray) -> np.ndarray:
    """One-to-one assignment for a batch of small score matrices (…, r, m), r <= m.

    Returns (…, r) column indices maximising the summed score per batch member, by
    enumerating the m!/(m−r)! injective assignments at once (exact, like :func:`assign`;
    vectorised over the batch for the few reference modes a sweep follows). Columns with
    score −inf are never chosen unless nothing else is left.
    """
    M = np.asarray(M, dtype=float)
    r, m = M.shape[-2:]
    perms = _injections(r, m)                                              # (P, r)
    total = sum(M[..., i, perms[:, i]] for i in range(r))                  # (…, P)
    return perms[np.argmax(total, axis=-1)]


@lru_cache(maxsize=32)
def _injections(r: int, m: int) -> np.ndarray:
    """All injective maps of r rows into m columns, (m!/(m−r)!, r) (cached: sweeps reuse them)."""
    from itertools import permutations

    out = np.array(list(permutations(range(m), r)), dtype=int).reshape(-1, r)
    out.flags.writeable = False
    return out


def follow_modes(reference: np.ndarray, shapes: np.ndarray, usable: np.ndarray):
    """Which mode of each batch member has each reference shape (mass-weighted MAC).

    Parameters
    ----------
    reference : ndarray (r, n)
        Mass-weighted reference shapes ``√m·φ`` (complex) of the base design.
    shapes : ndarray (…, n, m)
        Mass-weighted shapes of the batch's modes (columns), on the same DOFs.
    usable : ndarray (…, m) bool
        Columns that are vibration modes (one per conjugate pair).

    Returns
    -------
    index : ndarray (…, r) int
        Column of each reference's mode (optimal one-to-one assignment on the MAC).
    mac : ndarray (…, r)
        MAC of each pairing [-].
    """
    num = np.abs(reference.conj() @ shapes) ** 2                          # (…, r, m)
    den = (np.sum(np.abs(reference) ** 2, axis=-1)[:, None]
           * np.sum(np.abs(shapes) ** 2, axis=-2)[..., None, :])
    M = np.where(usable[..., None, :], num / np.where(den > 0, den, 1.0), -np.inf)
    # Only the usable columns compete: move them first and enumerate those (one per conjugate
    # pair: 6 of 12 eigenvalues for the base model, 120 instead of 1320 assignments).
    order = np.argsort(~usable, axis=-1, kind="stable")
    k = max(int(usable.sum(axis=-1).max(initial=0)), M.shape[-2])
    cand = order[..., :k]
    sub = np.take_along_axis(M, np.broadcast_to(cand[..., None, :], M.shape[:-1] + (k,)), -1)
    idx = np.take_along_axis(cand, assign_rows(sub), -1)
    return idx, np.take_along_axis(M, idx[..., None], -1)[..., 0]
