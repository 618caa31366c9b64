"""Stage 2 of the diagnosis: the model at the run's operating point and the road level.

The road under a measured run is unknown. The paper's own argument (Section 4) is that
the *shape* of the acceleration PSD is the same for every ISO 8608 class and only the
*level* differs, so ``G_d(n0)`` is fitted first, by least squares in log over the
trusted band, all channels together, and the class follows from it. :class:`Context`
holds a measured spectrum (:mod:`.spectra`) with the machinery to evaluate a model state
(:mod:`.expected`) as a Welch estimate and to score it; every later stage works on it.

The model is compared as a Welch estimate: its PSD convolved with the full Hann kernel
(:func:`~freqscoot.diagnosis.expected.welch_kernel_matrix`), so above the road cut-off
``v/λ_min`` it predicts the estimator's side-lobe leakage, as the data shows it, not zero.
Residuals are clipped at ±``CLIP_DB`` = 30 dB, so a band where the data has content the
model lacks (road above the model's ``v/λ_min``) counts as a finite, large miss.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import polygamma, psi

from ..analysis import check_stable
from ..enveloping import model_of, wheel_gains
from ..model.assembly import OUTPUTS, assemble, static_state
from ..model.response import modal_form, road_power
from ..config import CASES, Config, load_config
from ..linearity import psd_deviation_db
from ..road import below_classes_note, class_level, classify, temporal_psd
from ..spectra.speed_mixture import check_speed_bins
from .expected import (FINE_SUBDIVISION, KERNEL_MARGIN_BINS, ModelState, envelope_factor, line_kernel,
                       longwave_factor, low_shape, mode_factor, rolloff_factor, welch_kernel_matrix, wheelbase_mixture)
from .spectra import (_CLIP, BAND_HZ, BIN_CORRELATION, CLIP_DB, RESOLUTION_HZ, MeasuredSpectra, measured_spectra,
                      resolved_weight)

_DB = 10.0 / np.log(10.0)


def operating_config(config, run) -> Config:
    """The model configuration at the run's operating point (speed, pressure, rider mass).

    Parameters
    ----------
    config : str, Path or Config, optional
        Model case; ``None`` picks the paper case nearest in tire pressure.
    run : MeasuredRun
    """
    if config is None:
        config = CASES[0] if run.tire_pressure_bar >= 2.0 else CASES[1]
    cfg = load_config(config)
    return cfg.replace(speed_kmh=float(run.speed_kmh), tire_pressure_bar=float(run.tire_pressure_bar),
                       rider_mass_kg=float(run.rider_mass_kg))


def bin_ratios(speed_m_s, reference_m_s: float) -> tuple:
    """Speed bins of the samples ``speed_m_s`` [m/s] as ``(v_k / reference, w_k)``
    (:func:`freqscoot.measured.speed.speed_bins`; ``reference_m_s`` [m/s])."""
    from ..measured.speed import speed_bins

    v, w = speed_bins(speed_m_s)
    return v / float(reference_m_s), w


def speed_ratios(run):
    """``(v_k / v_mean, w_k)`` of a run with a speed trace, else None (one steady speed)."""
    if getattr(run, "speed_samples_m_s", None) is None:
        return None
    return bin_ratios(run.speed_samples_m_s, float(run.speed_kmh) / 3.6)


#: Memory bound [bytes] of the transfer-function cache a context (and its halves) share.
_CACHE_BYTES = 256 * 2 ** 20
#: Configuration paths that change only the tires' contact-patch filter, not the mechanics.
_PATCH_KEYS = frozenset({"enveloping_scale", "enveloping_length_m"})


class Context:
    """A measured spectrum with the machinery to evaluate and score model states on it.

    Transfer functions ``|h_c|²`` are cached per configuration, so fits that only change
    the road, modes, lines or noise cost array arithmetic only.
    """

    def __init__(self, spectra: MeasuredSpectra, cache: dict | None = None, record=None, speed_bins=None):
        self.spectra = spectra
        # Varying speed (issue #9): (v_k / v_mean, w_k) of the ride; the road input is the
        # time-weighted mixture over them at the state's speed (None: one steady speed).
        self.speed_bins = None if speed_bins is None else check_speed_bins(*speed_bins)
        #: The model as the user gave it (set by :meth:`initial_state`).
        self.base_config = None
        #: The time record (``channels`` {location: (n,)} [m/s²], ``sample_rate_hz``) for
        #: detectors that need more than the Welch spectrum (the harmonic F-test); or None.
        self.record = record
        #: Per-context results of state-independent detectors.
        self.memo: dict = {}
        self.channels = spectra.channels
        self.f = spectra.frequency_hz
        self.df = spectra.df_hz
        # Fine grid: cells of Δf/FINE_SUBDIVISION tiling [0, last bin + KERNEL_MARGIN_BINS·Δf],
        # and the full Welch kernel from it to the bins (expected.welch_kernel_matrix).
        self.cell = self.df / FINE_SUBDIVISION
        n_fine = int(np.ceil((self.f[-1] + KERNEL_MARGIN_BINS * self.df) / self.cell))
        self.f_fine = (np.arange(n_fine) + 0.5) * self.cell
        self.kernel = welch_kernel_matrix(self.f, self.df, self.f_fine, self.cell)
        nu = spectra.dof
        self.bias = float(psi(nu / 2) - np.log(nu / 2))
        self.var = float(polygamma(1, nu / 2))
        self.lnS = np.log(spectra.psd) - self.bias
        self.weight = resolved_weight(spectra)
        self.n_eff = float(np.sum(self.weight)) / BIN_CORRELATION
        # Shareable between contexts with the same bins (e.g. the two halves of a record).
        self._cache: dict = {} if cache is None else cache
        self._flat: dict = {}
        self._broadband: dict = {}
        self._modal: dict = {}
        self._lines: dict = {}
        self._plain: dict = {}
        self._flat_keys: dict = {}

    # -- model evaluation
    def flat(self, cfg) -> dict:
        """``cfg.flat()``, memoised per configuration object (it is immutable)."""
        hit = self._flat.get(id(cfg))
        if hit is None or hit[0] is not cfg:
            if len(self._flat) > 512:
                self._flat.clear()
            hit = self._flat[id(cfg)] = (cfg, cfg.flat())
        return hit[1]

    def _flat_key(self, cfg) -> tuple:
        """The configuration's parameters but the speed, sorted (a cache key), memoised per configuration object."""
        hit = self._flat_keys.get(id(cfg))
        if hit is None or hit[0] is not cfg:
            if len(self._flat_keys) > 512:
                self._flat_keys.clear()
            hit = self._flat_keys[id(cfg)] = (cfg, tuple(sorted((k, v) for k, v in self.flat(cfg).items()
                                                                if k != "speed_kmh")))
        return hit[1]

    def transfer(self, cfg) -> np.ndarray:
        """``|h_c(f)|²`` [(m/s²)²/m²·Hz/Hz] on the fine grid, (n_channels, n_fine)."""
        return self.transfer_speeds(cfg, {}, np.array([[float(cfg["speed_kmh"]) / 3.6]]))[0, 0]

    def transfer_speeds(self, cfg, overrides: dict, speeds_m_s, coherence: float = 1.0) -> np.ndarray:
        """``|h_c(f; v)|²`` on the fine grid, (K, B, n_channels, n_fine), for a batch of
        configurations at K speeds each.

        ``overrides`` {config path: (B,) values} replaces parameters of ``cfg`` (one
        :func:`~freqscoot.model.assembly.assemble` call for the batch); ``speeds_m_s`` (K, B)
        [m/s]. Speed enters the model only through the wheelbase delay ``τ = p/v``, so the
        modal form is built once per configuration and the K delays are one broadcast of
        :func:`~freqscoot.model.response.road_power` (double precision):
        ``|H_f + H_r·e^{−j2πfτ}|²``, :func:`freqscoot.psd`'s form. Cached (read-only) on the
        configuration, the overrides and the speeds: fits that move only the road, modes,
        lines or noise, and scans that recur on an unchanged configuration (the round after
        a road, line or noise finding; the split-half refits, whose contexts share the cache).
        ``coherence`` ρ < 1: the delayed sum averaged over a front-rear phase uncertainty
        (:func:`~freqscoot.diagnosis.expected.wheelbase_mixture`).
        """
        speeds = np.atleast_2d(np.asarray(speeds_m_s, dtype=float))
        flat = self.flat(cfg)
        key = (self.f_fine.size, float(self.df), self.channels, speeds.shape, tuple(np.round(speeds.ravel(), 12)),
               self._flat_key(cfg),
               tuple(sorted((k, np.shape(v), tuple(np.ravel(v).tolist())) for k, v in overrides.items()
                            if k != "speed_kmh")), float(coherence))
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        par = dict(flat)
        par.update({k: np.asarray(v, dtype=float) for k, v in overrides.items() if k != "speed_kmh"})
        if overrides and set(overrides) - {"speed_kmh"} <= _PATCH_KEYS:
            # Only the contact patch varies: one modal form of the configuration, the batch
            # is in the per-wheel gains (a length-scale scan costs one assembly, not B).
            mech = self._modal.get(id(cfg))
            if mech is None or mech[0] is not cfg:
                if len(self._modal) > 64:
                    self._modal.clear()
                mech = self._modal[id(cfg)] = (cfg, modal_form(assemble(flat)), static_state(flat))
            mf, static = mech[1], mech[2]
        else:
            model = assemble(par)
            if not overrides:
                check_stable(model)
            mf, static = modal_form(model), static_state(par)
        idx = [OUTPUTS.index(c) for c in self.channels]
        B = max([np.size(v) for v in overrides.values()], default=1)
        wheelbase = np.broadcast_to(np.asarray(par["wheelbase_m"], dtype=float), (B,))
        # Under short_wavelength = "enveloping" each tire feels the road averaged over its own
        # contact patch (freqscoot.enveloping; lengths from each member's static deflection),
        # as in freqscoot.psd: per-wheel gains at each speed, (K, B, n_fine) each.
        gains = wheel_gains(par, static, self.f_fine, speeds)
        T = road_power(mf, self.f_fine, wheelbase[None, :] / speeds, idx, np.float64, gains)
        if coherence != 1.0:
            # The same sum with the rear input's sign flipped: |H_f − H_r·e^{−jωτ}|².
            front, rear = gains if gains is not None else (np.ones(self.f_fine.size), np.ones(self.f_fine.size))
            T = wheelbase_mixture(T, road_power(mf, self.f_fine, wheelbase[None, :] / speeds, idx, np.float64,
                                                (front, -np.asarray(rear))), float(coherence))
        T = T.reshape(speeds.shape + T.shape[-2:])
        T.setflags(write=False)                     # shared between callers
        if len(self._cache) > 256 or sum(v.nbytes for v in self._cache.values()) > _CACHE_BYTES:
            self._cache.clear()
        self._cache[key] = T
        return T

    def unit_batch(self, state: ModelState, overrides: dict | None = None, speed_scale=None,
                   roads=None) -> np.ndarray:
        """Broadband model at unit road level on the fine grid for a batch, (B, n_channels, n_fine).

        ``overrides`` {config path: (B,) values} as for :meth:`transfer_speeds`; ``speed_scale``
        (B,) [-] scales the speed of each member with the road's cut-off ``λ_min`` and the
        contact-patch length, the Gaussian one and the physical patches' (``enveloping_scale``),
        so those stay where they are in frequency and only the wheelbase delay ``p/v`` moves: the
        speed scan. A ride with a speed trace is the
        time-weighted mixture over its speed bins (:func:`~freqscoot.spectra.speed_mixture.mix_over_speeds`,
        weights as there). ``roads`` (B,) states whose road shape (waviness, λ_min, roll-off,
        contact patch) each member takes in place of ``state``'s, on ``state``'s configuration
        (the road-shape scans; not with ``speed_scale``). The state's added modes multiply the result.
        """
        overrides = dict(overrides or {})
        if not overrides and speed_scale is None and roads is None:
            M = self._plain_unit(state)
        else:
            M = self._unit_mixture(state, overrides, speed_scale, roads)
        for m in state.modes:
            p = np.array([m.participation.get(c, 0.0) for c in self.channels])[:, None]
            M = M * mode_factor(self.f_fine[None, :], m.frequency_hz, m.damping_ratio, p)[None]
        return M

    def _plain_unit(self, state: ModelState) -> np.ndarray:
        """:meth:`unit_batch` of the state itself before its added modes, (1, nch, n_fine),
        read-only, memoised on the configuration object and road shape: the added-mode and
        level fits evaluate many states that differ only in their modes, lines or floors."""
        key = (id(state.config), float(state.waviness), float(state.lambda_min_m), float(state.cutoff_slope),
               float(state.envelope_m), float(state.longwave_break_n), float(state.longwave_slope),
               float(state.wheelbase_coherence))
        hit = self._plain.get(key)
        if hit is not None and hit[0] is state.config:
            return hit[1]
        M = self._unit_mixture(state, {}, None, None)
        M.setflags(write=False)
        if len(self._plain) > 128:
            self._plain.clear()
        self._plain[key] = (state.config, M)
        return M

    def _unit_mixture(self, state: ModelState, overrides: dict, speed_scale, roads) -> np.ndarray:
        """:meth:`unit_batch` before the state's added modes: transfer × road, mixed over speed bins."""
        ratios, weights = self.speed_bins if self.speed_bins is not None else (np.ones(1), np.ones(1))
        sizes = [np.size(v) for v in overrides.values()] + ([np.size(speed_scale)] if speed_scale is not None else [])
        sizes += [len(roads)] if roads is not None else []
        B = max(sizes, default=1)
        x = np.ones(B) if speed_scale is None else np.broadcast_to(np.asarray(speed_scale, dtype=float), (B,))
        flat = self.flat(state.config) if speed_scale is not None else None
        if flat is not None and model_of(flat) == "enveloping":
            # The physical contact patches (short_wavelength = "enveloping") stay where the data put
            # them in frequency too: their lengths scale with the speed (the filter is in n = f/v),
            # as λ_min and the Gaussian patch do below. Unscaled, the patches' zeros moved with the
            # scanned speed and held it at the logged one (test bench, 18 km/h: a 20 % speed error
            # not found once the bench's patch was accepted).
            s0 = overrides.get("enveloping_scale", flat.get("enveloping_scale", 1.0))
            overrides = {**overrides, "enveloping_scale": np.asarray(s0, dtype=float) * x}
        v_member = np.broadcast_to(np.asarray(overrides.get("speed_kmh", state.speed_m_s * 3.6), dtype=float),
                                   (B,)) / 3.6 * x
        speeds = ratios[:, None] * v_member[None, :]                           # (K, B) [m/s]
        if not overrides and B > 1 and np.all(speeds == speeds[:, :1]):
            # One configuration at one speed per bin (the road-shape scans): its transfer
            # once, shared by the members, not once per member.
            T = self.transfer_speeds(state.config, overrides, speeds[:, :1], state.wheelbase_coherence)
            T = np.broadcast_to(T, (T.shape[0], B) + T.shape[2:])            # (K, B, nch, n_fine)
        else:
            T = self.transfer_speeds(state.config, overrides, speeds, state.wheelbase_coherence)
        if roads is not None:                                                 # one road per member
            G = np.stack([self.roads(roads, row) for row in speeds])
        elif speed_scale is None and "speed_kmh" not in overrides:             # one road per speed bin
            G = np.stack([self.road(state, speed_m_s=v) for v in speeds[:, 0]])[:, None, :]
        else:
            # The road's features stay where they are in frequency: λ_min and the patch length
            # scale with the speed, a long-wave break's n_b inversely.
            G = np.stack([[self.road(state.with_(lambda_min_m=state.lambda_min_m * xi, envelope_m=state.envelope_m * xi,
                                                 longwave_break_n=state.longwave_break_n / xi),
                                     speed_m_s=v) for xi, v in zip(x, row)] for row in speeds])
        return np.einsum("k,kbcf,kbf->bcf", weights, T, G)

    def chi2_level_batch(self, state: ModelState, M: np.ndarray, iterations: int = 6, floors=None) -> tuple:
        """Road level fitted and chi-square for each member of a batch ``M`` (B, nch, n_fine),
        the broadband model at unit road level on the fine grid (:meth:`unit_batch`).

        The state's additive terms are kept. Returns ``(log_gd (B,), chi2 (B,))``, the batch
        form of :meth:`fit_level` followed by :meth:`chi2`. ``floors`` (nch, nf) [(m/s²)²/Hz]:
        candidate white floors per channel; each member's chi-square is then the smallest over
        adding none or one of them per channel (the level fitted without): a fit of the
        broadband model that a sensor floor must not steer.
        """
        Bu = np.maximum(self.smooth(M), 0.0)                                     # (B, nch, nb)
        A = self.additive(state)[None]
        lg = self._level_steps(Bu, A, np.full(M.shape[0], state.log_gd if np.isfinite(state.log_gd) else 0.0),
                               iterations, each=False)
        w = self.weight
        Mt = np.exp(lg)[:, None, None] * Bu + A
        if floors is not None:                       # (B, nch, nb, 1 + nf), the first without a floor
            N = np.concatenate([np.zeros((len(self.channels), 1)), np.asarray(floors, dtype=float)], axis=1)
            # In place on two buffers of a few members each (they stay in cache; the cut-off
            # scan has ~200 members × 17 floors): residual, clipped, weighted square.
            per = np.empty(Mt.shape[:2])                                          # (B, nch)
            step = 8
            r = np.empty((min(step, Mt.shape[0]),) + Mt.shape[1:] + (N.shape[1],))
            r2 = np.empty_like(r)
            for a in range(0, Mt.shape[0], step):
                n = min(step, Mt.shape[0] - a)
                ra, r2a = r[:n], r2[:n]
                np.add(Mt[a:a + n, :, :, None], N[None, :, None, :], out=ra)
                np.maximum(ra, 1e-300, out=ra)
                np.log(ra, out=ra)
                np.subtract(self.lnS[None, :, :, None], ra, out=ra)
                np.clip(ra, -_CLIP, _CLIP, out=ra)
                np.multiply(w[None, :, :, None], ra, out=r2a)
                r2a *= ra
                np.min(np.sum(r2a, axis=2), axis=2, out=per[a:a + n])
            return lg, np.sum(per, axis=1) / self.var / BIN_CORRELATION
        r = np.clip(self.lnS[None] - np.log(np.maximum(Mt, 1e-300)), -_CLIP, _CLIP)
        return lg, np.sum(w * r * r, axis=(1, 2)) / self.var / BIN_CORRELATION

    def road(self, state: ModelState, f=None, speed_m_s: float | None = None) -> np.ndarray:
        """Temporal road PSD at unit ``G_d(n0)`` [m²/Hz per m³] with the enveloping filter
        (at the state's speed, or at ``speed_m_s`` [m/s]).

        On the fine grid (``f`` None) each cell is weighted by the fraction of it inside the
        road band ``[v/λ_max, v/λ_min]``, so the cut-off sits exactly where it is, not at the
        nearest cell centre, and the side-lobe leakage above it varies smoothly with λ_min
        and the speed. With a finite ``state.cutoff_slope`` Δw the road is the ISO 8608 line
        times ``(1 + (f λ_min / v)²)^(−Δw/2)`` (:func:`~freqscoot.diagnosis.expected.rolloff_factor`);
        with a long-wave break (``state.longwave_break_n`` > 0) times ``(1 + (n_b v / f)²)^(Δw_L/2)``
        (:func:`~freqscoot.diagnosis.expected.longwave_factor`).
        """
        v = state.speed_m_s if speed_m_s is None else float(speed_m_s)
        lo, hi = v / float(state.config["lambda_max_m"]), v / state.lambda_min_m
        hard = not np.isfinite(state.cutoff_slope)
        if f is None:
            f, h = self.f_fine, self.cell
            G = temporal_psd(np.clip(f, lo, hi if hard else None), v, 1.0, state.waviness)
            G = G * np.clip((f + 0.5 * h - lo) / h, 0.0, 1.0)
            # A hard cut weights its cell by the part inside the band; a finite roll-off is
            # smooth and is evaluated at the cell centres.
            G = G * (np.clip((hi - (f - 0.5 * h)) / h, 0.0, 1.0) if hard else
                     rolloff_factor(f / v, state.lambda_min_m, state.cutoff_slope))
        else:
            G = temporal_psd(f, v, 1.0, state.waviness, None, float(state.config["lambda_max_m"]))
            G = G * rolloff_factor(np.asarray(f) / v, state.lambda_min_m, state.cutoff_slope)
        if state.has_longwave_break:
            G = G * longwave_factor(np.asarray(f) / v, state.longwave_break_n, state.longwave_slope)
        if state.envelope_m > 0:
            G = G * envelope_factor(f / v, state.envelope_m)
        return G

    def roads(self, states, speeds_m_s) -> np.ndarray:
        """:meth:`road` on the fine grid for many road shapes at once, (B, n_fine): member b is
        ``road(states[b], speed_m_s=speeds_m_s[b])``, the same arithmetic element by element.

        Members that share speed, exponent, roll-off, patch length and λ_max are one
        broadcast over their distinct λ_min (the cut-off scans: ~200 members in six such
        groups) and then over their long-wave breaks (the break scan: one group, one λ_min).
        """
        f, h = self.f_fine, self.cell
        out = np.empty((len(states), f.size))
        groups: dict = {}
        for b, (st, v) in enumerate(zip(states, speeds_m_s)):
            key = (float(v), float(st.waviness), float(st.cutoff_slope), float(st.envelope_m),
                   float(st.config["lambda_max_m"]))
            groups.setdefault(key, []).append(b)
        for (v, w, slope, env, lambda_max), members in groups.items():
            lam, which = np.unique(np.array([states[b].lambda_min_m for b in members], dtype=float),
                                   return_inverse=True)
            lam = lam[:, None]
            lo, hi = v / lambda_max, v / lam
            if not np.isfinite(slope):
                G = temporal_psd(np.clip(f, lo, hi), v, 1.0, w)
                G = G * np.clip((f + 0.5 * h - lo) / h, 0.0, 1.0)
                G = G * np.clip((hi - (f - 0.5 * h)) / h, 0.0, 1.0)
            else:
                G = temporal_psd(np.clip(f, lo, None), v, 1.0, w)
                G = G * np.clip((f + 0.5 * h - lo) / h, 0.0, 1.0)
                G = G * rolloff_factor(f / v, lam, slope)
            G = np.broadcast_to(G, (lam.shape[0], f.size))[which.ravel()]
            if any(states[b].has_longwave_break for b in members):
                nb = np.array([states[b].longwave_break_n for b in members], dtype=float)[:, None]
                dwl = np.array([states[b].longwave_slope for b in members], dtype=float)[:, None]
                G = G * longwave_factor(f / v, nb, dwl)          # exactly 1 for members without a break
            if env > 0:
                G = G * envelope_factor(f / v, env)
            out[members] = G
        return out

    def broadband_unit(self, state: ModelState) -> np.ndarray:
        """Broadband model at unit road level, Welch-smoothed, on the bins (n_channels, nb).

        Memoised on what it depends on (the configuration object, road shape, patch length,
        added modes; not the level, lines or floors): the level and additive fits call it
        hundreds of times per diagnosis for a handful of distinct states.
        """
        return self.broadband_units([state])[0]

    def broadband_units(self, states) -> list:
        """:meth:`broadband_unit` of several states, those not memoised smoothed in one product."""
        keys = [(id(st.config), float(st.waviness), float(st.lambda_min_m), float(st.cutoff_slope),
                 float(st.envelope_m), float(st.longwave_break_n), float(st.longwave_slope),
                 float(st.wheelbase_coherence),
                 tuple((m.frequency_hz, m.damping_ratio, tuple(sorted(m.participation.items()))) for m in st.modes))
                for st in states]
        out = []
        for st, key in zip(states, keys):
            hit = self._broadband.get(key)
            out.append(hit[1] if hit is not None and hit[0] is st.config else None)
        new = [i for i, b in enumerate(out) if b is None]
        if new:
            B = self.smooth(np.stack([self.unit_batch(states[i])[0] for i in new]))
            B.setflags(write=False)                 # shared between callers
            for i, b in zip(new, B):
                if len(self._broadband) > 128:
                    self._broadband.clear()
                self._broadband[keys[i]] = (states[i].config, b)
                out[i] = b
        return out

    def smooth(self, M_fine: np.ndarray) -> np.ndarray:
        """Expected Welch estimate at the bins of a fine-grid PSD (..., n_fine): the full Hann
        kernel, (..., nb). One matrix product over all leading axes (a stack of (nch, n_fine)
        members as numpy's batched matmul is one small product per member, ~3× slower)."""
        M_fine = np.asarray(M_fine)
        M2 = M_fine.reshape(-1, M_fine.shape[-1])
        return (M2 @ self.kernel.T).reshape(M_fine.shape[:-1] + (self.kernel.shape[0],))

    def additive(self, state: ModelState) -> np.ndarray:
        """Lines, noise floor and low-frequency content on the bins (n_channels, nb) [(m/s²)²/Hz]."""
        A = np.zeros((len(self.channels), self.f.size))
        for i, c in enumerate(self.channels):
            A[i] += state.noise.get(c, 0.0)
            if c in state.low:
                P, fc = state.low[c]
                A[i] += P * low_shape(self.f, fc)
        if state.lines is not None:
            K = self.line_shapes(state.lines.fundamental_hz, state.lines.orders)   # (n_orders, nb)
            for i, c in enumerate(self.channels):
                P = state.lines.power.get(c)
                if P is not None:
                    A[i] += np.asarray(P) @ K
        return A

    def line_shapes(self, fundamental_hz: float, orders) -> np.ndarray:
        """Welch PSD [1/Hz] of unit-variance lines at ``k·fundamental_hz``, (n_orders, nb).

        With a speed trace (``speed_bins``), ``fundamental_hz`` is at the mean speed and each
        wheel order is spread over the speed bins, ``Σ_i w_i·K(f − k·f_w·v_i/v̄)``: a line of
        one variance at every speed (assumption: the wheel order's amplitude does not change
        over the run's speed spread). Memoised (read-only): every evaluation of a state with
        lines needs them."""
        key = (float(fundamental_hz), tuple(np.asarray(orders, dtype=float).tolist()))
        K = self._lines.get(key)
        if K is None:
            fk = np.asarray(orders, dtype=float)[:, None] * fundamental_hz
            if self.speed_bins is None:
                K = line_kernel((self.f[None, :] - fk) / self.df, self.df)
            else:
                ratios, weights = self.speed_bins
                K = sum(w * line_kernel((self.f[None, :] - fk * r) / self.df, self.df)
                        for r, w in zip(ratios, weights))
            K.setflags(write=False)
            if len(self._lines) > 256:
                self._lines.clear()
            self._lines[key] = K
        return K

    def evaluate(self, state: ModelState) -> np.ndarray:
        """Model PSD on the bins, (n_channels, nb) [(m/s²)²/Hz]."""
        return state.gd_n0 * self.broadband_unit(state) + self.additive(state)

    # -- scoring
    def residual(self, state: ModelState, model=None) -> np.ndarray:
        """``ln Ŝ − bias − ln S_model`` [nepers], clipped at ±CLIP_DB, (n_channels, nb)."""
        M = self.evaluate(state) if model is None else model
        return np.clip(self.lnS - np.log(np.maximum(M, 1e-300)), -_CLIP, _CLIP)

    def chi2(self, state: ModelState, model=None, channels=None) -> float:
        """Misfit in independent-bin chi-square units (module docstring); optionally per channel subset."""
        r2 = self.weight * self.residual(state, model) ** 2
        if channels is not None:
            r2 = r2[[self.channels.index(c) for c in channels]]
        return float(np.sum(r2) / self.var / BIN_CORRELATION)

    def fit_level(self, state: ModelState, iterations: int = 6) -> ModelState:
        """Least-squares ``ln G_d(n0)`` in log over all channels and bins (Gauss-Newton).

        With no additive terms the first step is the closed form (the mean log ratio);
        bins clipped at ±CLIP_DB and bins where lines/noise dominate get no weight.
        """
        return self.fit_levels([state], iterations)[0]

    def fit_levels(self, states, iterations: int = 6) -> list:
        """:meth:`fit_level` of several states at once (one Gauss-Newton over the batch, each
        member stopping where it alone would): the states with their levels fitted."""
        B = np.stack(self.broadband_units(states))
        A = np.stack([self.additive(st) for st in states])
        lg = np.array([st.log_gd if np.isfinite(st.log_gd) else 0.0 for st in states])
        lg = self._level_steps(B, A, lg, iterations, each=True)
        return [st.with_(log_gd=float(x)) for st, x in zip(states, lg)]

    def _level_steps(self, B, A, lg, iterations: int, each: bool) -> np.ndarray:
        """Gauss-Newton on ``ln G_d(n0)`` (B,) for a batch: broadband model at unit level ``B``
        (B, nch, nb), additive terms ``A`` (B or 1, nch, nb), starting levels ``lg`` (B,).

        ``each``: a member stops at its own convergence (step below 1e-6, or no weighted
        bin left), as one fit does; else all go on until every member has converged (the
        scans). Temporaries reused (large batches: the cut-off scan has ~200 members).
        """
        lg = np.array(lg, dtype=float)
        going = np.ones(lg.shape, dtype=bool)
        w = self.weight
        for _ in range(iterations):
            gB = np.exp(lg)[:, None, None] * B
            Mt = np.maximum(gB + A, 1e-300)
            r = np.log(Mt)
            np.subtract(self.lnS[None], r, out=r)
            sgn = np.divide(gB, Mt, out=gB)
            sgn[~(np.abs(r) < _CLIP)] = 0.0
            ws = np.multiply(w, sgn, out=Mt)
            den = np.sum(ws * sgn, axis=(1, 2))
            step = np.where(den > 0, np.sum(np.multiply(ws, r, out=ws), axis=(1, 2)) / np.where(den > 0, den, 1.0), 0.0)
            if each:
                lg = np.where(going, lg + np.clip(step, -10.0, 10.0), lg)
                going &= (den > 0) & ~(np.abs(step) < 1e-6)
                if not np.any(going):
                    break
            else:
                lg = lg + np.clip(step, -10.0, 10.0)
                if np.all(np.abs(step) < 1e-6):
                    break
        return lg

    def initial_state(self, cfg: Config) -> ModelState:
        """The unextended model at the operating point, road level fitted (its configuration
        is kept as ``base_config``: detectors compare with the model as the user gave it)."""
        self.base_config = cfg
        st = ModelState(cfg, 0.0, float(cfg["road_waviness"]), float(cfg["lambda_min_m"]))
        B = self.broadband_unit(st)
        # Start from the bins inside the model's road band (+ the main lobe's 2 bins): above
        # v/λ_min the model is only side-lobe leakage, which says nothing about the level.
        top = st.speed_m_s / st.lambda_min_m
        ok = (B > 0) & (self.weight > 0) & (self.f <= top + 2 * self.df)
        if not np.any((self.weight > 0) & (self.f <= top + 2 * self.df)):
            # No band bin in the model's road band (a sidecar speed of 0.001 km/h): the level
            # cannot be fitted (np.average of no weight raised ZeroDivisionError).
            from ..errors import FreqscootError
            raise FreqscootError("speed_kmh", f"{st.speed_m_s * 3.6:.4g} km/h", f"the model's road input ends at "
                                 f"v/λ_min = {top:.3g} Hz (λ_min = {st.lambda_min_m:g} m), below the band's "
                                 f"first bin, {float(self.f[0]):.3g} Hz: nothing to compare; a ridden run is at "
                                 "6 km/h or more (walking pace, freqscoot.measured.speed.MIN_SPEED_KMH)")
        st = st.with_(log_gd=float(np.average((self.lnS - np.log(np.where(ok, B, 1.0)))[ok], weights=self.weight[ok])))
        return self.fit_level(st)

    # -- error figure
    def error_db(self, state: ModelState, model=None) -> dict:
        """Mean |10·log10(Ŝ/S_model)| [dB] per channel over the band, df/f weighted, clipped."""
        M = self.evaluate(state) if model is None else model
        return {c: error_db(self.f, self.spectra.psd[i], M[i]) for i, c in enumerate(self.channels)}


