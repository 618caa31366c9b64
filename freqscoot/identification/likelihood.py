"""The Whittle likelihood of Welch spectra under the model, evaluated for batches of parameters.

Statistics
----------
A Welch estimate ``Ŝ`` with ν equivalent degrees of freedom (Welch 1967; Percival &
Walden 1993, eq. 292b, :func:`freqscoot.spectra.welch.welch_dof`) of a Gaussian record
with expected estimate ``S`` satisfies ``ν·Ŝ/S ~ χ²_ν`` (Bendat & Piersol 2010, sec.
8.5.4). Its log-density, up to terms free of ``S``, is the Whittle log-likelihood per
bin (Whittle 1953; Percival & Walden 1993, sec. 6.6)::

    ℓ_k = −(ν/2)·(ln S_k + Ŝ_k/S_k).

Neighbouring bins of a 50 %-overlap Hann estimate are correlated (correlation of the
two estimates ρ₁² = 4/9 one bin apart and ρ₂² = 1/36 two apart), so summing ``ℓ_k`` over
bins would count each bin's information about 1.94 times. The sum is divided by
``c = 1 + 2(ρ₁² + ρ₂²)`` — the variance of a sum of correlated scores relative to
independent ones, the same correction as the diagnosis's chi-square
(``BIN_CORRELATION``) — so that the curvature of ``ℓ = Σ w_k ℓ_k / c`` is the Fisher
information of the data (the sandwich ``H⁻¹VH⁻¹`` with ``V = c·H``). ``w_k ∈ [0, 1]`` are
the data's resolved-bin weights (bins whose estimate is mostly Hann side-lobe leakage
from elsewhere are copies of other bins, weight 0; see the diagnosis's
``resolved_weight``).

Why Whittle and not the chi-square of the log spectra: it is the exact χ²_ν density of
each bin (no log-bias correction, no normal approximation of ``ln χ²_ν``, which is skewed
for the small ν of short records), and the road level is profiled out in closed form:
with ``S = g·B(θ)`` the maximum over ``g = G_d(n0)`` [m³] is ``ĝ = Σw Ŝ/B / Σw`` and

    ℓ_p(θ) = −(ν/2c)·[N_w·ln ĝ(θ) + Σ w ln B(θ) + N_w],   N_w = Σ w.

Its weakness: the ``Ŝ/S`` term is not robust to content the model lacks (a sensor-noise
floor, lines, an added mode): such bins pull the fit. Identify over a band the model
explains (the diagnosis says which).

The model seen by a Welch estimate
----------------------------------
``B_c(f_k; θ)`` is the expected Welch estimate of channel c at unit road level: the
model's ``|h_c(f)|²·G(f)`` (front + delayed rear, paper Eq. 3 with the ISO 8608 road of
paper Eq. 2 at ``G_d(n0) = 1``) on a fine grid of Δf/4 cells, convolved with the full Hann
kernel (``welch_kernel_matrix`` of the diagnosis), so resonance peaks and the road
cut-off ``v/λ_min`` are seen through the window as the data see them. The cell holding a
road band edge gets the fraction of its width inside the band, so the model varies
smoothly with the speed. The batch is assembled in one call
(:func:`freqscoot.model.assembly.assemble` with arrays) and evaluated by
:func:`freqscoot.model.response.road_power`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from ..config import Config
from ..errors import FreqscootError
from ..model.assembly import assemble, static_state
from ..model.response import modal_form, road_power
from ..road import temporal_psd


#: What the identification reuses from the diagnosis's Welch-estimator stages, and where.
_FROM_DIAGNOSIS = {"welch_kernel_matrix": "expected", "FINE_SUBDIVISION": "expected",
                   "KERNEL_MARGIN_BINS": "expected", "BIN_CORRELATION": "spectra", "measured_spectra": "spectra",
                   "resolved_weight": "spectra", "operating_config": "road_level", "error_db": "road_level",
                   "speed_ratios": "road_level"}


@cache
def diagnosis_name(name: str):
    """``name`` from the diagnosis's Welch-estimator modules (:data:`_FROM_DIAGNOSIS`).

    Imported on first use, not at import time, so that the diagnosis can import this
    package (for its calibration intervals) without an import cycle.
    """
    return getattr(importlib.import_module(f"freqscoot.diagnosis.{_FROM_DIAGNOSIS[name]}"), name)


@dataclass(frozen=True, eq=False)
class WelchData:
    """Measured Welch spectra to identify from.

    Attributes
    ----------
    channels : tuple of str
        Model output names of the rows (``front_hub``, ``rear_hub``, ``deck``, ``handlebar``).
    frequency_hz : (nb,) ndarray
        Bin frequencies [Hz], uniformly spaced by ``df_hz``.
    psd : (n_channels, nb) ndarray
        Welch estimates [(m/s²)²/Hz].
    dof : float
        Equivalent degrees of freedom ν [-].
    weight : (n_channels, nb) ndarray
        Weight of each channel-bin in the likelihood [0-1] (default 1).
    """

    channels: tuple
    frequency_hz: np.ndarray
    psd: np.ndarray
    dof: float
    weight: np.ndarray = field(default=None)

    def __post_init__(self):
        f = np.asarray(self.frequency_hz, dtype=float)
        S = np.atleast_2d(np.asarray(self.psd, dtype=float))
        if f.ndim != 1 or f.size < 8 or np.any(np.diff(f) <= 0):
            raise FreqscootError("frequency_hz", f.shape, "must be >= 8 increasing bin frequencies")
        if S.shape != (len(self.channels), f.size):
            raise FreqscootError("psd", S.shape, f"must be (n_channels, n_bins) = ({len(self.channels)}, {f.size})")
        if not np.all(np.isfinite(S)) or np.any(S <= 0):
            raise FreqscootError("psd", "values", "must be finite and > 0")
        if not (np.isfinite(self.dof) and self.dof > 0):
            raise FreqscootError("dof", self.dof, "must be > 0")
        w = np.ones_like(S) if self.weight is None else np.broadcast_to(np.asarray(self.weight, float), S.shape)
        object.__setattr__(self, "frequency_hz", f)
        object.__setattr__(self, "psd", S)
        object.__setattr__(self, "weight", np.clip(w, 0.0, 1.0))

    @property
    def df_hz(self) -> float:
        return float(self.frequency_hz[1] - self.frequency_hz[0])

    def below(self, f_max_hz: float) -> "WelchData":
        """The bins at or below ``f_max_hz`` [Hz]."""
        k = self.frequency_hz <= f_max_hz
        if k.sum() < 8:
            raise FreqscootError("band", f"up to {f_max_hz:.3g} Hz", "holds fewer than 8 Welch bins")
        return WelchData(self.channels, self.frequency_hz[k], self.psd[:, k], self.dof, self.weight[:, k])


def bin_correlation() -> float:
    """``c = 1 + 2(ρ₁² + ρ₂²)`` [-] of 50 %-overlap Hann bins (the diagnosis's ``BIN_CORRELATION``)."""
    return float(diagnosis_name("BIN_CORRELATION"))


#: Configurations per batched evaluation (memory bound; cf. ``freqscoot.metrics.evaluate``'s chunk).
CHUNK = 64


class SpectralModel:
    """Expected Welch estimates of the model at unit road level for batches of parameter values.

    Parameters
    ----------
    data : WelchData
    config : Config
        The model at the run's operating point; parameters not freed keep its values.
    paths : sequence of str
        Dotted paths of the free parameters (the columns of the batches).
    additive : (n_channels, nb) ndarray, optional
        A fixed part of the expected Welch estimate not scaled by the road level
        [(m/s²)²/Hz], already as the estimator sees it (e.g. the diagnosis's lines and
        noise floor, ``Context.additive``).
    multiplier : callable, optional
        ``multiplier(f_fine) -> (n_channels, n_fine)`` or ``(n_fine,)`` factor [-] on
        ``|h_c|²·G`` before the Welch kernel (e.g. added modes, a contact-patch filter).
    speed_bins : (ratios, weights), optional
        A ride at varying speed (issue #9): speed bins as ratios ``v_k / v`` [-] to the
        configuration's (or the free) ``speed_kmh`` and their time shares ``w_k`` [-]. The
        expected spectrum is then the time-weighted mixture ``Σ_k w_k·|h(f; v_k)|²·G_d(f/v_k)/v_k``
        (the road is stationary in distance), as in the diagnosis
        (:meth:`freqscoot.diagnosis.road_level.Context.unit_batch`). The mechanics do not depend
        on the speed, so each batch is assembled once; the wheelbase delay ``p/v_k`` and the road
        are evaluated per bin. None: one steady speed.
    """

    def __init__(self, data: WelchData, config: Config, paths, *, additive=None, multiplier=None,
                 speed_bins=None):
        from ..spectra.speed_mixture import check_speed_bins

        self.speed_bins = None if speed_bins is None else check_speed_bins(*speed_bins)
        self.data = data
        self.additive = None if additive is None else np.broadcast_to(np.asarray(additive, float), data.psd.shape)
        self.config = config
        self.paths = tuple(paths)
        self.base = config.flat()
        self.base.pop("road_class", None)
        # Free parameters the configuration derives (rider size) or defaults (factors of 1).
        self.base.update({k: float(config[k]) for k in self.paths if k not in self.base})
        f, df = data.frequency_hz, data.df_hz
        sub, margin = diagnosis_name("FINE_SUBDIVISION"), diagnosis_name("KERNEL_MARGIN_BINS")
        self.cell = df / sub
        n_fine = int(np.ceil((f[-1] + margin * df) / self.cell))
        self.f_fine = (np.arange(n_fine) + 0.5) * self.cell
        self.kernel_t = np.ascontiguousarray(diagnosis_name("welch_kernel_matrix")(f, df, self.f_fine, self.cell).T)
        self.multiplier = None if multiplier is None else np.asarray(multiplier(self.f_fine), dtype=float)
        self.evaluations = 0      #: configurations evaluated so far (for the benchmark)
        self.calls = 0            #: batched calls so far

    def parameters(self, X) -> dict:
        """Flat parameter mapping with the free columns of ``X`` (B, p) as arrays (B,)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        par = dict(self.base)
        for j, p in enumerate(self.paths):
            par[p] = X[:, j]
        if not self.paths:
            par["speed_kmh"] = np.full(X.shape[0], float(self.base["speed_kmh"]))
        return par

    def road(self, par) -> np.ndarray:
        """Temporal road PSD at unit ``G_d(n0)`` on the fine grid, band edges cell-exact, (B, n_fine) [m²/Hz per m³]."""
        n = np.shape(par["speed_kmh"])[0] if np.ndim(par["speed_kmh"]) else 1
        v = np.broadcast_to(np.asarray(par["speed_kmh"], dtype=float), (n,))[:, None] / 3.6
        w = np.asarray(par["road_waviness"], dtype=float)[..., None]
        lo = v / np.asarray(par["lambda_max_m"], dtype=float)[..., None]
        hi = v / np.asarray(par["lambda_min_m"], dtype=float)[..., None]
        f, h = self.f_fine[None, :], self.cell
        G = temporal_psd(np.clip(f, lo, hi), v, 1.0, w)
        return G * np.clip((hi - (f - 0.5 * h)) / h, 0.0, 1.0) * np.clip((f + 0.5 * h - lo) / h, 0.0, 1.0)

    def spectra(self, g, B) -> np.ndarray:
        """Model spectra ``S = g·B + A`` [(m/s²)²/Hz] for levels ``g`` (…,) and unit estimates ``B`` (…, nc, nb)."""
        S = np.asarray(g)[..., None, None] * B
        return S if self.additive is None else S + self.additive

    def _patch_gains(self, par, speeds_m_s):
        """Per-wheel contact-patch gains (front, rear), each (…, n_fine) [-], at ``speeds_m_s``
        (n,) or (K, n) [m/s], or None under ``short_wavelength = "cutoff"``.

        Under ``"enveloping"`` each tire feels the road averaged over its own contact patch
        (:func:`freqscoot.enveloping.wheel_gains`, lengths from each member's static deflection),
        as in :func:`freqscoot.psd` and the diagnosis (``Context.transfer_speeds``); λ_min is then
        a numerical limit only. Without these gains a run of an enveloping case was fitted as if
        its road were cut at λ_min: on the ``design-suspension-isolation`` case's own runs the front
        tire damping went to its 20 N·s/m bound (truth 80) and the rider mass to 47-48 kg (truth 70).
        """
        from ..enveloping import model_of, wheel_gains

        if model_of(par) != "enveloping":
            return None
        with np.errstate(all="ignore"):
            return wheel_gains(par, static_state(par, check=False), self.f_fine, speeds_m_s)

    def unit_psd(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Expected Welch estimates ``B`` at unit road level for each row of ``X`` (see :meth:`_unit_psd`).

        Evaluated in chunks of :data:`CHUNK` configurations: each chunk is one batched
        assembly and modal evaluation, and keeps the temporaries of the frequency sweep
        (≈ chunk × 14 × 2 × n_fine doubles) near cache size.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[0] <= CHUNK:
            return self._unit_psd(X)
        parts = [self._unit_psd(X[i:i + CHUNK]) for i in range(0, X.shape[0], CHUNK)]
        return np.concatenate([b for b, _ in parts]), np.concatenate([v for _, v in parts])

    def _unit_psd(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Expected Welch estimates ``B`` at unit road level for each row of ``X``.

        Returns
        -------
        B : (n_batch, n_channels, nb) ndarray [(m/s²)²/Hz per m³]
        valid : (n_batch,) bool
            False where the configuration is not physical (a tire unloaded, an unstable
            model, a position beyond the wheelbase); such rows of ``B`` are NaN.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        n = X.shape[0]
        par = self.parameters(X)
        with np.errstate(all="ignore"):
            st = static_state(par, check=False)
        load = np.broadcast_to(st.load_front_n, (n,)), np.broadcast_to(st.load_rear_n, (n,))
        valid = (load[0] > 0) & (load[1] > 0) & np.all(np.isfinite(X), axis=1)
        for name in ("frame.deck_x_m", "frame.handlebar_x_m", "frame.cg_x_m"):
            valid &= np.broadcast_to(par[name], (n,)) <= np.broadcast_to(par["wheelbase_m"], (n,))
        if not valid.all():
            # Invalid rows get the base values so that the batch assembles; NaN afterwards.
            ok = valid.copy()
            par = {k: (np.where(ok, v, self.base[k]) if k in self.paths else v) for k, v in par.items()}
        model = assemble(par)
        mf = modal_form(model)
        valid &= np.all(mf.eigenvalues.real < 0, axis=-1)
        idx = [model.outputs.index(c) for c in self.data.channels]
        v = np.broadcast_to(np.asarray(par["speed_kmh"], dtype=float), (n,))
        if self.speed_bins is None:
            gains = self._patch_gains(par, v / 3.6)
            P = road_power(mf, self.f_fine, model.delay_s, idx, np.float64, gains)   # (n, nc, n_fine)
            P *= self.road(par)[:, None, :]
        else:
            ratios, weights = self.speed_bins
            # Bins × members in one call: the delay p/v_k per bin, the road at v_k.
            tau = np.broadcast_to(model.delay_s, (n,))[None, :] / ratios[:, None]
            gains = self._patch_gains(par, ratios[:, None] * v[None, :] / 3.6)
            Pk = road_power(mf, self.f_fine, tau, idx, np.float64, gains)       # (K, n, nc, n_fine)
            roads = np.stack([self.road({**par, "speed_kmh": v * r}) for r in ratios])   # (K, n, n_fine)
            P = np.einsum("k,kncf,knf->ncf", weights, Pk, roads)
        if self.multiplier is not None:
            P *= self.multiplier
        B = P @ self.kernel_t                                                   # (n, nc, nb)
        B[~valid] = np.nan
        self.evaluations += n
        self.calls += 1            # chunks of one batch count separately
        return B, valid


def profile_level(data: WelchData, B: np.ndarray, A=None, iterations: int = 20) -> np.ndarray:
    """Maximum-likelihood road level [m³] per batch row (…,) for ``S = g·B + A``.

    Without an additive part ``A`` the closed form ``ĝ = Σw·Ŝ/B / Σw``; with one, Fisher
    scoring in ``ln g`` from the closed form of ``Ŝ − A`` (score ``Σ w (Ŝ/S − 1)·gB/S``,
    information ``Σ w (gB/S)²``), until the step is below 1e-9.
    """
    w = data.weight
    g = np.sum(w * data.psd / B, axis=(-2, -1)) / np.sum(w)
    if A is None:
        return g
    g = np.maximum(np.sum(w * np.maximum(data.psd - A, 0.01 * data.psd) / B, axis=(-2, -1)) / np.sum(w), 1e-300)
    lg = np.log(g)
    for _ in range(iterations):
        gB = np.exp(lg)[..., None, None] * B
        S = gB + A
        f = gB / S
        step = np.sum(w * (data.psd / S - 1.0) * f, axis=(-2, -1)) / np.maximum(np.sum(w * f * f, axis=(-2, -1)), 1e-300)
        lg = lg + np.clip(np.nan_to_num(step), -5.0, 5.0)
        if np.all(np.abs(np.nan_to_num(step)) < 1e-9):
            break
    return np.exp(lg)


def whittle(data: WelchData, S: np.ndarray) -> np.ndarray:
    """Bin-correlation-corrected Whittle log-likelihood ``Σ w·ℓ_k / c`` of model spectra ``S`` (…, nc, nb)."""
    w = data.weight
    with np.errstate(all="ignore"):
        ll = -0.5 * data.dof / bin_correlation() * np.sum(w * (np.log(S) + data.psd / S), axis=(-2, -1))
    return np.where(np.isfinite(ll), ll, -np.inf)


def profile_loglik(data: WelchData, B: np.ndarray, A=None) -> tuple[np.ndarray, np.ndarray]:
    """Profile log-likelihood over the road level and the level itself, per batch row: (ℓ_p, ĝ).

    ``B`` (…, nc, nb) the expected estimates at unit road level; ``A`` (nc, nb) an optional
    additive part of the model [(m/s²)²/Hz] (lines, a noise floor) that the level does not scale.
    """
    with np.errstate(all="ignore"):
        B = np.maximum(B, 1e-300)
        g = profile_level(data, B, A)
        S = g[..., None, None] * B + (0.0 if A is None else A)
        ll = whittle(data, S)
    return ll, g
