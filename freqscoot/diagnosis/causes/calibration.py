"""Calibration causes: a model parameter that differs from the scooter's (``stiffness_mismatch``,
``damping_mismatch``, ``frame_mismatch``) or from the logged operating point (``speed_mismatch``).

Every parameter is scanned over its plausible range in one batched model evaluation
(:meth:`Context.unit_batch`, road level fitted per member), then refined on a finer
batch between the best point's neighbours. A best value on the edge of the range means
the data want the parameter outside what is physically plausible: that parameter is not
offered as the cause (the misfit is something else). Within a cause the parameter with
the lowest misfit is the candidate.

Attribution: the parameter's element (or mass) is tied to the model mode that holds the
largest share of its strain energy (stiffness, damping; ``Mode.strain_energy``) or of its
kinetic energy (frame mass/inertia; ``Mode.kinetic_energy``), so a finding reads "the
model's front wheel-hop damping is 25 % high" and its frequency is that mode's in the
calibrated model.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...enveloping import model_of
from ...model import rider as rider_model
from ...model.assembly import assemble
from ...model.modes import mode_list
from ..expected import ModelState
from ..road_level import Context
from ..significance import chi2_threshold, per_test_alpha, quasi_dispersion
from .base import Candidate, _helped

#: cause -> [(config path, element or DOF of attribution, range as factors of the model
#: value (or absolute, for the CoG), source of the range)].
PARAMETERS = {
    "stiffness_mismatch": [
        ("tires.stiffness_scale_front", "tire_front", (0.3, 3.0),
         "paper Section 4: the 1.5 bar rear wheel needs × 0.44 on Table 1; tire-to-tire and pressure spread"),
        ("tires.stiffness_scale_rear", "tire_rear", (0.3, 3.0), "as front"),
        ("rider.ankle_stiffness_Nm_rad", "ankle", (0.25, 4.0),
         "assumption: standing ankle stiffness varies ~4× with co-contraction (Loram & Lakie 2002, J. Physiol. 545)"),
        ("rider.deck_stiffness_scale", "deck_rider", (0.25, 4.0), rider_model.INTERFACE_SCALE_SOURCE),
    ],
    "damping_mismatch": [
        ("tires.damping_front_Ns_m", "tire_front", (0.1, 10.0),
         "the model's 100 N·s/m is an order-of-magnitude assumption (config source): a decade each way"),
        ("tires.damping_rear_Ns_m", "tire_rear", (0.1, 10.0), "as front"),
        ("rider.ankle_damping_Nms_rad", "ankle", (0.25, 4.0), "assumption: as the ankle stiffness"),
        ("rider.deck_damping_scale", "deck_rider", (0.25, 4.0), rider_model.INTERFACE_SCALE_SOURCE),
    ],
    "frame_mismatch": [
        ("frame.mass_kg", "frame_heave", (0.6, 1.8),
         "assumption: kick e-scooters of one class weigh 10-18 kg with battery and hub motor"),
        ("frame.pitch_inertia_kgm2", "frame_pitch", (0.5, 2.0), "assumption: follows mass and battery placement"),
        ("frame.cg_x_m", "frame_pitch", (0.6, 1.4), "assumption: battery under the deck or in the stem"),
        ("wheelbase_m", "frame_pitch", (0.93, 1.07),
         "assumption: axle-to-axle distance of one scooter class ±7 % (the ripple spacing v/p is sensitive to it)"),
    ],
}
_GRID = 21
_REFINE = 9


#: A tire's own mode: the wheel-hop mode of its wheel (its label), whatever share of the
#: tire's strain energy the slower frame modes hold (at the pitch/bounce modes the frame
#: rocks on both tires, so the tires' share there is large too, but the wheel-hop mode is
#: the one the tire's stiffness and damping place and shape).
_OWN_MODE = {"tire_front": "front_wheel", "tire_rear": "rear_wheel"}


def attributed_mode(cfg, element: str):
    """``(share, mode)``: the mode a parameter of ``element`` is tied to and ``element``'s share
    of its strain energy (or the DOF's of its kinetic energy): the element's own mode
    (:data:`_OWN_MODE`) where it has one, else the mode holding the largest share."""
    modes = mode_list(assemble(cfg.flat()))

    def share(m):
        return m.strain_energy.get(element, m.kinetic_energy.get(element, 0.0))

    own = [m for m in modes if _OWN_MODE.get(element) in (m.label or "").split("+")]
    if own:
        m = max(own, key=share)
        return share(m), m
    best = None
    for m in modes:
        if best is None or share(m) > best[0]:
            best = (share(m), m)
    return best


def followed_mode(mode, cfg):
    """The mode of ``cfg`` with ``mode``'s shape (one-to-one mass-weighted MAC,
    :func:`freqscoot.model.matching.match_modes`), or None: a calibrated model's mode is
    the model's mode followed by shape, not the one that carries the same label (labels
    swap where two modes veer, e.g. wheel-hop and rider modes near 20 Hz)."""
    from ...model.matching import match_modes

    if mode is None:
        return None
    return match_modes([mode], mode_list(assemble(cfg.flat())), min_mac=0.0)[0].mode


def band_frequency(mode, band_hz) -> float | None:
    """``mode``'s frequency [Hz] where the analysed band ``(lo, hi)`` [Hz] holds it, else None.

    A calibration is tied to its element's mode (:func:`attributed_mode`) wherever that mode
    lies. Where the band does not hold it — a 99 Hz phone's band ends at 0.4·fs = 39.6 Hz,
    below the rear wheel-hop; a run resampled to 20 Hz ends at 8 Hz — the data move the
    parameter through the modes they do hold, and the mode's frequency is the calibrated
    model's, not one the data show: a finding reported "at 55 Hz" from a 1-8 Hz band read
    as though the spectrum held a mode there.
    """
    if mode is None:
        return None
    return float(mode.frequency_hz) if band_hz[0] <= mode.frequency_hz <= band_hz[1] else None


def calibrated_mode(cfg_before, cfg_after, element: str) -> tuple:
    """``(share, model mode, calibrated mode)``: the mode ``element`` is tied to in ``cfg_before``
    (:func:`attributed_mode`) and that mode followed by shape into ``cfg_after``
    (:func:`followed_mode`; None where it has no match)."""
    share, m0 = attributed_mode(cfg_before, element)
    return share, m0, followed_mode(m0, cfg_after)


def scan_parameter(ctx: Context, state: ModelState, path: str, lo: float, hi: float) -> tuple:
    """Best value of ``path`` in [lo, hi]: a log scan in one batch, refined by the parabola
    through the best point and its neighbours (in log θ).

    Returns ``(value, chi2 at the best grid point, on_edge)``.
    """
    grid = np.geomspace(lo, hi, _GRID)
    _, chi = ctx.chi2_level_batch(state, ctx.unit_batch(state, {path: grid}))
    i = int(np.argmin(chi))
    if i in (0, grid.size - 1):
        return float(grid[i]), float(chi[i]), True
    y0, y1, y2 = chi[i - 1], chi[i], chi[i + 1]
    h = np.log(grid[1] / grid[0])
    den = y0 - 2 * y1 + y2
    shift = 0.5 * h * (y0 - y2) / den if den > 0 else 0.0
    return float(grid[i] * np.exp(np.clip(shift, -h, h))), float(y1), False


def _calibrate(ctx: Context, state: ModelState, cause: str, extension: str) -> Candidate | None:
    """Fit each of the cause's parameters; the best one inside its plausible range is the candidate."""
    best = None
    fits = []
    for path, element, (f_lo, f_hi), source in PARAMETERS[cause]:
        v0 = float(state.config[path])
        if v0 <= 0:
            continue
        val, chi, edge = scan_parameter(ctx, state, path, v0 * f_lo, v0 * f_hi)
        if edge:
            continue
        fits.append((chi, path, val))
        if best is None or chi < best[0]:
            best = (chi, path, element, v0, val, source, (f_lo, f_hi))
    if best is None:
        return None
    chi, path, element, v0, val, source, f_lo_hi = best
    # The cause's other parameters that explain the data about as well: quasi-likelihood ratio
    # to the best (over the best fit's residual dispersion, as the narrow causes' tests) below
    # the χ²₁ 95 % point. One run does not tell them apart, so which of them is named is not
    # evidence (rides of one scooter may name different ones for one mode's shift).
    dispersion = quasi_dispersion(chi, ctx.n_eff, 1)
    crit = chi2_threshold(1, 0.05)
    equivalent = [{"parameter": p, "value": v, "quasi_likelihood_ratio": (c - chi) / dispersion}
                  for c, p, v in sorted(fits) if p != path and (c - chi) / dispersion < crit]
    new = ctx.fit_level(state.with_(config=state.config.replace(**{path: val})))
    # The mode is the model's as the user gave it, followed by shape into the calibrated model, as
    # the final model's frequency is (diagnose._refresh_calibration_modes). Attributed in the model as
    # it stood at this round instead, a near tie (the frame's pitch holds 50 % of the kinetic energy of
    # both wheel-hop modes) could name the rear wheel mode while the frequency given was the front's.
    share0, m0, m1 = calibrated_mode(ctx.base_config or state.config, new.config, element)
    label = m0.label if m0 is not None else None
    return Candidate(cause, extension, new, {path: val, "model_value": v0},
                     _helped(ctx, state, new) or ctx.channels, band_frequency(m1, ctx.spectra.band), 1,
                     {"parameter": path, "element": element, "mode": label, "energy_share": share0,
                      "model_mode_hz": m0.frequency_hz if m0 is not None else None,
                      "fitted_mode_hz": m1.frequency_hz if m1 is not None else None,
                      "model_mode_damping_ratio": m0.damping_ratio if m0 is not None else None,
                      "fitted_mode_damping_ratio": m1.damping_ratio if m1 is not None else None,
                      "wheel": {"tire_front": "front", "tire_rear": "rear"}.get(element),
                      "plausible_range_source": source, "equivalent_parameters": equivalent,
                      "interval_95": None, "plausible_range": [v0 * f_lo_hi[0], v0 * f_lo_hi[1]],
                      **_estimate_entries(cause, path, label, share0, v0, val)})