def error_db(f, S_measured, S_model, clip_db: float = CLIP_DB) -> float:
    """Mean |10·log10(S_measured/S_model)| [dB], df/f weighted, each term clipped at ``clip_db``.

    The weighting and mean are :func:`freqscoot.linearity.psd_deviation_db`; the model is
    clamped to within ``clip_db`` of the data first, so a band where the model is zero
    (above ``v/λ_min``) counts ``clip_db`` rather than being dropped or infinite.
    """
    S_measured = np.asarray(S_measured, dtype=float)
    k = 10.0 ** (clip_db / 10.0)
    S_b = np.clip(np.asarray(S_model, dtype=float), S_measured / k, S_measured * k)
    return psd_deviation_db(f, S_measured, S_b, band=(float(f[0]), float(f[-1])))


def road_summary(state: ModelState, band_hz) -> dict:
    """``{"class", "gd_n0" [m³], "waviness" [-], "class_gd_n0" [m³], "class_note"}`` of a fitted state.

    ``class_note`` is :func:`freqscoot.road.below_classes_note` of ``class_gd_n0`` (None unless the
    level lies far below class A).

    The class is read from ``class_gd_n0``, the w = 2 level through the fit over the spatial
    band ``band_hz/v`` (:func:`freqscoot.road.class_level`, ISO 8608 Annex C), so a run's class
    does not depend on whether the diagnosis fitted the waviness. With a long-wave break the fitted
    road at the band's geometric centre ``n_c`` includes its factor (:func:`longwave_factor`), so the
    w = 2 line goes through the road there, as without one.
    """
    v = state.speed_m_s
    gd = state.gd_n0
    if state.has_longwave_break:
        n_c = float(np.sqrt(band_hz[0] * band_hz[1])) / v
        gd = gd * float(longwave_factor(n_c, state.longwave_break_n, state.longwave_slope))
    level = class_level(gd, state.waviness, (band_hz[0] / v, band_hz[1] / v))
    return {"class": classify(level), "gd_n0": state.gd_n0, "waviness": float(state.waviness), "class_gd_n0": level,
            "class_note": below_classes_note(level)}


