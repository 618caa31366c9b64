"""Several rides of one scooter and rider diagnosed jointly (issue #9 item 5).

Procedure
---------
1. Each ride alone: :func:`~freqscoot.diagnosis.diagnose.diagnose` (its own road level,
   findings and errors; ``rides[i].alone`` in the JSON).
2. The joint model of ride r is the unextended model at the ride's operating point with
   its own road level ``G_d(n0)`` (refitted per ride for every trial), plus **one set of
   extensions shared by all rides**. The candidate set is the union of the causes the
   rides found alone; the per-ride fits are the starting points. What is shared:

   ==========================  ====================================================  ===========================
   cause                       shared parameters                                     per ride
   ==========================  ====================================================  ===========================
   stiffness/damping/frame     the config value of the parameter (absolute)          –
   ``speed_mismatch``          the ratio true/logged speed (a speedometer error)     –
   ``road_waviness``           the road exponent w                                   –
   ``road_cutoff``             λ_min [m], roll-off Δw: cut-off ``v_r/λ_min`` moves   –
                               with speed
   ``tire_enveloping``         contact-patch σ a [m]: −3 dB point ∝ speed            –
   ``unmodelled_mode``         f_n [Hz], ζ, participation per channel (fixed f)      –
                               within the rides' own f ÷/× 1.05; none if f ends
                               on that bound (causes.modes.frequency_on_bound),
                               nor if ζ ends on its upper end and the pooled
                               rides want a wider resonance
                               (wider_than_shared_mode)
   ``periodic_excitation``     orders and the effective wheel diameter D [m],        line variances
                               fundamental ``v_r/(πD)`` moves with speed
   ``sensor_noise``            the floor per channel [(m/s²)²/Hz]                    –
   ==========================  ====================================================  ===========================

   ``rider_input`` and ``orientation_leak`` are the ride's own (the rider's motion, the
   handlebar's rotation differ from ride to ride): a ride that found one keeps its own
   fitted term in its joint model (``rides[i].ride_specific``); it is never shared.
   Rides at different speeds separate speed-scaled effects (lines, cut-off, patch filter,
   wheelbase ripple) from fixed-frequency ones (a frame mode, a calibration): a shared
   fixed-frequency mode cannot absorb a line that moves with speed, nor the reverse.
3. Each shared candidate is scored by its summed chi-square drop over the rides
   (independent-bin units, :meth:`~freqscoot.diagnosis.road_level.Context.chi2`) less the
   Bayesian information criterion's price ``k·ln(Σ n_eff)`` of its k parameters on the
   pooled bins — the rule of :mod:`.acceptance`, on all rides. Candidates are ranked by
   that score on the unextended joint model and then accepted greedily in that order,
   each refitted on the model as extended so far. A shared extension must also lower the
   misfit of **every** ride (Δχ²_r > 0 for each r): for the rides that did not find the
   cause alone this is the held-out check of :mod:`.acceptance` with the other rides as
   the held-out data; for the rides that did, it stops one ride's strong effect from
   carrying a shared parameter set that another ride's own finding contradicts (a "mode"
   at 43 Hz in one ride and at 66 Hz in the other is two line harmonics, not one mode). A
   cause that fails is reported per ride (``not_shared``, with the numbers). After the
   greedy pass every accepted extension is refitted once with all the others in place
   (:func:`_backfit`).

Consistency (issue #8 item 7): per cause, the rides' own fitted values side by side;
frequencies (and their speed-normalised forms, λ_min = v/f_c and D = v/(π f_w)) agree if
all lie within ``FREQUENCY_AGREEMENT`` = 5 % of their median; calibrations agree if the
rides' 95 % intervals (:func:`~freqscoot.diagnosis.causes.calibration.refit_calibration`)
overlap.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from ..errors import FreqscootError
from .acceptance import HOLDOUT_ROUNDING
from .causes import DESCRIPTIONS
from .causes.base import _scan
from .causes.calibration import (CALIBRATION_CAUSES, LEVEL_LABEL, LOW_BAND_LABEL, PARAMETERS, _jacobian,
                                 _profile_refit, band_frequency, calibrated_mode, path_profile, scan_parameter,
                                 speed_against_wheelbase, speed_range, speed_scaled, speed_threshold,
                                 speed_tolerance_of)
from .causes.modes import ZETA_RANGE, ZETA_WIDE, added_mode_of, frequency_on_bound, prefers_wider
from .causes.road import (CUTOFF_GRID_POINTS, CUTOFF_LAMBDA_MAX_M, CUTOFF_REFINE_POINTS, CUTOFF_SLOPES, cutoff_above_band,
                          cutoff_chi2, road_parameter_jacobian, road_profile, sensor_floors, WAVINESS_GRID_POINTS,
                          WAVINESS_RANGE)
from .causes.sensor import MAX_NOISE_DENSITY, noise_floor_minimum
from .diagnose import Diagnosis, _jsonable, diagnose, set_apart_consistent
from .expected import Lines, ModelState
from .road_level import road_summary
from .spectra import BAND_HZ, BIN_CORRELATION, RESOLUTION_HZ

#: Largest relative spread [-] of the rides' frequencies about their median that counts as
#: agreeing (issue #8 item 7: "frequencies within 5 %").
FREQUENCY_AGREEMENT = 0.05
#: Causes that belong to one ride (the rider's own motion, a sensor's rotation): never shared.
RIDE_SPECIFIC = ("rider_input", "orientation_leak")


@dataclass(frozen=True, eq=False)
class JointDiagnosis:
    """Result of :func:`diagnose_rides`; :meth:`to_dict` is the JSON document (docs/diagnosis-joint.md)."""

    names: tuple              #: run names (paths) as given
    alone: tuple              #: per ride :class:`~freqscoot.diagnosis.diagnose.Diagnosis`
    states: tuple             #: per ride joint ModelState after the shared extensions
    findings: list            #: shared findings
    extensions: list          #: shared extensions
    not_shared: list          #: causes found alone but not accepted as shared
    ride_specific: tuple      #: per ride list of its own extensions (RIDE_SPECIFIC causes)
    consistency: list
    consistent_with_model: list = ()   #: shared extensions set apart (:func:`refit_shared`)

    def ride_errors(self, i: int) -> tuple:
        """Per-channel error [dB] of ride i: (unextended model, joint model)."""
        d = self.alone[i]
        return d.error_before, d.context.error_db(self.states[i])

    def to_dict(self) -> dict:
        rides = []
        for i, (name, d) in enumerate(zip(self.names, self.alone)):
            eb, ea = self.ride_errors(i)
            one = d.to_dict()
            rides.append({
                "run": str(name), "road": road_summary(self.states[i], (d.context.f[0], d.context.f[-1])),
                "operating_point": one["operating_point"],
                "error_db": {"before": float(np.mean(list(eb.values()))), "after": float(np.mean(list(ea.values()))),
                             "per_channel": {c: {"before": eb[c], "after": ea[c]} for c in d.context.channels}},
                "config": one["config"], "band_hz": one["band_hz"], "welch_dof": one["welch_dof"],
                "independent_bins": d.context.n_eff,
                "data_notes": one["data_notes"], "ride_specific": self.ride_specific[i],
                "alone": {"findings": [{"cause": f["cause"], "channels": f["channels"], "frequency_hz": f["frequency_hz"]}
                                       for f in one["findings"]],
                          "extensions": one["extensions"], "consistent_with_model": one["consistent_with_model"],
                          "error_db": {k: one["error_db"][k] for k in ("before", "after")},
                          "road": one["road"]}})
        before = float(np.mean([r["error_db"]["before"] for r in rides]))
        after = float(np.mean([r["error_db"]["after"] for r in rides]))
        return _jsonable({
            "rides": rides, "findings": self.findings, "extensions": self.extensions, "not_shared": self.not_shared,
            "consistent_with_model": list(self.consistent_with_model), "consistency": self.consistency,
            "error_db": {"before": before, "after": after}, "gain_db": before - after,
            "independent_bins": float(sum(d.context.n_eff for d in self.alone)),
            "config": str(self.alone[0].state_before.config.source)})


# -- shared fits: each returns (per-ride states, shared parameters, k, frequency [Hz] per ride) or None

def _pooled_chi2(ctxs, states) -> float:
    return float(sum(c.chi2(s) for c, s in zip(ctxs, states)))


def _levelled(ctxs, states, apply, x):
    return [c.fit_level(apply(s, x, c)) for c, s in zip(ctxs, states)]


class _Pooled:
    """The rides seen as one context by :func:`~freqscoot.diagnosis.causes.calibration.scan_parameter`:
    one batch per ride at its own state, chi-squares (road level fitted per ride and member) summed."""

    def __init__(self, ctxs, states):
        self.ctxs, self.states = ctxs, states

    def unit_batch(self, _state, overrides=None, speed_scale=None):
        return [c.unit_batch(s, overrides, speed_scale) for c, s in zip(self.ctxs, self.states)]

    def chi2_level_batch(self, _state, Ms):
        return None, sum(c.chi2_level_batch(s, M)[1] for c, s, M in zip(self.ctxs, self.states, Ms))


def _shared_calibration(cause, ctxs, states, starts):
    best = None
    for path in sorted({p for st in starts for p in st if p not in ("model_value", "speed_m_s")}):
        v0 = float(states[0].config[path])
        f_lo, f_hi = next(r for p, _, r, _ in PARAMETERS[cause] if p == path)
        val, chi, edge = scan_parameter(_Pooled(ctxs, states), states[0], path, v0 * f_lo, v0 * f_hi)
        if edge:
            continue
        if best is None or chi < best[0]:
            best = (chi, path, val, v0)
    if best is None:
        return None
    _, path, val, v0 = best
    new = [c.fit_level(s.with_(config=s.config.replace(**{path: val}))) for c, s in zip(ctxs, states)]
    element = next(e for p, e, _, _ in PARAMETERS[cause] if p == path)
    # Each ride's mode of that element in its model, followed by shape into the calibrated model
    # (the single-ride rule: labels can swap where modes veer), where the ride's band holds it.
    fr = [band_frequency(calibrated_mode(s0.config, s.config, element)[2], c.spectra.band)
          for c, s0, s in zip(ctxs, states, new)]
    return new, {path: val, "model_value": v0}, 1, fr


def _shared_speed(ctxs, states, starts):
    # One speed error shared by the rides: searched only as far as the best-known ride's speed allows
    # (a GPX ride's speed has no speedometer error to share).
    rng = speed_range(min((c.record for c in ctxs), key=speed_tolerance_of))
    if rng is None:
        return None
    pooled = _Pooled(ctxs, states)
    grid = np.linspace(rng[0], rng[1], 51)
    chi = pooled.chi2_level_batch(None, pooled.unit_batch(None, speed_scale=grid))[1]
    i = int(np.argmin(chi))
    if i in (0, grid.size - 1):
        return None
    fine = np.linspace(grid[i - 1], grid[i + 1], 9)
    x = float(fine[int(np.argmin(pooled.chi2_level_batch(None, pooled.unit_batch(None, speed_scale=fine))[1]))])
    new = [speed_scaled(c, s, x) for c, s in zip(ctxs, states)]
    # Not the wheelbase (the single-run rule, pooled).
    if speed_against_wheelbase(ctxs, states, new, x, speed_threshold(ctxs, states, rng)) is None:
        return None
    return new, {"speed_ratio": x}, 1, [s.speed_m_s / float(s.config["wheelbase_m"]) for s in new]


def _shared_scalar(field, grid, ctxs, states):
    def apply(s, x, _c):
        return s.with_(**{field: float(x)})

    x, _ = _scan(lambda x: _pooled_chi2(ctxs, _levelled(ctxs, states, apply, x)), grid)
    return _levelled(ctxs, states, apply, x), x


def _shared_road(cause, ctxs, states, starts):
    if cause == "road_waviness":
        new, w = _shared_scalar("waviness", np.linspace(*WAVINESS_RANGE, WAVINESS_GRID_POINTS), ctxs, states)
        return new, {"waviness": w}, 1, [None] * len(new)
    if cause == "tire_enveloping":
        new, a = _shared_scalar("envelope_m", np.linspace(0.0, 0.08, 41), ctxs, states)
        if a <= 0:
            return None
        return new, {"patch_sigma_m": a}, 1, [None] * len(new)
    # road_cutoff: one road end (λ_c, Δw) on the single-run cause's grid (fit_road_cutoff), on
    # both sides of the model's λ_min: λ_c from a cut-off beyond every ride's band (1.5 × its
    # top) to CUTOFF_LAMBDA_MAX_M, jointly with the roll-off slopes; chi-squares summed over
    # the rides (road level fitted per ride and member, a plausible sensor floor per channel
    # profiled out as in the single-run scan), then refined about the best in λ_c.
    lo = min(s.speed_m_s / (1.5 * c.f[-1]) for c, s in zip(ctxs, states))
    if lo >= CUTOFF_LAMBDA_MAX_M:
        return None
    floors = [sensor_floors(c, s) for c, s in zip(ctxs, states)]

    def pooled(lams, slopes):
        return sum(cutoff_chi2(c, s, s.speed_m_s / lams, slopes, fl)[1] for c, s, fl in zip(ctxs, states, floors))

    grid = np.geomspace(lo, CUTOFF_LAMBDA_MAX_M, CUTOFF_GRID_POINTS)
    lams, slopes = np.repeat(grid, len(CUTOFF_SLOPES)), np.tile(np.asarray(CUTOFF_SLOPES), grid.size)
    chi = pooled(lams, slopes)
    i = int(np.argmin(chi))
    lam, dw = float(lams[i]), float(slopes[i])
    if lam >= CUTOFF_LAMBDA_MAX_M * (1.0 - 1e-9):
        return None                  # best on the scan's long edge: not this form (as fit_road_cutoff)
    j = int(np.searchsorted(grid, lam))
    fine = np.geomspace(grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)], CUTOFF_REFINE_POINTS)
    chi_f = pooled(fine, np.full(fine.size, dw))
    if np.min(chi_f) < chi[i]:
        lam = float(fine[int(np.argmin(chi_f))])
    new = [c.fit_level(s.with_(lambda_min_m=lam, cutoff_slope=dw)) for c, s in zip(ctxs, states)]
    in_band = any(s.speed_m_s / lam < c.f[-1] for c, s in zip(ctxs, new))
    return new, {"lambda_min_m": lam, "model_lambda_min_m": states[0].lambda_min_m,
                 "cutoff_slope": dw if np.isfinite(dw) else None,
                 "model_cutoff_slope": (states[0].cutoff_slope if np.isfinite(states[0].cutoff_slope) else None)}, \
        2 if in_band else 1, [s.speed_m_s / lam for s in new]


def _least_squares_shared(ctxs, states, apply, x0s, lo, hi):
    """The bounded least-squares fit (:func:`scipy.optimize.least_squares` result) of the shared
    vector θ minimising the pooled chi-square (road level per ride), from each start (the lowest
    cost kept)."""
    scale = [np.sqrt(c.weight / (c.var * BIN_CORRELATION)) for c in ctxs]

    def resid(x):
        return np.concatenate([(w * c.residual(c.fit_level(apply(s, x, c), iterations=2))).ravel()
                               for w, c, s in zip(scale, ctxs, states)])

    best = None
    for x0 in x0s:
        sol = least_squares(resid, np.clip(x0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi), x_scale="jac", max_nfev=60)
        if best is None or sol.cost < best.cost:
            best = sol
    return best


def _mode_problem(ctxs, starts):
    """``(chans, unpack, apply, lo, hi)`` of the rides' shared added mode started from the rides' own
    fits ``starts``: x = (ln f_n, ln ζ, one participation per channel), f_n between the rides' lowest
    own frequency ÷ 1.05 and their highest × 1.05, ζ in ``ZETA_RANGE``, participations 0-2."""
    chans = tuple(c for c in ctxs[0].channels if any(c in st["participation"] for st in starts))
    f = [st["frequency_hz"] for st in starts]

    def unpack(x):
        return added_mode_of(x, chans)

    def apply(s, x, _c):
        return s.with_(modes=s.modes + (unpack(x),))

    lo = np.r_[np.log(min(f) / 1.05), np.log(ZETA_RANGE[0]), np.zeros(len(chans))]
    hi = np.r_[np.log(max(f) * 1.05), np.log(ZETA_RANGE[1]), np.full(len(chans), 2.0)]
    return chans, unpack, apply, lo, hi


def _shared_mode(ctxs, states, starts):
    chans, unpack, apply, lo, hi = _mode_problem(ctxs, starts)
    x0s = [np.r_[np.log(st["frequency_hz"]), np.log(np.clip(st["damping_ratio"], *ZETA_RANGE)),
                 [st["participation"].get(c, 0.0) for c in chans]] for st in starts]
    sol = _least_squares_shared(ctxs, states, apply, x0s, lo, hi)
    if frequency_on_bound(sol):
        return None                  # no estimate of a mode in the rides' range (the single-run rule)
    mode = unpack(sol.x)
    new = [c.fit_level(s.with_(modes=s.modes + (mode,))) for c, s in zip(ctxs, states)]
    return new, {"frequency_hz": mode.frequency_hz, "damping_ratio": mode.damping_ratio,
                 "participation": dict(mode.participation)}, 2 + len(chans), [mode.frequency_hz] * len(new)


def wider_than_shared_mode(ctxs, states, params: dict, starts) -> bool:
    """The single-run test of a mode fitted onto ζ's plausible upper end
    (:func:`~freqscoot.diagnosis.causes.modes.wider_than_plausible`) on the rides' pooled misfit:
    where the shared mode ``params`` (``frequency_hz``, ``damping_ratio``, ``participation``,
    fitted from ``starts`` on the rides' ``states`` without it) has ζ on ``ZETA_RANGE``'s upper end,
    refitted with ζ free up to ``ZETA_WIDE``, is a wider resonance significantly better over all
    rides (:func:`~freqscoot.diagnosis.causes.modes.prefers_wider`, the rides' independent bins
    summed)? Judged after the rides' acceptance test, whose reason (a ride it does not improve)
    says more where both apply: a mode found in one ride alone, pooled with one that lacks it,
    also wants to be wider."""
    if not params["damping_ratio"] >= ZETA_RANGE[1] * (1 - 1e-6):
        return False
    chans, _, apply, lo, hi = _mode_problem(ctxs, starts)
    x = np.r_[np.log(params["frequency_hz"]), np.log(ZETA_RANGE[1]), [params["participation"][c] for c in chans]]
    hi_w = hi.copy()
    hi_w[1] = np.log(ZETA_WIDE)
    wide = _least_squares_shared(ctxs, states, apply, [x], lo, hi_w)

    def chi(z):
        return sum(c.chi2(c.fit_level(apply(s, z, c))) for c, s in zip(ctxs, states))

    return prefers_wider(chi(x), chi(wide.x), float(np.exp(wide.x[1])), sum(c.n_eff for c in ctxs), len(x))


def _shared_noise(ctxs, states, starts):
    chans = tuple(c for c in ctxs[0].channels if any(c in st["floor_m2_s4_per_hz"] for st in starts))
    i_ch = [ctxs[0].channels.index(c) for c in chans]
    lo = np.log([max(noise_floor_minimum(c.spectra.psd[i]) for c in ctxs) for i in i_ch])
    hi = np.full(len(chans), np.log(MAX_NOISE_DENSITY ** 2))

    def apply(s, x, _c):
        return s.with_(noise={**s.noise, **{c: float(np.exp(v)) for c, v in zip(chans, x)}})

    x0 = np.array([np.log(np.median([st["floor_m2_s4_per_hz"][c] for st in starts if c in st["floor_m2_s4_per_hz"]]))
                   for c in chans])
    x = _least_squares_shared(ctxs, states, apply, [x0], np.minimum(lo, x0 - 1), hi).x
    new = [c.fit_level(apply(s, x, c)) for c, s in zip(ctxs, states)]
    return new, {"floor_m2_s4_per_hz": {c: float(np.exp(v)) for c, v in zip(chans, x)}}, len(chans), \
        [None] * len(new)


def _line_powers(ctx, state, fw, orders, pairs, start):
    """Line variances [(m/s²)²] per channel and order at fundamental ``fw`` [Hz] on one ride:
    a ±1 decade log grid about ``start`` {(channel, order): P} per line (as the lines cause does)."""
    base = ctx.evaluate(state)
    K = ctx.line_shapes(fw, orders)
    levels = np.exp(np.linspace(-2.3, 2.3, 47))
    power = {c: np.zeros(len(orders)) for c, _ in pairs}
    for c, k in pairs:
        i, o = ctx.channels.index(c), orders.index(k)
        band = K[o] > 1e-3 * K[o].max()
        if not band.any():
            continue
        P = start[(c, k)] * levels[:, None]
        r = np.clip(ctx.lnS[i][None, band] - np.log(base[i][None, band] + P * K[o][None, band]), -6.9, 6.9)
        power[c][o] = float(P[int(np.argmin(np.sum(ctx.weight[i][None, band] * r * r, axis=1))), 0])
    return power


def _shared_lines(ctxs, states, starts):
    """Shared orders and effective wheel diameter D [m]; each ride's fundamental is v_r/(πD)."""
    orders = tuple(sorted({k for st in starts for k in st["orders"]}))
    pairs = sorted({(c, k) for st in starts for c, p in st["line_variance_m2_s4"].items()
                    for k, x in zip(st["orders"], p) if x > 0})
    start = {}
    for c, k in pairs:
        start[(c, k)] = float(np.median([p[st["orders"].index(k)] for st in starts
                                         for cc, p in st["line_variance_m2_s4"].items()
                                         if cc == c and k in st["orders"] and p[st["orders"].index(k)] > 0]))
    Ds = [st["speed_m_s"] / (np.pi * st["fundamental_hz"]) for st in starts]

    def with_lines(s, D, c):
        fw = s.speed_m_s / (np.pi * D)
        return s.with_(lines=Lines(fw, orders, _line_powers(c, s, fw, orders, pairs, start)))

    # Lines are narrow: step D by 0.05 % (a 100 Hz harmonic moves 0.05 Hz, a tenth of a bin).
    grid = np.exp(np.arange(np.log(min(Ds)) - 0.01, np.log(max(Ds)) + 0.01, 5e-4))
    D, _ = _scan(lambda D: _pooled_chi2(ctxs, _levelled(ctxs, states, with_lines, D)), grid)
    new = _levelled(ctxs, states, with_lines, D)
    fws = [s.lines.fundamental_hz for s in new]
    return new, {"wheel_diameter_effective_m": D, "orders": list(orders), "fundamental_hz_per_ride": fws,
                 "line_variance_m2_s4_per_ride": [{c: [float(x) for x in p] for c, p in s.lines.power.items()}
                                                  for s in new]}, 1 + len(pairs) * len(new), fws


def shared_fit(cause: str, ctxs, states, starts):
    """One shared extension of ``cause`` over the rides.

    Parameters
    ----------
    cause : str
        A cause of :data:`~freqscoot.diagnosis.causes.CAUSES` (not :data:`RIDE_SPECIFIC`).
    ctxs, states : sequences
        Per ride :class:`~freqscoot.diagnosis.road_level.Context` and current joint
        :class:`~freqscoot.diagnosis.expected.ModelState`.
    starts : list of dict
        The rides' own fitted parameters of the cause (their extensions' ``parameters``,
        with ``speed_m_s`` [m/s] added), the starting points.

    Returns
    -------
    (states, parameters, n_params, frequency_hz per ride) or None if the shared fit ends on
    the edge of the cause's plausible range (the data want something else).
    """
    if cause in CALIBRATION_CAUSES:
        return _shared_calibration(cause, ctxs, states, starts)
    if cause == "speed_mismatch":
        return _shared_speed(ctxs, states, starts)
    if cause in ("road_waviness", "tire_enveloping", "road_cutoff"):
        return _shared_road(cause, ctxs, states, starts)
    if cause == "unmodelled_mode":
        return _shared_mode(ctxs, states, starts)
    if cause == "sensor_noise":
        return _shared_noise(ctxs, states, starts)
    if cause == "periodic_excitation":
        return _shared_lines(ctxs, states, starts)
    raise FreqscootError("cause", cause, "has no shared form (ride-specific causes: " + ", ".join(RIDE_SPECIFIC) + ")")


def _score(ctxs, states, fit, found):
    new, params, k, fr = fit
    before = [c.chi2(s) for c, s in zip(ctxs, states)]
    d = [b - c.chi2(n) for c, b, n in zip(ctxs, before, new)]
    # A ride's drop within float64 rounding of its misfit is no drop (acceptance.HOLDOUT_ROUNDING).
    d = [0.0 if abs(x) <= HOLDOUT_ROUNDING * abs(b) else x for x, b in zip(d, before)]
    price = k * np.log(sum(c.n_eff for c in ctxs))
    held = [x for i, x in enumerate(d) if i not in found]
    return {"delta_chi2": float(sum(d)), "delta_chi2_per_ride": d, "bic_price": float(price),
            "bic_gain": float(sum(d) - price), "n_params": k,
            "held_out_delta_chi2": float(sum(held)) if held else None}


def _check_rides(runs, names):
    if len(runs) < 2:
        raise FreqscootError("runs", len(runs), "diagnose_rides needs at least 2 rides; one ride is diagnose()")
    chans = tuple(runs[0].channels)
    for r, n in zip(runs, names):
        if tuple(r.channels) != chans:
            raise FreqscootError("channels", f"{n}: {', '.join(r.channels)}",
                                 f"every ride must have the channels of {names[0]} ({', '.join(chans)})")
        v = getattr(r, "speed_kmh", None)
        if v is None or not np.isfinite(v) or v <= 0:
            raise FreqscootError("speed_kmh", f"{n}: {v}", "every ride needs its speed (> 0 km/h, sidecar or trace)")


def _ride_specific(d: Diagnosis) -> list:
    return [{"cause": e["cause"], "name": e["name"], "parameters": e["parameters"]}
            for e in d.extensions if e["cause"] in RIDE_SPECIFIC]


def diagnose_rides(runs, config=None, *, names=None, band=BAND_HZ, resolution_hz=RESOLUTION_HZ,
                   causes=None, wheel_tolerance=None, speed_tolerance=None, progress=None) -> JointDiagnosis:
    """Diagnose several rides of one scooter and rider jointly (module docstring).

    Parameters
    ----------
    runs : sequence of MeasuredRun
        At least two rides with the same channels [m/s²] and a speed each (sidecar
        ``speed_kmh`` [km/h] or a trace).
    config : str, Path or Config, optional
        Model case for every ride (default: the paper case nearest in tire pressure, per
        ride); each ride's speed, pressure and rider mass are its own.
    names : sequence of str, optional
        Names for the JSON (default ``ride1``, ``ride2``, …).
    band, resolution_hz, causes, wheel_tolerance, speed_tolerance
        As :func:`~freqscoot.diagnosis.diagnose.diagnose`, for each ride's own diagnosis (whose
        line findings start the shared wheel diameter's fit).
    progress : callable, optional
        Called with the stage's text (``"diagnosing ride 2 of 3 alone"``, then the joint fit's)
        as each begins: the CLI's progress lines (each stage takes seconds per ride).
    """
    runs = list(runs)
    names = tuple(names) if names is not None else tuple(f"ride{i + 1}" for i in range(len(runs)))
    _check_rides(runs, names)
    say = progress or (lambda _text: None)
    alone = []
    for i, r in enumerate(runs, 1):
        say(f"diagnosing ride {i} of {len(runs)} alone")
        alone.append(diagnose(r, config, band=band, resolution_hz=resolution_hz, causes=causes,
                              wheel_tolerance=wheel_tolerance, speed_tolerance=speed_tolerance))
    alone = tuple(alone)
    say(f"fitting the shared extensions over the {len(runs)} rides")
    ctxs = [d.context for d in alone]
    # Start: the unextended model per ride, with the ride's own low-frequency terms.
    states = []
    for d in alone:
        low = {}
        for e in d.extensions:
            if e["cause"] in RIDE_SPECIFIC:
                p = e["parameters"]
                low.update({c: (p["level_m2_s4_per_hz"][c], p["corner_hz"][c]) for c in p["level_m2_s4_per_hz"]})
        states.append(d.context.fit_level(d.state_before.with_(low=low)))
    found: dict = {}
    for i, d in enumerate(alone):
        for e in d.extensions:
            if e["cause"] not in RIDE_SPECIFIC:
                found.setdefault(e["cause"], {})[i] = {**e["parameters"], "speed_m_s": d.state_before.speed_m_s}

    def fit(cause, sts):
        return shared_fit(cause, ctxs, sts, list(found[cause].values()))

    # Rank on the unextended joint model, then accept greedily in that order (refitted).
    first = {c: fit(c, states) for c in found}
    order = sorted(found, key=lambda c: -_score(ctxs, states, first[c], found[c])["bic_gain"] if first[c] else np.inf)
    findings, extensions, not_shared = [], [], []
    # Rides by file name where those are unique (the CLI names rides by their paths).
    base = [Path(n).name for n in names]
    short = base if len(set(base)) == len(base) else list(names)
    for cause in order:
        res = fit(cause, states)
        rides_found = sorted(found[cause])
        if res is None:
            not_shared.append({"cause": cause, "rides": rides_found,
                               "reason": "the shared fit ends on the edge of the plausible range"
                               + (", or a wheelbase inside its plausible range explains the ripple as well"
                                  if cause == "speed_mismatch" else "")})
            continue
        sc = _score(ctxs, states, res, found[cause])
        worse = [i for i, x in enumerate(sc["delta_chi2_per_ride"]) if not x > 0]
        if not sc["bic_gain"] > 0 or worse:
            # The reason names the rides by their names: the JSON's index lists count from 0, the
            # console's numbers from 1, and a name reads the same in both.
            reason = ("the pooled chi-square drop does not beat the BIC price" if not sc["bic_gain"] > 0 else
                      f"it does not lower the misfit of {', '.join(short[i] for i in worse)}"
                      + (" (not found there alone)" if all(i not in found[cause] for i in worse) else ""))
            not_shared.append({"cause": cause, "rides": rides_found, "rides_not_improved": worse, "reason": reason,
                               "evidence": sc})
            continue
        new, params, k, fr = res
        if cause == "unmodelled_mode" and wider_than_shared_mode(ctxs, states, params, list(found[cause].values())):
            not_shared.append({"cause": cause, "rides": rides_found, "evidence": sc,
                               "reason": f"its damping ratio ends on the plausible upper end ({ZETA_RANGE[1]:g}) and the "
                                         "rides prefer a wider resonance: a broad misfit they share, not a structural mode"})
            continue
        err_b = [c.error_db(s) for c, s in zip(ctxs, states)]
        err_a = [c.error_db(s) for c, s in zip(ctxs, new)]
        chans = _channels(cause, params, alone, rides_found)
        gains = [float(np.mean([b[c] - a[c] for c in chans])) for b, a in zip(err_b, err_a)]
        fixed = cause in ("unmodelled_mode",) + CALIBRATION_CAUSES
        same, other = found_alone(cause, params, found[cause])
        findings.append({"cause": cause, "channels": list(chans),
                         "frequency_hz": _mean_frequency(fr) if fixed else None,
                         "frequency_hz_per_ride": fr, "rides_found_alone": same,
                         "rides_found_other_parameter": other,
                         "speed_scaled": cause in ("periodic_excitation", "road_cutoff", "tire_enveloping",
                                                   "speed_mismatch"),
                         "evidence": {**sc, "gain_db_per_ride": gains}, "description": DESCRIPTIONS[cause]})
        extensions.append({"name": next(e["name"] for e in alone[rides_found[0]].extensions if e["cause"] == cause),
                           "cause": cause, "parameters": params, "gain_db": float(np.mean(gains))})
        states = new
    states = _backfit(ctxs, states, findings, extensions, found)
    states, consistent = refit_shared(ctxs, states, findings, extensions, short)
    return JointDiagnosis(names, alone, tuple(states), findings, extensions, not_shared,
                          tuple(_ride_specific(d) for d in alone), consistency_table(alone, names), consistent)


def _pooled_blocks(ctxs, jacobians, short) -> tuple:
    """``(blocks, labels)`` of :func:`~freqscoot.diagnosis.causes.calibration.deviance_scale` for the
    rides' Jacobians ``[(J, S, labels)]`` (:func:`~freqscoot.diagnosis.causes.calibration._jacobian`,
    the profiled parameter first, the road level last and unlabelled): a shared parameter (a
    shared extension's, the same label in every ride) is one column; a ride's own terms
    (:data:`RIDE_SPECIFIC`, the low-frequency ones) and its road level are its own columns."""
    labels, blocks = [], []
    for ctx, (J, S, lab), name in zip(ctxs, jacobians, short):
        own = [f"{x} ({name})" if x.startswith(LOW_BAND_LABEL) else x for x in lab] + [f"{LEVEL_LABEL} ({name})"]
        labels += [x for x in own if x not in labels]
        blocks.append((ctx, J, S, [labels.index(x) for x in own]))
    return blocks, labels


def _summed(profiles):
    """The rides' misfit profiles (each ``chi_at(x)``) as one: their χ² summed at each ``x``."""
    return lambda x: sum(chi_at(x) for chi_at in profiles)


def refit_shared(ctxs, states, findings, extensions, short) -> tuple:
    """The shared calibrations and road exponent re-fitted in the final joint model with their 95 %
    intervals pooled over the rides, and those whose interval holds the model's value set apart
    (the single-run rule: :func:`~freqscoot.diagnosis.causes.calibration.refit_calibration`,
    :func:`~freqscoot.diagnosis.causes.road.refit_waviness`,
    :func:`~freqscoot.diagnosis.diagnose.set_apart_consistent`).

    The profile is the pooled misfit Σ_r χ²_r over the shared parameter, each ride's road level
    re-fitted at each value and the other shared extensions held; the deviance is scaled to the
    sandwich variance of the rides' summed composite likelihoods (the rides are independent
    records: their information and score variances add), with the other shared parameters one
    nuisance each and every ride's own terms and road level its own. A calibration is profiled
    in ln θ of the absolute value shared by the rides over the cause's plausible factor range
    about the first ride's model value; the road exponent w on :data:`WAVINESS_RANGE`.

    ``short`` the rides' names (for the nuisance labels). Findings and extensions are updated in
    place (values, interval entries, ``parameter``/``mode`` or ``road_parameter`` in the evidence);
    returns ``(states, consistent_with_model records)``.
    """
    paths = [next(k for k in e["parameters"] if k != "model_value") for e in extensions
             if e["cause"] in CALIBRATION_CAUSES]
    for fd, ex in zip(findings, extensions):
        cause, ev = fd["cause"], fd["evidence"]
        if cause in CALIBRATION_CAUSES:
            path = next(k for k in ex["parameters"] if k != "model_value")
            v0 = float(ex["parameters"]["model_value"])
            element, (f_lo, f_hi) = next((e, r) for p, e, r, _ in PARAMETERS[cause] if p == path)
            jac = [_jacobian(c, s, [path] + [p for p in paths if p != path]) for c, s in zip(ctxs, states)]
            x0 = float(np.log(float(states[0].config[path])))
            x, entries = _profile_refit(*_pooled_blocks(ctxs, jac, short), x0, np.log(v0 * f_lo), np.log(v0 * f_hi),
                                        _summed([path_profile(c, s, path) for c, s in zip(ctxs, states)]), np.exp)
            val = float(np.exp(x))
            if x != x0:
                states = [c.fit_level(s.with_(config=s.config.replace(**{path: val}))) for c, s in zip(ctxs, states)]
            _, m0, _ = calibrated_mode(ctxs[0].base_config, states[0].config, element)
            ev.update({**entries, "parameter": path, "element": element, "mode": m0.label if m0 is not None else None,
                       "plausible_range": [v0 * f_lo, v0 * f_hi], "estimate_at_acceptance": ex["parameters"][path],
                       "estimate": val if entries["identifiable"] else None})
            ex["parameters"] = {**ex["parameters"], path: val}
        elif cause == "road_waviness":
            jac = [road_parameter_jacobian(c, s, paths, "waviness") for c, s in zip(ctxs, states)]
            x0 = float(states[0].waviness)
            x, entries = _profile_refit(*_pooled_blocks(ctxs, jac, short), x0, *WAVINESS_RANGE,
                                        _summed([road_profile(c, s, "waviness") for c, s in zip(ctxs, states)]), float,
                                        level_pivot=True)
            if x != x0:
                states = [c.fit_level(s.with_(waviness=x)) for c, s in zip(ctxs, states)]
            ev.update({**entries, "road_parameter": "waviness",
                       "road_parameter_model_value": float(ctxs[0].base_config["road_waviness"]),
                       "road_parameter_range": list(WAVINESS_RANGE), "estimate_at_acceptance": ex["parameters"]["waviness"],
                       "estimate": x if entries["identifiable"] else None})
            ex["parameters"] = {**ex["parameters"], "waviness": x}
    return states, set_apart_consistent(findings, extensions)


def interval_clause(finding: dict) -> str:
    """A shared finding's pooled 95 % interval in words (:func:`refit_shared`), '' where it has none."""
    ev = finding["evidence"]
    if "interval_95" not in ev:
        return ""
    if ev["interval_95"] is None:
        return f"; no 95 % interval over the rides: {ev['interval_note']}"
    lo, hi = ev["interval_95"]
    return f"; 95 % interval over the rides {lo:.4g}-{hi:.4g}"


def found_alone(cause: str, shared: dict, alone: dict) -> tuple[list, list]:
    """``(same, other)``: the rides (0-based, sorted) whose own diagnosis found ``cause``
    (``alone``: {ride: its extension's parameters}), split by whether a calibration cause's
    ride calibrated a parameter of the shared extension ``shared`` (its parameters) or another
    of the cause's (the front damping where the rear is shared): counted with the others, such
    a ride read as agreement. Other causes have one parameter set: every ride is ``same``."""
    rides = sorted(alone)
    if cause not in CALIBRATION_CAUSES:
        return rides, []
    paths = set(shared) - {"model_value"}
    same = [i for i in rides if paths & set(alone[i])]
    return same, [i for i in rides if i not in same]


def other_parameter_clause(fd: dict, rides) -> str:
    """The clause naming the rides (as ``rides(indices)`` writes them) that found a shared
    calibration's cause alone on another of its parameters, or ``""``."""
    other = fd.get("rides_found_other_parameter") or []
    return f" (on another parameter of {fd['cause']} in rides {rides(other)})" if other else ""


def _without(cause, s: ModelState, params: dict) -> ModelState:
    """``s`` with the shared extension ``params`` of ``cause`` taken out (None: it cannot be)."""
    if cause in CALIBRATION_CAUSES:
        path = next(p for p in params if p != "model_value")
        return s.with_(config=s.config.replace(**{path: params["model_value"]}))
    if cause == "road_cutoff":
        slope = params.get("model_cutoff_slope")
        return s.with_(lambda_min_m=params["model_lambda_min_m"], cutoff_slope=float("inf") if slope is None else slope)
    if cause == "road_waviness":
        return s.with_(waviness=float(s.config["road_waviness"]), longwave_break_n=0.0, longwave_slope=0.0)
    if cause == "tire_enveloping":
        return s.with_(envelope_m=0.0)
    if cause == "sensor_noise":
        return s.with_(noise={c: x for c, x in s.noise.items() if c not in params["floor_m2_s4_per_hz"]})
    if cause == "unmodelled_mode":
        return s.with_(modes=tuple(m for m in s.modes if m.frequency_hz != params["frequency_hz"]))
    if cause == "periodic_excitation":
        return s.with_(lines=None)
    return None          # speed_mismatch: the ratio multiplies the speed, λ_min and a; not refitted


def _backfit(ctxs, states, findings, extensions, found):
    """One backfitting pass: each accepted shared extension refitted with all the others in place.

    Greedy acceptance fits an early extension without the later ones (a road cut-off fitted
    before the sensor floor is pushed up by the noise above it); refitting each once on the
    final model removes that order dependence. A refit is kept only where it lowers the
    pooled chi-square. Parameters and frequencies are updated; the evidence numbers stay
    those of the acceptance step (``evidence.backfitted`` says whether the refit was kept).
    """
    for fd, ex in zip(findings, extensions):
        cause = ex["cause"]
        base = [_without(cause, s, ex["parameters"]) for s in states]
        kept = False
        if all(b is not None for b in base):
            res = shared_fit(cause, ctxs, [c.fit_level(b) for c, b in zip(ctxs, base)], list(found[cause].values()))
            if res is not None and _pooled_chi2(ctxs, res[0]) < _pooled_chi2(ctxs, states):
                states, ex["parameters"], _, fr = res[0], res[1], res[2], res[3]
                fd["frequency_hz_per_ride"] = fr
                if fd["frequency_hz"] is not None:
                    fd["frequency_hz"] = _mean_frequency(fr)
                kept = True
        fd["evidence"]["backfitted"] = kept
    return states


def _mean_frequency(fr) -> float | None:
    """A shared finding's frequency [Hz]: the mean over the rides whose band holds it (a
    calibration's mode outside a ride's band has none there, ``band_frequency``), else None."""
    held = [x for x in fr if x is not None]
    return float(np.mean(held)) if held else None


def _channels(cause, params, alone, rides_found):
    if cause == "unmodelled_mode":
        return tuple(c for c, p in params["participation"].items() if p > 0)
    if cause == "sensor_noise":
        return tuple(params["floor_m2_s4_per_hz"])
    chans = {c for i in rides_found for f in alone[i].findings if f["cause"] == cause for c in f["channels"]}
    return tuple(c for c in alone[0].context.channels if c in chans)


def consistency_table(alone, names) -> list:
    """Per cause found by any ride: each ride's own value and whether the rides agree.

    Rows ``{"cause", "quantity", "rule", "rides": [{"run", "found", "quantity", "value",
    "frequency_hz", "interval_95"}], "spread": max |x/median − 1| [-], "agree": bool or None}``.
    Rides that calibrate different parameters for one cause (front tire in one, ankle in
    another) make ``quantity`` "mixed" and ``agree`` false. Compared
    quantity: ``frequency_hz`` (added mode), ``lambda_min_m`` = v/f_c (road cut-off),
    ``wheel_diameter_effective_m`` = v/(π f_w) (lines), the calibrated parameter (with its
    95 % interval: agree = the intervals overlap; None if a ride has no interval), else the
    fitted scalar (5 % rule; a low-band term's corner by its 95 % profile interval where the rides
    give one). ``agree`` is None where fewer than two rides found the cause.
    """
    rows = []
    causes = []
    for d in alone:
        causes += [f["cause"] for f in d.findings if f["cause"] not in causes]
    for cause in causes:
        per = []
        for d, n in zip(alone, names):
            f = next((f for f in d.findings if f["cause"] == cause), None)
            e = next((e for e in d.extensions if e["cause"] == cause), None)
            if f is None:
                per.append({"run": str(n), "found": False, "quantity": None, "value": None, "frequency_hz": None,
                            "interval_95": None})
                continue
            q, val = _quantity(cause, e["parameters"], f, d.state_before.speed_m_s)
            # A road cut-off the ride's data do not show in its band carries the model's own cut-off
            # as its frequency (causes.road.fit_road_cutoff), not v/λ_min of the value compared.
            per.append({"run": str(n), "found": True, "value": val,
                        "frequency_hz": None if cutoff_above_band(f) else f["frequency_hz"],
                        "interval_95": _interval(f["evidence"]), "quantity": q})
        got = [p for p in per if p["found"] and isinstance(p["value"], float)]
        qs = {p["quantity"] for p in per if p["found"]}
        quantity = qs.pop() if len(qs) == 1 else "mixed"
        # By intervals where the quantity has them (calibrations; a low-band term's corner), else by 5 %.
        by_interval = cause in CALIBRATION_CAUSES or (bool(got) and all(p["interval_95"] for p in got))
        spread = agree = None
        if quantity == "mixed":
            agree = False              # the rides calibrate different parameters for one cause
        elif len(got) >= 2:
            v = np.array([p["value"] for p in got])
            spread = float(np.max(np.abs(v / np.median(v) - 1)))
            if by_interval:
                iv = [p["interval_95"] for p in got]
                agree = None if any(x is None for x in iv) else bool(max(x[0] for x in iv) <= min(x[1] for x in iv))
            else:
                agree = bool(spread <= FREQUENCY_AGREEMENT)
        rows.append({"cause": cause, "quantity": quantity, "rides": per, "spread": spread, "agree": agree,
                     "rule": "95 % intervals overlap" if by_interval else f"within {FREQUENCY_AGREEMENT:.0%} of the median"})
    return rows


def _interval(evidence: dict):
    """A finding's 95 % interval of its compared quantity, or None: a calibration's ``interval_95``; a
    low-band term's corner interval (``corner_interval_95_hz``; over several channels their hull,
    the finding's frequency being their median corner)."""
    if evidence.get("interval_95"):
        return evidence["interval_95"]
    iv = list((evidence.get("corner_interval_95_hz") or {}).values())
    return [min(x[0] for x in iv), max(x[1] for x in iv)] if iv else None


def _quantity(cause, params, finding, v):
    """The speed-independent quantity a ride's finding is compared by, and its value."""
    if cause in CALIBRATION_CAUSES:
        path = finding["evidence"]["parameter"]
        return path, float(params[path])
    if cause == "unmodelled_mode":
        return "frequency_hz", float(params["frequency_hz"])
    if cause == "road_cutoff":
        return "lambda_min_m", float(params["lambda_min_m"])
    if cause == "periodic_excitation":
        return "wheel_diameter_effective_m", float(v / (np.pi * params["fundamental_hz"]))
    if cause == "speed_mismatch":
        return "speed_ratio", float(params["speed_kmh"] / params["logged_speed_kmh"])
    if cause == "road_waviness":
        return "waviness", float(params["waviness"])
    scalar = {k: x for k, x in params.items() if isinstance(x, (int, float)) and not isinstance(x, bool)}
    if len(scalar) >= 1:
        k = sorted(scalar)[0]
        return k, float(scalar[k])
    return "frequency_hz", (None if finding["frequency_hz"] is None else float(finding["frequency_hz"]))


def joint_text(result: dict) -> str:
    """The joint diagnosis in words (the report's first page), monospaced."""
    import textwrap
    from pathlib import PurePath

    out = [f"{len(result['rides'])} rides; joint error {result['error_db']['before']:.2f} dB before, "
           f"{result['error_db']['after']:.2f} dB after (gain {result['gain_db']:.2f} dB); model {result['config']}", ""]
    out.append(f"{'ride':<34}{'km/h':>6}  {'road':>4}  {'before':>7}  {'joint':>7}  {'alone':>7}")
    for i, r in enumerate(result["rides"], 1):
        # The file name (the JSON keeps the path): a path cut to the column's width lost its start.
        name = f"{i}. {PurePath(str(r['run'])).name}"
        out.append(f"{name[:33]:<34}{r['operating_point']['speed_kmh']:>6.1f}  {r['road']['class']:>4}  "
                   f"{r['error_db']['before']:>7.2f}  {r['error_db']['after']:>7.2f}  {r['alone']['error_db']['after']:>7.2f}")
    out += ["", "Shared findings:"]
    for fd, ex in zip(result["findings"], result["extensions"]):
        fr = "" if fd["frequency_hz"] is None else f" at {fd['frequency_hz']:.2f} Hz"
        params = ", ".join(f"{p} = {v:.4g}" for p, v in ex["parameters"].items() if isinstance(v, (int, float)))
        out += textwrap.wrap(f"- {fd['cause']}{fr} ({', '.join(fd['channels'])}): {params}"
                             f"{interval_clause(fd)}; Δχ² = "
                             f"{fd['evidence']['delta_chi2']:.0f} over the rides, BIC price "
                             f"{fd['evidence']['bic_price']:.0f}; found alone in rides "
                             f"{', '.join(str(i + 1) for i in fd['rides_found_alone']) or 'none'}"
                             + other_parameter_clause(fd, lambda r: ", ".join(str(i + 1) for i in r)), 95)
    if not result["findings"]:
        out.append("- none")
    if result.get("consistent_with_model"):
        out += ["", "Shared, consistent with the model (not findings):"]
        out += [line for c in result["consistent_with_model"]
                for line in textwrap.wrap(f"- {c['cause']}: {c['statement']}", 95, subsequent_indent="  ")]
    out += ["", "Found alone, not shared:"]
    out += [line for n in result["not_shared"] for line in textwrap.wrap(
        f"- {n['cause']} (rides {', '.join(str(i + 1) for i in n['rides'])}): {n['reason']}", 95,
        subsequent_indent="  ")] or ["- none"]
    out += ["", "Consistency of the rides' own fits:"]
    for row in result["consistency"]:
        if row["quantity"] == "mixed":
            # Different parameters (a scale factor beside N·s/m): each value with its own name and unit,
            # and no comparison of numbers that are not of one quantity.
            vals = ", ".join("–" if p["value"] is None else f"{p['quantity']} {p['value']:.4g} {_unit_of(p['quantity'])}"
                             for p in row["rides"])
            text = f"- {row['cause']}: {vals}; the rides name different parameters for it: not comparable"
        else:
            vals = ", ".join("–" if p["value"] is None else f"{p['value']:.4g}" for p in row["rides"])
            agree = {True: "the rides agree", False: "the rides DISAGREE",
                     None: "not judged (fewer than two rides with a value" + (" and an interval" if "interval" in row["rule"]
                                                                               else "") + ")"}[row["agree"]]
            text = f"- {row['cause']}: {row['quantity']} = {vals}; rule: {row['rule']}: {agree}"
        out += textwrap.wrap(text, 95, subsequent_indent="  ")
    return "\n".join(out)


#: Units [SI] of the fitted quantities the consistency table compares that are no configuration
#: path, by their names' suffix (``contact_length_front_m``, ``patch_sigma_m``, ``corner_hz``).
_SUFFIX_UNITS = (("_m2_s4_per_hz", "(m/s²)²/Hz"), ("_hz", "Hz"), ("_m", "m"))


def _unit_of(path: str) -> str:
    """A model parameter's unit (the config schema's; '-' for a factor), else the unit its name's
    suffix states (:data:`_SUFFIX_UNITS`), else ''."""
    from freqscoot.config import SCHEMA

    spec = SCHEMA.get(path)
    if spec is not None:
        return spec.unit
    return next((u for suffix, u in _SUFFIX_UNITS if path.endswith(suffix)), "")


def write_joint_report(joint: JointDiagnosis, path) -> None:
    """PDF of a joint diagnosis: the summary page, then per ride and channel measured vs
    unextended vs joint model (:func:`~freqscoot.diagnosis.report.channel_figure`). Atomic."""
    from pathlib import PurePath
    from types import SimpleNamespace

    from .report import channel_figure, write_pages

    def figures():
        for i, d in enumerate(joint.alone):
            eb, ea = joint.ride_errors(i)
            view = SimpleNamespace(context=d.context, state_before=d.state_before, state_after=joint.states[i],
                                   error_before=eb, error_after=ea)
            for c in d.context.channels:
                fig = channel_figure(view, c)
                fig.axes[0].set_title(f"ride {i + 1} ({PurePath(str(joint.names[i])).name}), {c}: error {eb[c]:.2f} dB "
                                      f"before,\n{ea[c]:.2f} dB with the shared extensions", fontsize=9)
                yield fig, ("Rides", f"{i + 1}. {PurePath(str(joint.names[i])).name}: {c}")

    write_pages(path, "freqscoot joint diagnosis", "freqscoot: rides of one scooter diagnosed jointly",
                joint_text(joint.to_dict()), figures(), fontsize=7)