#: The ratio entry of each cause's evidence (``<quantity>_ratio``: fitted / model value).
_QUANTITY = {"stiffness_mismatch": "stiffness", "damping_mismatch": "damping", "frame_mismatch": "frame"}


def _estimate_entries(cause: str, path: str, label, share0: float, v0: float, val: float,
                      identifiable: bool = True, toward=None) -> dict:
    """The evidence entries that state a calibration's value ``val`` against the model's ``v0``.

    ``identifiable`` False (the final model's profile does not fix the value,
    :func:`refit_calibration`): the statement gives no number for it (issue #8 item 4: a
    parameter the data cannot identify is said to be so, not given a number) and ``estimate``
    is None; ``model_error_pct`` and the ratio then describe the value the final model holds,
    not an estimate. ``toward`` ``[end, value]``: the final model's misfit falls on toward that end
    of the plausible range (:func:`refit_calibration`), so ``val`` is the value accepted, not a best
    fit, and the model's error is at least ``pct``."""
    pct = 100.0 * (v0 / val - 1.0)
    mode = f"{label.replace('_', ' ') if label else '?'} mode"
    energy = f"{share0:.0%} of its {'kinetic' if cause == 'frame_mismatch' else 'strain'} energy"
    if identifiable:
        size = f"{'at least ' if toward else ''}{abs(pct):.0f} % {'high' if pct > 0 else 'low'}"
        statement = (f"the model's {path} ({mode}, {energy}) is {size}: {v0:.4g} in the model"
                     + (f"; {val:.4g} (×{val / v0:.3g} the model's) is the value accepted, and the misfit falls on "
                        f"toward the plausible range's {toward[0]} end, {toward[1]:.4g}" if toward else
                        f", {val:.4g} fits the data (×{val / v0:.3g} the model's)"))
        if path == "wheelbase_m":
            # The wheelbase ripple's spacing is v/p: the other reading of it (fit_speed_mismatch names
            # it only where the data tell the two apart).
            statement += (f"; the wheelbase ripple sees v/p, so at the model's wheelbase a speed "
                          f"{100 * (v0 / val - 1):+.1f} % off the logged one gives the same spacing")
    else:
        # The extension earned its place (information criterion, held-out half, the backward step),
        # so the mode differs; which value of this parameter makes it, the data do not say.
        statement = (f"the {mode} does not match the data and calibrating {path} ({energy}; {v0:.4g} in the "
                     f"model) lowers the misfit, but the final model does not identify its value: no estimate")
    return {"model_error_pct": pct, "statement": statement, _QUANTITY[cause] + "_ratio": val / v0,
            "estimate": float(val) if identifiable else None}