@dataclass(frozen=True, eq=False)
class Comparison:
    """Measured vs unextended model at the run's operating point.

    ``residual_db`` (n_channels, nb) is ``10·log10(Ŝ/S_model)`` [dB]; ``error_db`` per
    channel and ``overall_db`` (mean over channels) [dB].
    """

    context: Context
    state: ModelState
    frequency_hz: np.ndarray
    measured: np.ndarray
    model: np.ndarray
    residual_db: np.ndarray
    error_db: dict
    overall_db: float
    road: dict


def compare(run, config=None, *, band=BAND_HZ, resolution_hz=RESOLUTION_HZ) -> Comparison:
    """Fit the road level and compare a run with the model at its operating point.

    Parameters
    ----------
    run : MeasuredRun
    config : str, Path or Config, optional
        Model case (default: the paper case nearest in tire pressure).
    band : (float, float)
        Trusted band [Hz].
    resolution_hz : float
        Welch bin spacing [Hz].
    """
    ctx = Context(measured_spectra(run.channels, run.sample_rate_hz, band=band, resolution_hz=resolution_hz))
    st = ctx.initial_state(operating_config(config, run))
    M = ctx.evaluate(st)
    err = ctx.error_db(st, M)
    return Comparison(ctx, st, ctx.f, ctx.spectra.psd, M, _DB * np.log(ctx.spectra.psd / np.maximum(M, 1e-300)),
                      err, float(np.mean(list(err.values()))), road_summary(st, (ctx.f[0], ctx.f[-1])))