def fit_stiffness_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """A model mode at the wrong frequency: calibrate a tire's or the ankle's stiffness."""
    return _calibrate(ctx, state, "stiffness_mismatch", "stiffness_calibration")


def fit_damping_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """A model mode of the wrong height/width: calibrate a tire's or the ankle's damping."""
    return _calibrate(ctx, state, "damping_mismatch", "damping_calibration")


def fit_frame_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """The frame's mass, pitch inertia, CoG or wheelbase differs: both wheel-hop modes (or
    the wheelbase ripple) move together."""
    return _calibrate(ctx, state, "frame_mismatch", "frame_calibration")


#: Speed range scanned [-] (ratio true/logged): a speedometer set for the wrong wheel size
#: is off by up to ~20 % (8.5 vs 10 inch: 18 %); beyond it the run is mislabelled.
SPEED_RANGE = (0.75, 1.25)
#: Smallest speed error [-] named ``speed_mismatch``: a GNSS or calibrated speedometer
#: reads within ±3 % and the wheelbase is known to ±2 % (both move the ripple v/p alike);
#: a smaller misfit of the ripple is a calibration (``frame_mismatch``: wheelbase).
SPEED_TOLERANCE = 0.05
#: Largest ``speed_tolerance`` [-] accepted: beyond ±40 % the run is mislabelled, not mis-measured.
SPEED_TOLERANCE_MAX = 0.4
#: ``speed_tolerance`` [-] of a GNSS speed (a GPX track by default; ``--speed-tolerance`` for a CSV of
#: one): a phone's GNSS speed averaged over minutes is good to about 1 % (smartphone single-point
#: positioning against a measuring wheel: errors under 0.65 m/min at 80-150 m/min; "Determination of
#: Distance and Speed of Motion by the Standard Point Positioning based on Smartphone GNSS", 2023);
#: 3 % leaves room for short rides and urban multipath (assumption). It is below SPEED_TOLERANCE, so
#: no speed error is sought: a wheel-size setting, the error the default 25 % stands for, does not
#: touch a GNSS speed.
GNSS_SPEED_TOLERANCE = 0.03


def speed_tolerance_of(record) -> float:
    """The relative error [-] the logged speed of ``record`` may have (its ``speed_tolerance``, e.g.
    0.03 for a GNSS speed); default the half-width of :data:`SPEED_RANGE` (a speedometer's)."""
    tol = getattr(record, "speed_tolerance", None)
    return float(0.5 * (SPEED_RANGE[1] - SPEED_RANGE[0]) if tol is None else tol)


def speed_range(record) -> tuple | None:
    """``(lo, hi)`` true/logged speed ratios [-] the speed scan covers for ``record``: ``1 ±``
    :func:`speed_tolerance_of`; None where that is below :data:`SPEED_TOLERANCE`, the smallest
    speed error named (a speed known that well has no error worth naming: a ripple that wants
    one is the wheelbase's calibration)."""
    tol = speed_tolerance_of(record)
    return None if tol < SPEED_TOLERANCE else (1.0 - tol, 1.0 + tol)


def speed_scaled(ctx: Context, state: ModelState, x: float) -> ModelState:
    """``state`` at ``x`` times its speed [-] with the road's features where the data put them in
    frequency, as the speed scan has them (:meth:`Context.unit_batch`'s ``speed_scale``): λ_min,
    the Gaussian patch and the physical contact patches (``short_wavelength = "enveloping"``,
    ``enveloping_scale``) ``x`` times longer, a long-wave break's n_b ``1/x``; road level re-fitted."""
    flat = ctx.flat(state.config)
    kw = {"speed_kmh": float(flat["speed_kmh"]) * x}
    if model_of(flat) == "enveloping":
        kw["enveloping_scale"] = float(flat.get("enveloping_scale", 1.0)) * x
    return ctx.fit_level(state.with_(config=state.config.replace(**kw), lambda_min_m=state.lambda_min_m * x,
                                     envelope_m=state.envelope_m * x, longwave_break_n=state.longwave_break_n / x))


def fit_speed_mismatch(ctx: Context, state: ModelState) -> Candidate | None:
    """Speed from the wheelbase-filter ripple (spacing v/p), the cut-off and the level together.

    One batched evaluation over the speed grid (the wheelbase delay p/v is in the model,
    the road spectrum is re-evaluated per speed). A narrow cause: accepted only where the
    likelihood ratio of the fitted speed, divided by the residual dispersion (quasi-
    likelihood, so a misfit elsewhere does not pass for evidence), exceeds the χ²₁ point
    of the cause's share of the false-alarm rate over the independent speeds of the scan
    (the ripple phase 2πf·p/v changes by π over the band for a change of
    ``v/(2 p f_max)``).
    """
    rng = speed_range(ctx.record)
    if rng is None:
        return None
    v0 = float(state.config["speed_kmh"])
    p = float(state.config["wheelbase_m"])

    # The road's cut-off, contact-patch filter and long-wave break stay where the data put them
    # in frequency (λ_min and a scale with the speed, n_b inversely): the scan moves the
    # wheelbase delay p/v.
    def batch(xs):
        return ctx.chi2_level_batch(state, ctx.unit_batch(state, speed_scale=xs))

    grid = np.linspace(rng[0], rng[1], 51)
    _, chi = batch(grid)
    i = int(np.argmin(chi))
    if i in (0, grid.size - 1):
        return None
    fine = np.linspace(grid[i - 1], grid[i + 1], _REFINE)
    _, chi_f = batch(fine)
    x = float(fine[int(np.argmin(chi_f))])
    if abs(x - 1.0) < SPEED_TOLERANCE:
        return None
    new = speed_scaled(ctx, state, x)
    chi0, chi1 = ctx.chi2(state), ctx.chi2(new)
    dispersion = quasi_dispersion(chi1, ctx.n_eff, 1)
    thr = speed_threshold([ctx], [state], rng)
    lr = (chi0 - chi1) / dispersion
    if not lr > thr:
        return None
    wbx = speed_against_wheelbase([ctx], [state], [new], x, thr)
    if wbx is None:
        return None
    wb, wb_lo, wb_hi, inside, lr_wb = wbx
    statement = (f"the wheelbase ripple's spacing v/p is {100 * (x - 1):+.1f} % off the model's: a speed of "
                 f"{v0 * x:.3g} km/h, not the logged {v0:.3g} km/h, or at the logged speed a wheelbase of "
                 f"{wb:.3f} m instead of {p:.3g} m (the ripple alone cannot tell them apart; "
                 + (f"that wheelbase lies inside its plausible {wb_lo:.3f}-{wb_hi:.3f} m, but the speed fits the data "
                    f"better than it, by a quasi-likelihood ratio of {lr_wb:.3g} against {thr:.3g}; check both)" if inside
                    else f"that wheelbase lies outside its plausible {wb_lo:.3f}-{wb_hi:.3f} m, so the speed is the likelier)"))
    return Candidate("speed_mismatch", "speed_estimate", new, {"speed_kmh": v0 * x, "logged_speed_kmh": v0},
                     ctx.channels, v0 * x / 3.6 / p, 1,
                     {"ripple_spacing_logged_hz": v0 / 3.6 / p, "ripple_spacing_fitted_hz": v0 * x / 3.6 / p,
                      "speed_ratio": x, "speed_tolerance": speed_tolerance_of(ctx.record),
                      "likelihood_ratio": lr, "likelihood_ratio_threshold": thr,
                      "dispersion": dispersion, "equivalent_wheelbase_m": wb,
                      "likelihood_ratio_over_equivalent_wheelbase": lr_wb,
                      "wheelbase_plausible_range_m": [wb_lo, wb_hi], "equivalent_wheelbase_plausible": inside,
                      "statement": statement})


def speed_threshold(ctxs, states, rng) -> float:
    """The speed scan's χ²₁ point: the cause's share of the false-alarm rate over the independent
    speeds of a scan over true/logged ratios ``rng`` (the ripple phase 2πf·p/v changes by π over
    the band for a change of ``v/(2 p f_max)``), counted on the ride with the most (one run: a
    one-element list)."""
    n_ind = max(max(1.0, 2 * c.f[-1] * float(s.config["wheelbase_m"]) / s.speed_m_s * (1 / rng[0] - 1 / rng[1]))
                for c, s in zip(ctxs, states))
    return chi2_threshold(1, per_test_alpha("speed_mismatch", n_ind))


def speed_against_wheelbase(ctxs, states, news, x: float, threshold: float):
    """Whether a speed ratio ``x`` [-] (true/logged) fitted on the rides ``ctxs`` at ``states``
    (``news``: those states at the fitted speed, road level refitted) is a speed error rather than
    the wheelbase: ``(wb [m], plausible lo [m], hi [m], inside, quasi-likelihood ratio over wb or
    None)``, or None where the wheelbase explains it. One run is a one-element list
    (:func:`fit_speed_mismatch`); several rides of one scooter share the test
    (:mod:`freqscoot.diagnosis.joint`), their misfits pooled.

    The ripple sees v/p only: the same spacing is the logged speed on a wheelbase wb = p/x. The
    plausible range of wb is the scooter's against the model as the user gave it
    (``frame_mismatch``'s ±7 % of the given wheelbase), whatever a calibration has done to the
    wheelbase since. Declined (None):

    * where wb lies inside it and the wheelbase is already a calibration (the model's ≠ the given
      one): the model's geometry is then a fitted stand-in for the data's frame, so its dynamics
      cannot tell the ripple's delay from the speed. With the road's features held in frequency
      (λ_min, the patches, the long-wave break scale with the speed), the speed then differs from
      a plausible delay p/(x·v) only in the road's level, which is re-fitted: nothing but the
      spacing sees it. Clean test-bench run at 12 km/h (seed 214): the wheelbase calibrated to
      0.758 m (bench 0.782) for the dynamics, then a speed ratio 0.945 (delay 0.802 m) beat the
      logged speed on 0.802 m of geometry by a quasi-likelihood ratio of 96 against 15.8: a speed
      error that was not there;
    * where wb lies inside it and the logged speed on that wheelbase explains the data about as
      well (quasi-likelihood ratio of the speed over it, pooled over the rides, not above
      ``threshold``): beyond the spacing, the speed moves the road's level and its speed-scaled
      shape (G_d(f/v)/v), and only where the data show that is it the speed. Otherwise the
      ripple's misfit is the frame's calibration (``frame_mismatch``: wheelbase), not a narrow
      cause: 33 of 565 public phone rides with a GNSS speed (±3 %) named a speed error of median
      +6.5 %, a wheelbase of 0.751 m, where 92 others calibrated the wheelbase itself
      (docs/real-rides.md).
    """
    base = ctxs[0].base_config or states[0].config
    p = float(states[0].config["wheelbase_m"])
    wb_lo, wb_hi = (float(base["wheelbase_m"]) * r
                    for r in next(rng for q, _, rng, _ in PARAMETERS["frame_mismatch"] if q == "wheelbase_m"))
    wb = p / x
    inside = wb_lo <= wb <= wb_hi
    if not inside:
        return wb, wb_lo, wb_hi, False, None
    if any(float(s.config["wheelbase_m"]) != float(base["wheelbase_m"]) for s in states):
        return None
    chi1 = sum(c.chi2(n) for c, n in zip(ctxs, news))
    dispersion = quasi_dispersion(chi1, sum(c.n_eff for c in ctxs), 1)
    alt = sum(c.chi2(c.fit_level(s.with_(config=s.config.replace(wheelbase_m=float(wb))))) for c, s in zip(ctxs, states))
    lr_wb = (alt - chi1) / dispersion
    return (wb, wb_lo, wb_hi, True, lr_wb) if lr_wb > threshold else None


#: Causes whose finding is a calibrated model parameter (they get an interval).
CALIBRATION_CAUSES = tuple(PARAMETERS)


#: Points of a calibration profile spread evenly (in ln θ) across the plausible range, besides
#: those σ-spaced about the value (cf. the identification's traced profiles, 17 points).
_PROFILE_SPAN_POINTS = 9
#: Step [-] in ln θ of the calibration intervals' central differences (0.1 %: well above the
#: float64 model's rounding, well below any interval's width).
LOG_STEP = 1e-3

INTERVAL_METHOD = ("profile of the diagnosis's misfit (chi-square of the log Welch spectra, road level re-fitted) "
                   "in the final model, its other extensions held at their fitted values; deviance scaled to the "
                   "sandwich (Godambe) variance of the Whittle composite likelihood with the other calibrated "
                   "parameters, road-shape, added-mode, floor and low-frequency parameters and the road level as "
                   "nuisances (Kent 1982; Varin, Reid & Firth 2011)")


#: The first word of the low-frequency terms' nuisance labels (:func:`_nuisances`): a ride's own
#: terms in a joint diagnosis (``joint._pooled_blocks``).
LOW_BAND_LABEL = "low-frequency"


def _nuisances(ctx: Context, state: ModelState) -> list:
    """``[(label, perturb)]``: the final model's fitted parameters other than its configuration
    paths, each with ``perturb(h) -> ModelState`` moving it by ``h`` (in ln of it where it is
    positive, else absolutely). Those the model as given already had (its road shape) are not
    fitted and not listed; the lines' powers are held (they are narrow: a line covers ±2 bins
    and says nothing about a mode's stiffness or damping)."""
    base = ctx.base_config
    out = []
    if state.lambda_min_m != float(base["lambda_min_m"]):
        out.append(("road lambda_min", lambda h: state.with_(lambda_min_m=state.lambda_min_m * np.exp(h))))
    if state.waviness != float(base["road_waviness"]):
        out.append(("road waviness", lambda h: state.with_(waviness=state.waviness + h)))
    if np.isfinite(state.cutoff_slope) and state.cutoff_slope > 0:
        out.append(("road roll-off", lambda h: state.with_(cutoff_slope=state.cutoff_slope * np.exp(h))))
    if state.envelope_m > 0:
        out.append(("contact-patch length", lambda h: state.with_(envelope_m=state.envelope_m * np.exp(h))))
    if state.has_longwave_break:
        out.append(("road long-wave break", lambda h: state.with_(longwave_break_n=state.longwave_break_n * np.exp(h))))
        out.append(("road long-wave slope", lambda h: state.with_(longwave_slope=state.longwave_slope * np.exp(h))))
    if float(state.config["speed_kmh"]) != float(base["speed_kmh"]):
        # As the speed fit moves it: the cut-off, patch and long-wave break stay where they are in frequency.
        out.append(("speed", lambda h: state.with_(config=state.config.replace(
            speed_kmh=float(state.config["speed_kmh"]) * np.exp(h)), lambda_min_m=state.lambda_min_m * np.exp(h),
            envelope_m=state.envelope_m * np.exp(h), longwave_break_n=state.longwave_break_n * np.exp(-h))))
    for k, m in enumerate(state.modes):
        out.append((f"added mode {k} frequency",
                    lambda h, k=k, m=m: _with_mode(state, k, frequency_hz=m.frequency_hz * np.exp(h))))
        out.append((f"added mode {k} damping",
                    lambda h, k=k, m=m: _with_mode(state, k, damping_ratio=m.damping_ratio * np.exp(h))))
        for c, p in m.participation.items():
            if p != 0 and c in ctx.channels:
                out.append((f"added mode {k} participation at {c}", lambda h, k=k, m=m, c=c: _with_mode(
                    state, k, participation={**m.participation, c: m.participation[c] + h})))
    for c, N in state.noise.items():
        if N > 0:
            out.append((f"noise floor {c}",
                        lambda h, c=c, N=N: state.with_(noise={**state.noise, c: N * np.exp(h)})))
    for c, (P, fc) in state.low.items():
        out.append((f"{LOW_BAND_LABEL} power {c}", lambda h, c=c, P=P, fc=fc: state.with_(
            low={**state.low, c: (P * np.exp(h), fc)})))
        out.append((f"{LOW_BAND_LABEL} corner {c}", lambda h, c=c, P=P, fc=fc: state.with_(
            low={**state.low, c: (P, fc * np.exp(h))})))
    return out


def _with_mode(state: ModelState, k: int, **fields) -> ModelState:
    """``state`` with fields of its added mode ``k`` replaced."""
    modes = list(state.modes)
    modes[k] = replace(modes[k], **fields)
    return state.with_(modes=tuple(modes))


def _jacobian(ctx: Context, state: ModelState, paths) -> tuple:
    """``(J, S, labels)``: ``J = ∂ln S/∂(ln θ_paths, nuisances, ln G_d(n0))`` (nc, nb, q) of the
    model spectra ``S`` (nc, nb) [(m/s²)²/Hz] at ``state`` by central differences of
    :data:`LOG_STEP`, at the state's road level; the configuration paths in one batch."""
    h = LOG_STEP
    S = ctx.evaluate(state)
    A = ctx.additive(state)
    theta = np.array([float(state.config[p]) for p in paths])
    X = np.repeat(theta[None, :], 2 * len(paths), axis=0)
    for i in range(len(paths)):
        X[2 * i, i] *= np.exp(h)
        X[2 * i + 1, i] *= np.exp(-h)
    Sp = state.gd_n0 * ctx.smooth(ctx.unit_batch(state, {p: X[:, i] for i, p in enumerate(paths)})) + A
    lnS = np.log(np.maximum(Sp, 1e-300))
    cols = [(lnS[2 * i] - lnS[2 * i + 1]) / (2 * h) for i in range(len(paths))]
    nuis = _nuisances(ctx, state)
    for _, perturb in nuis:
        cols.append((np.log(np.maximum(ctx.evaluate(perturb(h)), 1e-300))
                     - np.log(np.maximum(ctx.evaluate(perturb(-h)), 1e-300))) / (2 * h))
    cols.append(state.gd_n0 * ctx.broadband_unit(state) / S)
    J = np.stack(cols, axis=-1)
    return np.where(np.isfinite(J), J, 0.0), S, list(paths) + [n for n, _ in nuis]


#: The road level's column name (:func:`_jacobian`'s last column).
LEVEL_LABEL = "road level G_d(n0)"


def single_block(ctx: Context, J, S) -> list:
    """The :func:`deviance_scale` blocks of one run: its Jacobian's columns are the global ones."""
    return [(ctx, J, S, list(range(J.shape[-1])))]


def _parabola_vertex(x, y, i) -> float:
    """Vertex of the parabola through points ``i − 1, i, i + 1`` of (x, y), within their span
    (``x[i]`` where they do not curve upward)."""
    x0, x1, x2 = x[i - 1: i + 2]
    y0, y1, y2 = y[i - 1: i + 2]
    curv = ((y2 - y1) / (x2 - x1) - (y0 - y1) / (x0 - x1)) / (x2 - x0)
    if not (np.isfinite(curv) and curv > 0):
        return float(x1)
    num = (x1 - x0) ** 2 * (y1 - y2) - (x1 - x2) ** 2 * (y1 - y0)
    den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)
    return float(np.clip(x1 - 0.5 * num / den, x0, x2))


def refit_calibration(ctx: Context, state: ModelState, evidence: dict, paths) -> tuple:
    """The calibrated parameter of a finding re-fitted in the final model, with its 95 % interval.

    The parameter ``θ = evidence["parameter"]`` is profiled in ``state`` (the diagnosis's
    final model, every accepted extension in it) with the diagnosis's own misfit χ²(θ) (the
    chi-square of the log Welch spectra that the calibration minimised, :meth:`Context.chi2`),
    the road level re-fitted at each θ and the other extensions held at their fitted values,
    in one batch on a grid in ln θ: :data:`~freqscoot.identification.intervals.PROFILE_OFFSETS`
    sandwich standard errors either side of the value accepted, and
    :data:`_PROFILE_SPAN_POINTS` across the plausible range (its ends included).

    Estimate: from the value accepted downhill on the grid, then the parabola through the
    lowest point and its neighbours (kept if it is lower). The state takes it where that
    minimum is inside the plausible range and the interval does not cover the range;
    otherwise (a flat profile, or one falling to a range end: other calibrations trade
    against this one) the value accepted is kept and the note says so.

    Interval: the hull of ``{θ : χ²(θ) − χ²_min ≤ λ·χ²₁,₀.₉₅}`` (ends interpolated in
    √Δχ², :func:`~freqscoot.identification.intervals.profile_hull`), ``χ²_min`` the lowest
    point of the profile, ``λ = σ²_sandwich/σ²_cond``: ``σ_sandwich`` the standard error of
    ln θ from the sandwich (Godambe) covariance of the composite Whittle likelihood
    (:func:`freqscoot.identification.intervals.uncertainty`: channels driven by one road,
    residuals correlated along frequency, misfit widening it) with every other fitted
    parameter of the final model a nuisance (``paths[1:]``, the other calibrated
    configuration paths; :func:`_nuisances`; the road level); ``σ_cond`` the standard error
    the profiled χ² itself implies (only θ and the level free; a χ² of logs has the
    curvature of the Whittle deviance times ``ν·ψ'(ν/2)/2``). Where the profile is quadratic
    the interval is ``θ̂ ± 1.96 σ_sandwich`` in ln θ, else it follows the profile's
    asymmetry. A re-fitted estimate lies inside by construction where its local minimum is
    the profile's lowest point (Δχ² = 0); else, and for a value kept, the note says if it
    lies outside.

    Unidentifiable (no interval, ``identifiable`` False, the reason in ``interval_note``) as
    in the identification: no information, confounded (|correlation| ≥ 0.99 with a
    nuisance), or an interval covering the whole plausible range.

    Parameters
    ----------
    ctx : Context
    state : ModelState
        The final model.
    evidence : dict
        The finding's evidence (``parameter``, ``plausible_range``).
    paths : sequence of str
        The calibrated configuration paths of the final model, this finding's first.

    Returns
    -------
    (ModelState, float, dict)
        The state with the re-fitted value (road level re-fitted), the value, and the
        evidence entries ``interval_95`` (or None), ``identifiable``, ``interval_method``,
        ``interval_note``, ``interval_scale`` (λ), ``interval_nuisance`` (labels), and, where the
        profile was traced, ``interval_covers_range``.
    """
    path = evidence["parameter"]
    lo, hi = np.log(evidence["plausible_range"])
    x0 = float(np.log(float(state.config[path])))
    J, S, labels = _jacobian(ctx, state, paths)
    x_hat, entries = _profile_refit(single_block(ctx, J, S), labels + [LEVEL_LABEL], x0, lo, hi,
                                    path_profile(ctx, state, path), np.exp)
    new = state if x_hat == x0 else ctx.fit_level(
        state.with_(config=state.config.replace(**{path: float(np.exp(x_hat))})))
    return new, float(np.exp(x_hat)), entries


def deviance_scale(blocks, labels, level_pivot: bool = False) -> tuple:
    """``(σ, λ, reason)`` of the parameter profiled by :func:`_profile_refit`, from the Jacobians of
    one or more independent records (rides diagnosed jointly) that share it.

    ``blocks`` ``[(ctx, J, S, cols)]``: per record its :class:`~freqscoot.diagnosis.road_level.Context`,
    ``J, S`` as :func:`_jacobian` returns them (the profiled parameter's column first, the
    record's road level last) and ``cols``, the global column of each of ``J``'s columns
    (``cols[0]`` = 0, the profiled parameter; a record's level its own column; a shared
    nuisance one column for all). ``labels`` the global columns' names. The information and
    the score variance of the records add (:func:`~freqscoot.identification.intervals.sandwich`
    per record); ``σ`` is the profiled parameter's sandwich standard error with every other
    column a nuisance, ``σ_cond`` the one the summed χ² implies with only it and the levels free
    (a χ² of logs has the Whittle curvature times ``ν·ψ'(ν/2)/2``, per record), ``λ = σ²/σ_cond²``.
    ``reason`` is "" where the parameter is identified, else why not (no information, or
    confounded with a nuisance: :func:`~freqscoot.identification.intervals.column_errors`), and
    then ``σ, λ`` are None. ``level_pivot``: the parameter's correlation with the road levels
    depends on where the level is read (the road exponent w: a level held at another spatial
    frequency is another pivot, ``ℓ' = ℓ − c·w``, and c = cov(w, ℓ)/var(w) makes the two uncorrelated
    while w's own variance, λ and the profile stay as they are), so it is not judged confounded
    with them; with the other nuisances it is."""
    from ...identification import WelchData
    from ...identification.fit import information
    from ...identification.intervals import column_errors, sandwich

    n = len(labels)
    I, V, M = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    levels = []
    for ctx, J, S, cols in blocks:
        data = WelchData(ctx.channels, ctx.f, ctx.spectra.psd, ctx.spectra.dof, ctx.weight)
        H, Vr = sandwich(data, J, S)
        I[np.ix_(cols, cols)] += H
        V[np.ix_(cols, cols)] += Vr
        cond = [cols[0], cols[-1]]
        M[np.ix_(cond, cond)] += information(data, J[..., [0, -1]]) / (0.5 * ctx.spectra.dof * ctx.var)
        levels.append(cols[-1])
    tested = np.ones(n, bool)
    tested[levels] = False
    sd, _, _, _, reasons = column_errors(I, V, labels, tested, partners=tested if level_pivot else None)
    if reasons[0]:
        return None, None, reasons[0]
    cond = [0] + levels
    var_cond = float(np.linalg.pinv(M[np.ix_(cond, cond)], hermitian=True)[0, 0])
    sigma = float(sd[0])
    return sigma, sigma ** 2 / var_cond, ""


def path_profile(ctx: Context, state: ModelState, path: str):
    """``chi_at(x)``: the misfit χ² of ``state`` with the configuration ``path`` at ``exp(x)`` (an
    array of ln θ), the road level re-fitted at each, in one batch."""
    def chi_at(x):
        return ctx.chi2_level_batch(state, ctx.unit_batch(state, {path: np.exp(x)}))[1]
    return chi_at


def _profile_refit(blocks, labels, x0: float, lo: float, hi: float, chi_at, to_value,
                   level_pivot: bool = False) -> tuple:
    """The profile re-fit and interval of :func:`refit_calibration`, in the profiled coordinate
    ``x`` (ln θ for a configuration path; the road exponent w itself, :func:`refit_waviness`).

    ``blocks, labels`` as :func:`deviance_scale` takes them (one block for a single run: ``J, S,
    labels`` of :func:`_jacobian` with the profiled parameter's column first and the road level
    appended to the labels); ``x0`` the value accepted, ``[lo, hi]`` the plausible range in
    ``x``; ``chi_at(x)`` the misfit χ² (road level re-fitted, summed over the records) at an
    array of ``x`` in one batch; ``to_value(x)`` the parameter's value [its unit] at ``x``.
    ``level_pivot`` as :func:`deviance_scale`. Returns ``(x_hat, entries)``, the evidence entries of
    :func:`refit_calibration` with values in the parameter's unit."""
    from ...identification.intervals import CHI2_95, PROFILE_OFFSETS, profile_hull

    entries = {"interval_method": INTERVAL_METHOD, "interval_nuisance": list(labels[1:])}
    sigma, lam, reason = deviance_scale(blocks, labels, level_pivot)
    if reason:
        return x0, {**entries, "interval_95": None, "identifiable": False, "interval_scale": None,
                    "interval_note": reason}
    offs = np.array(PROFILE_OFFSETS) * sigma
    # σ-spaced near the value (the ends of a resolved interval), and across the range (the
    # profile of a poorly resolved one, whose σ-grid collapses onto the range's ends).
    grid = np.unique(np.clip(np.concatenate([np.linspace(lo, hi, _PROFILE_SPAN_POINTS), x0 - offs, [x0], x0 + offs]),
                             lo, hi))
    chi = chi_at(grid)
    chi = np.where(np.isfinite(chi), chi, np.inf)
    # The re-fit starts from the value accepted and goes downhill (a local re-fit, as an
    # optimiser started there): the profile across the range of a poorly resolved parameter
    # can have a lower minimum far away, which is not this finding's value.
    i = int(np.searchsorted(grid, x0))
    while True:
        j = min((k for k in (i - 1, i + 1) if 0 <= k < grid.size), key=lambda k: chi[k])
        if not chi[j] < chi[i]:
            break
        i = j
    interior = 0 < i < grid.size - 1
    if interior:
        xv = _parabola_vertex(grid, chi, i)
        if xv != grid[i]:
            cv = chi_at(np.array([xv]))
            k = int(np.searchsorted(grid, xv))
            if cv[0] < chi[i]:
                grid, chi = np.insert(grid, k, xv), np.insert(chi, k, cv[0])
                i = k
    iv = profile_hull(grid, -0.5 * chi, -0.5 * float(np.min(chi)), lam * CHI2_95)
    entries["interval_scale"] = float(lam)
    note = []
    # The value moves to the profile's minimum only where that is inside the plausible range
    # and the data resolve it: on a flat or range-bound profile (other calibrations trading
    # against this one) the minimum is a ridge's end, not an estimate; the accepted value stays.
    x_hat = float(grid[i]) if interior and not iv.covers_box else x0
    # Where the misfit falls on toward an end of the range, the value kept is no best fit: the
    # statement says so (a rear-tire damping "491.3 fits the data" whose misfit fell on to 1000).
    entries["misfit_toward_end"] = (None if interior else
                                    ["lower" if i == 0 else "upper", float(to_value(grid[0 if i == 0 else -1]))])
    entries["interval_covers_range"] = bool(iv.covers_box)
    if iv.covers_box:
        note.append("its 95 % profile interval covers the plausible range "
                    "(the curvature is below what the data resolve)")
        return x_hat, {**entries, "interval_95": None, "identifiable": False, "interval_note": "; ".join(note)}
    if iv.at_lower_bound or iv.at_upper_bound:
        note.append(f"the interval reaches the plausible range's {'lower' if iv.at_lower_bound else 'upper'} end")
    if not iv.lo <= x_hat <= iv.hi:
        note.append("the value lies outside the final model's interval (its profile is lower elsewhere in the "
                    "plausible range)")
    return x_hat, {**entries, "interval_95": [float(to_value(iv.lo)), float(to_value(iv.hi))],
                   "identifiable": True, "interval_note": "; ".join(note)}


def refit_calibrations(ctx: Context, state: ModelState, findings, extensions, intervals: bool = True) -> ModelState:
    """Every calibration finding's parameter re-fitted in the final model (:func:`refit_calibration`),
    in acceptance order, each on the state the previous re-fit left; the findings' and
    extensions' values and statements follow, and with ``intervals`` the interval entries are
    added to the evidence. Returns the final state."""
    cal = [(f, e) for f, e in zip(findings, extensions) if f["cause"] in CALIBRATION_CAUSES]
    paths = [f["evidence"]["parameter"] for f, _ in cal]
    for k, (f, e) in enumerate(cal):
        ev = f["evidence"]
        path = ev["parameter"]
        state, val, entries = refit_calibration(ctx, state, ev, [path] + paths[:k] + paths[k + 1:])
        v0 = e["parameters"]["model_value"]
        ev["estimate_at_acceptance"] = e["parameters"][path]
        e["parameters"] = {**e["parameters"], path: val}
        ev.update(_estimate_entries(f["cause"], path, ev["mode"], ev["energy_share"], v0, val,
                                    identifiable=not intervals or entries["identifiable"],
                                    toward=entries.get("misfit_toward_end")))
        if intervals:
            ev.update(entries)
    return state


def holds_model_value(evidence: dict, model_value: float) -> bool:
    """Whether a calibration finding's 95 % interval in the final model (:func:`refit_calibration`)
    holds the model's own value ``model_value``: its interval does, or its profile interval covers
    the whole plausible range. The data then do not tell the parameter from the model's: no
    calibration difference is shown, whatever the information criterion said at acceptance (it
    counts the chi-square in Welch-independent bins; the interval is widened for residuals
    correlated along frequency and across channels, as a misfitting model's are)."""
    iv = evidence.get("interval_95")
    check = evidence.get("waviness_check")      # a break whose exponent was fitted too: both must hold
    return ((bool(evidence.get("interval_covers_range")) or (iv is not None and iv[0] <= model_value <= iv[1]))
            and (check is None or holds_model_value(check, check["model_value"])))


def profiled_value(finding: dict, extension: dict):
    """``(name, model value, value in the final model)`` of a finding whose parameter has a profile
    interval in the final model: a calibration's configuration path (:func:`refit_calibration`), or
    the road exponent ``road_waviness`` [-] or a long-wave break's ``longwave_slope`` Δw_L [-]
    (:func:`~.road.refit_waviness`); None for any other."""
    ev = finding["evidence"]
    if finding["cause"] in CALIBRATION_CAUSES:
        return ev["parameter"], extension["parameters"]["model_value"], extension["parameters"][ev["parameter"]]
    if finding["cause"] == "road_waviness" and "road_parameter" in ev:
        name = ev["road_parameter"]
        return ("road_waviness" if name == "waviness" else name), ev["road_parameter_model_value"], \
            extension["parameters"][name]
    return None


def consistent_record(finding: dict, extension: dict) -> dict:
    """A calibration finding set apart as consistent with the model (:func:`holds_model_value`), as
    the diagnosis reports it (``consistent_with_model``): cause, parameter, model value, best value
    (the one the final model keeps), interval (None where it covers the plausible range) with its
    deviance scale λ and note, the mode and a statement."""
    ev = finding["evidence"]
    path, v0, val = profiled_value(finding, extension)
    iv = ev.get("interval_95")
    held = (f"95 % interval {iv[0]:.4g}-{iv[1]:.4g}" if iv is not None
            else "95 % profile interval covering its plausible range")
    toward = ev.get("misfit_toward_end")
    best = (f"{val:.4g} is kept (the final model keeps the value accepted; its misfit falls on toward the plausible "
            f"range's {toward[0]} end, {toward[1]:.4g})" if toward else f"{val:.4g} fits best (the final model keeps it)")
    mode = (f"{ev['mode'].replace('_', ' ')} mode" if ev.get("mode") else
            "the road's long-wave break" if path == "longwave_slope" else
            "the road's PSD exponent" if finding["cause"] == "road_waviness" else "its mode")
    return {"cause": finding["cause"], "parameter": path, "model_value": v0, "best_value": val, "interval_95": iv,
            "mode": ev.get("mode"), "channels": list(finding["channels"]),
            "delta_chi2_at_acceptance": ev.get("delta_chi2"), "interval_scale": ev.get("interval_scale"),
            "interval_note": ev.get("interval_note"),
            "statement": (f"{path} ({mode}): {best}, but its {held} "
                          f"holds the model's {v0:.4g}: the data do not show a difference, so it is not a finding")}
