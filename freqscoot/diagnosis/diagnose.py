"""Diagnosis pipeline: compare, try every cause, accept extensions on evidence, measure the gain.

Procedure
---------
1. The model at the run's operating point, road level ``G_d(n0)`` fitted
   (:mod:`.spectra`, :mod:`.road_level`).
2. Every cause not yet accepted fits its extension to the current model
   (:mod:`.causes`).
3. Each candidate is scored by the drop in misfit it buys, in independent-bin chi-square
   units, less the Bayesian information criterion's price ``k·ln(n_eff)`` of its k
   parameters (``n_eff`` = independent bins). The best candidate with a positive score
   is then refitted on the first half of the record and must also lower the misfit on
   the second half (split-half check); else the next best is tried.
4. The accepted extension becomes part of the model; an earlier one it made unnecessary is
   dropped (:func:`_drop_superseded`), an accepted sensor floor is re-fitted to it
   (:func:`_refit_floors`); repeat from 2 until nothing passes.

Estimation noise alone lowers the chi-square of a k-parameter fit by about k, far less
than ``k·ln(n_eff)`` (≈ 7k for 4 channels × 200 bins), so runs the model explains get
no finding, and no threshold depends on the run.

Stages and their modules: spectra (:mod:`.spectra`) → road level (:mod:`.road_level`) →
candidate causes (:mod:`.causes`) → acceptance (:mod:`.acceptance`) → gain (:mod:`.gain`) →
report (:mod:`.report`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ..errors import FreqscootError, check_range
from ..measured.notes import as_records, note
from .acceptance import OTHER_SPLITS, Record, best_candidate, halves, split_robustness
from .causes import CAUSES, DESCRIPTIONS
from .causes.calibration import (CALIBRATION_CAUSES, GNSS_SPEED_TOLERANCE, SPEED_TOLERANCE_MAX,
                                 refit_calibrations, speed_tolerance_of)
from .causes.road import refit_waviness
from .expected import ModelState
from .gain import affected_band_gain_db, finding_band_gain, full_band_independent_bins
from .significance import NARROW_CAUSES, estimator_floor_db
from .road_level import Context, operating_config, road_summary, speed_ratios
from .spectra import BAND_HZ, RESOLUTION_HZ, measured_spectra


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Result of :func:`diagnose`; :meth:`to_dict` is the JSON document."""

    context: Context
    state_before: ModelState
    state_after: ModelState
    error_before: dict
    error_after: dict
    findings: list
    extensions: list
    steps: list = field(default_factory=list)   #: [(Candidate, error dict after)] in acceptance order
    data_notes: tuple = ()                        #: what reading and checking the run did (offsets removed, …)
    speed_distribution: dict | None = None        #: of a speed trace: mean, p10, p90 [km/h], share excluded [-]
    consistent: list = field(default_factory=list)  #: calibrations set apart: their interval holds the model's value

    @property
    def causes(self) -> list:
        return [f["cause"] for f in self.findings]

    def spectra_csv(self) -> str:
        """The spectra behind the figures, as CSV text: ``frequency_hz`` [Hz], then per channel the
        measured Welch PSD, its 95 % chi-square interval (ν = ``welch_dof``), and the model before and
        after the extensions, all [(m/s²)²/Hz] as the estimator sees them (the model convolved with
        the Welch kernel)."""
        from scipy.stats import chi2

        ctx = self.context
        nu = float(ctx.spectra.dof)
        lo, hi = nu / chi2.ppf(0.975, nu), nu / chi2.ppf(0.025, nu)
        before, after = ctx.evaluate(self.state_before), ctx.evaluate(self.state_after)
        cols, names = [ctx.f], ["frequency_hz"]
        for i, c in enumerate(ctx.channels):
            S = np.asarray(ctx.spectra.psd[i], dtype=float)
            cols += [S, S * lo, S * hi, before[i], after[i]]
            names += [f"{c}_measured_m2_s4_per_hz", f"{c}_measured_lo95", f"{c}_measured_hi95",
                      f"{c}_model_before", f"{c}_model_after"]
        rows = np.column_stack(cols)
        return ",".join(names) + "\n" + "\n".join(",".join(f"{x:.6g}" for x in r) for r in rows) + "\n"

    def to_dict(self) -> dict:
        before = float(np.mean(list(self.error_before.values())))
        after = float(np.mean(list(self.error_after.values())))
        return _jsonable({
            "road": road_summary(self.state_after, (self.context.f[0], self.context.f[-1])),
            "error_db": {"before": before, "after": after,
                         "per_channel": {c: {"before": self.error_before[c], "after": self.error_after[c]}
                                         for c in self.context.channels}},
            "gain_db": before - after,
            "estimator_floor_db": estimator_floor_db(self.context.spectra.dof),
            "independent_bins": full_band_independent_bins(self.context),
            "welch_dof": self.context.spectra.dof,
            "findings": self.findings,
            "extensions": self.extensions,
            "consistent_with_model": self.consistent,
            "band_hz": list(self.context.spectra.band),
            "config": str(self.state_before.config.source),
            "data_notes": list(self.data_notes),
            "data_note_kinds": as_records(self.data_notes),
            "operating_point": {"speed_kmh": float(self.state_before.config["speed_kmh"]),
                                "tire_pressure_bar": float(self.state_before.config["tire_pressure_bar"]),
                                "rider_mass_kg": float(self.state_before.config["rider_mass_kg"]),
                                "speed_tolerance": speed_tolerance_of(self.context.record),
                                **({"speed_distribution": self.speed_distribution} if self.speed_distribution
                                   else {})},
        })


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def diagnose(run, config=None, *, band=BAND_HZ, resolution_hz=RESOLUTION_HZ, causes=None,
             max_rounds: int = 8, holdout: bool = True, axes: dict | None = None,
             intervals: bool = True, broad_first: bool = False, wheel_tolerance: float | None = None,
             speed_tolerance: float | None = None) -> Diagnosis:
    """Diagnose what the model gets wrong on a measured run (module docstring).

    Parameters
    ----------
    run : MeasuredRun
        Channels in m/s², operating point from the sidecar.
    config : str, Path or Config, optional
        Model case (default: the paper case nearest in tire pressure); speed, pressure
        and rider mass are taken from the run.
    band : (float, float)
        Trusted band [Hz] of the fits and of the error figure.
    resolution_hz : float
        Welch bin spacing [Hz].
    causes : sequence of str, optional
        Causes to try (default all of :data:`~freqscoot.diagnosis.causes.CAUSES`).
    max_rounds : int
        Most extensions accepted.
    holdout : bool
        Require the split-half check as well as the information criterion.
    axes : dict, optional
        The run's other axes {name: (n,)} (``<location>_x/_y/_z`` [m/s²], ``<location>_gyro_*``
        [rad/s]) for the ``orientation_leak`` detector; default ``run.axes`` if the run has them.
    broad_first : bool
        Accept road and calibration extensions before narrow ones (see the loop).
    intervals : bool
        Report the 95 % intervals of calibration findings in the final model
        (:func:`~freqscoot.diagnosis.causes.calibration.refit_calibration`; the re-fit of
        their values in the final model, which centres them, is done either way).
    wheel_tolerance : float, optional
        Relative uncertainty [-] of the true wheel rotation frequency about the logged
        v/(πD) that the line test (``periodic_excitation``) searches; default
        :data:`~freqscoot.diagnosis.causes.lines.WHEEL_UNCERTAINTY` (0.06: speed and
        rolling radius known). Give more (at most 0.3) when the wheel's size is not known:
        the test then spends its false-alarm rate over the wider windows.
    speed_tolerance : float, optional
        Relative error [-] the logged speed may have: the speed scan (``speed_mismatch``) covers
        true/logged ratios of 1 ± this. Default 0.25, a speedometer set for the wrong wheel size
        (:data:`~freqscoot.diagnosis.causes.calibration.SPEED_RANGE`). A GNSS speed is good to
        about ±3 %: below :data:`~freqscoot.diagnosis.causes.calibration.SPEED_TOLERANCE` (5 %),
        the smallest speed error named, no speed error is sought and the wheelbase ripple's
        misfit is left to the frame's calibration (``frame_mismatch``: wheelbase). A run whose
        speed trace is a GPX track (``run.speed_profile.gnss``) defaults to
        :data:`~freqscoot.diagnosis.causes.calibration.GNSS_SPEED_TOLERANCE`, with a data note.
    """
    names = list(CAUSES) if causes is None else list(causes)
    if wheel_tolerance is not None:
        wheel_tolerance = check_range("wheel_tolerance", wheel_tolerance, 0.01, 0.3)
    if speed_tolerance is not None:
        speed_tolerance = check_range("speed_tolerance", speed_tolerance, 0.0, SPEED_TOLERANCE_MAX)
    for c in names:
        if c not in CAUSES:
            raise FreqscootError("causes", c, f"must be among {', '.join(CAUSES)}")
    cfg = operating_config(config, run)
    axes = dict(getattr(run, "axes", None) or {}) if axes is None else dict(axes)
    notes = tuple(getattr(run, "notes", ()))
    if speed_tolerance is None and getattr(getattr(run, "speed_profile", None), "gnss", False):
        # A GPX track's speed is satellite navigation's: no wheel-size error to look for.
        speed_tolerance = GNSS_SPEED_TOLERANCE
        notes += (note("speed", f"the speed trace is a GNSS track ({run.speed_profile.source}): known to "
                       f"±{100 * GNSS_SPEED_TOLERANCE:g} %, so no speedometer error is sought (--speed-tolerance "
                       "0.25 seeks one)", speed_tolerance=GNSS_SPEED_TOLERANCE),)
    source = run
    rec = Record(run.channels, float(run.sample_rate_hz), axes, tuple(getattr(run, "segment_ranges", ())),
                 getattr(run, "speed_samples_m_s", None), wheel_tolerance, speed_tolerance)
    cache: dict = {}
    ctx = Context(measured_spectra(rec.channels, rec.sample_rate_hz, band=band, resolution_hz=resolution_hz,
                                   segments=rec.segment_ranges), cache, rec, speed_ratios(source))
    split = halves(rec, band, resolution_hz, cache, speed_ratios(source)) if holdout else None
    others = None                   # the other splits' halves, made at the first acceptance (split_robustness)
    state0 = ctx.initial_state(cfg)
    state = state0
    err0 = ctx.error_db(state0)
    err = err0
    findings, extensions, steps = [], [], []
    befores: dict = {}                  # id(candidate) -> the state it was accepted on
    remaining = list(names)
    # Broad causes (road, calibration) first, until none passes; then every cause. A narrow
    # finding is then judged against the model as well calibrated as the data allow, not
    # against calibration differences it could soak up (a real scooter differs from the model
    # everywhere a little).
    broad_phase = broad_first
    for _ in range(max_rounds):
        pool = [c for c in remaining if c not in NARROW_CAUSES] if broad_phase else remaining
        accepted = best_candidate(ctx, state, pool, split)
        if accepted is None and broad_phase:
            broad_phase = False
            accepted = best_candidate(ctx, state, remaining, split)
        if accepted is None:
            break
        score, d, cand, ho = accepted
        if others is None:
            others = {fr: halves(rec, band, resolution_hz, cache, speed_ratios(source), fr)
                      for fr in OTHER_SPLITS} if holdout else {}
        new_err = ctx.error_db(cand.state)
        gains = {c: err[c] - new_err[c] for c in ctx.channels}
        local = affected_band_gain_db(ctx, state, cand.state, cand.channels)
        fb = finding_band_gain(ctx, state, cand.state, cand.channels)
        ev = dict(cand.evidence)
        ev.update({"delta_chi2": d, "bic_gain": score, "n_params": cand.n_params,
                   "holdout_delta_chi2": ho, **split_robustness(cand, others, state),
                   "gain_db_per_channel": gains, "gain_db_affected_band": local,
                   "gain_db_finding_band": fb["gain_db"], "finding_band_fraction": fb["fraction"],
                   "finding_band_error_before_db": fb["error_before_db"],
                   "finding_band_error_after_db": fb["error_after_db"],
                   "finding_band_threshold_db": fb["threshold_db"], "road_level_shift_db": fb["road_level_shift_db"],
                   "finding_band_independent_bins": fb["independent_bins"],
                   "estimator_floor_db": fb["estimator_floor_db"], "floor_upper_db": fb["floor_upper_db"],
                   "gain_criterion_met": fb["criterion_met"]})
        findings.append({"cause": cand.cause, "channels": list(cand.channels), "frequency_hz": cand.frequency_hz,
                         "evidence": ev, "description": DESCRIPTIONS[cand.cause]})
        extensions.append({"name": cand.extension, "cause": cand.cause, "parameters": cand.parameters,
                           "gain_db": float(np.mean([gains[c] for c in cand.channels]))})
        steps.append((cand, new_err))
        befores[id(cand)] = state
        state, err = cand.state, new_err
        remaining.remove(cand.cause)
        state, err = _drop_superseded(ctx, state, err, findings, extensions, steps, remaining, befores)
        if cand.cause != "sensor_noise":      # a floor just accepted is fitted to this very model
            state, err = _refit_floors(ctx, state, err, findings, extensions, steps, remaining)
    state, err = _backfit(ctx, state, findings, extensions, steps, befores)
    # The calibrations re-fitted in the final model, with their intervals (accepted earlier,
    # a value may have moved as later extensions came in).
    refitted = refit_calibrations(ctx, state, findings, extensions, intervals)
    if intervals:
        refitted = refit_waviness(ctx, refitted, findings, extensions)
    consistent = set_apart_consistent(findings, extensions, steps) if intervals else []
    if refitted is not state:
        state, err = refitted, ctx.error_db(refitted)
    _refresh_calibration_modes(ctx.base_config, state, findings, ctx.spectra.band)
    _final_model_gains(ctx, state, findings, [(c, befores[id(c)]) for c, _ in steps])
    return Diagnosis(ctx, state0, state, err0, err, findings, extensions, steps, notes,
                     getattr(source, "speed_distribution", None), consistent)


def set_apart_consistent(findings, extensions, *parallel) -> list:
    """Calibration findings, and the road exponent's (:func:`~freqscoot.diagnosis.causes.road.refit_waviness`),
    whose 95 % interval in the final model holds the model's own value
    (:func:`~freqscoot.diagnosis.causes.calibration.holds_model_value`) set apart: taken out of
    ``findings``, ``extensions`` and the ``parallel`` lists (the steps; in place) and returned as the records of
    :func:`~freqscoot.diagnosis.causes.calibration.consistent_record`, in acceptance order. The
    final model keeps them at their fitted values: it is the best fit the accepted extensions give,
    and the road level is estimated on it; what the data do not show is a difference of that
    parameter from the model's, so it is not named.

    The acceptance's information criterion counts the chi-square drop in Welch-independent
    bins; a model that misses the data leaves residuals correlated over many bins and channels,
    which the intervals' sandwich widening accounts for and the criterion does not. Named
    anyway, such a finding read "the model's X is 57 % low ... (95 % interval ...), which holds
    the model's value": 249 of the 1001 calibration findings of the 608 public phone sessions
    (docs/real-rides.md). Taken out of the model instead (tried first), calibrations of one mode
    that trade against each other went together although jointly needed: the second scooter's
    error after rose from 3.8 to 5.7 dB and its road classes moved (docs/diagnosis.md).
    """
    from .causes.calibration import consistent_record, holds_model_value, profiled_value

    out = [i for i, (f, e) in enumerate(zip(findings, extensions))
           if (pv := profiled_value(f, e)) is not None and holds_model_value(f["evidence"], pv[1])]
    records = [consistent_record(findings[i], extensions[i]) for i in out]
    for i in reversed(out):
        for lst in (findings, extensions, *parallel):
            lst.pop(i)
    return records


#: The causes backfitted (:func:`_backfit`): the road's shape. The calibrations are re-fitted in
#: the final model anyway (:func:`~freqscoot.diagnosis.causes.calibration.refit_calibrations`).
BACKFIT_CAUSES = ("road_cutoff", "road_waviness", "tire_enveloping")


def _backfit(ctx: Context, state: ModelState, findings, extensions, steps, befores):
    """One backfitting pass over the accepted road-shape extensions (:data:`BACKFIT_CAUSES`): each,
    in acceptance order, fitted again on the final model without it (:func:`_without_step`), all the
    other extensions in place; the refit is kept where it is the same extension and lowers the
    misfit by more than float rounding.

    Why: greedy acceptance fits an early extension without the later ones. A road cut-off accepted
    while a tire's damping still had the model's wrong value stands in for part of it: on two
    own-model rides with the front-tire damping twice the truth (``one_scooter_rides`` seeds 41-50,
    15 and 23 km/h, the data's road beyond the band), the cut-off took a Δw = 2 roll-off at 117 Hz
    and the damping fitted on it ended at ×1.19 the truth (median of 20), its final-model
    interval holding the truth in 1 of 20; with this pass ×1.14, 4 of 20, and on the test bench
    the cut-off is reported at the data's in 9 of 10 runs instead of 7 (tests/test_diagnosis_road_cutoff.py).
    Backfitting every broad extension (the calibrations too) until no refit moves gave ×1.11 and
    5 of 20 at +37 % diagnosis time (the road shape alone: +3 %), measured 2026-12-25; the joint
    diagnosis has the same pass over its shared extensions (:func:`~freqscoot.diagnosis.joint._backfit`).

    A finding's acceptance numbers stay those of its step; its extension's parameters, frequency,
    channels and its detector's evidence are the refit's, and ``evidence.backfitted`` says whether
    it moved."""
    from .acceptance import HOLDOUT_ROUNDING

    for f in findings:
        f["evidence"]["backfitted"] = False
    for i, (cand, _) in enumerate(steps):
        if cand.cause not in BACKFIT_CAUSES:
            continue
        chi_now = ctx.chi2(state)
        wo = ctx.fit_level(_without_step(state, befores[id(cand)], cand.state))
        new = (cand.refit or CAUSES[cand.cause])(ctx, wo)
        if new is None or new.extension != cand.extension or not chi_now - ctx.chi2(new.state) > \
                HOLDOUT_ROUNDING * abs(chi_now):
            continue
        befores[id(new)] = wo
        steps[i] = (new, steps[i][1])
        state = new.state
        findings[i]["evidence"].update({**new.evidence, "backfitted": True})
        findings[i].update({"channels": list(new.channels), "frequency_hz": new.frequency_hz})
        extensions[i]["parameters"] = new.parameters
    return state, ctx.error_db(state)


def _drop_superseded(ctx: Context, state: ModelState, err: dict, findings, extensions, steps, remaining, befores):
    """Backward step of the stepwise fit: an earlier extension that later ones made
    unnecessary — taking it out of the current model (:func:`_without_step`) costs less than
    the information criterion's price of its parameters, ``k·ln n_eff``, the price it paid
    to get in — is dropped, and its cause may be tried again.

    Greedy acceptance takes the largest drop first: a parameter family with several
    members (the frame's mass, inertia, CoG, wheelbase) can soak up part of a difference
    that one parameter of another cause explains fully once it is in, and a narrow
    extension accepted early (an added mode on a misfit near a wheel-hop peak) can become
    superfluous once the calibrations it stood in for are in.
    """
    penalty = np.log(ctx.n_eff)
    dropped = True
    while dropped:
        dropped = False
        chi_now = ctx.chi2(state)
        for i, f in enumerate(findings[:-1]):
            cand = steps[i][0]
            st = ctx.fit_level(_without_step(state, befores[id(cand)], cand.state))
            if ctx.chi2(st) - chi_now < cand.n_params * penalty:
                for lst in (findings, extensions, steps):
                    lst.pop(i)
                remaining.append(f["cause"])
                state, err, dropped = st, ctx.error_db(st), True
                break
    return state, err


def _refit_floors(ctx: Context, state: ModelState, err: dict, findings, extensions, steps, remaining):
    """An accepted sensor floor re-fitted to the model as it now stands: each of its channels'
    level again (:func:`~freqscoot.diagnosis.causes.sensor.fit_sensor_noise` on those channels,
    the other floors' absence as the reference), each kept only where it still passes the
    cause's own test on its channel; none left, the finding is dropped and the cause may be
    tried again (as :func:`_drop_superseded`).

    A floor is a level the data sit at only where the rest of the model has fallen below it.
    Accepted early, before the road's short-wavelength end or a calibration is in, it stands in
    for the content those add where the model held none (test-bench quiet run: a deck floor
    fitted 2-5× the sensor's density against a road the model cut at 17 Hz); its level is a
    nuisance parameter of the model, re-estimated when the model changes, not a value frozen at
    the round it entered.
    """
    from .causes.sensor import fit_sensor_noise

    i = next((k for k, f in enumerate(findings) if f["cause"] == "sensor_noise"), None)
    if i is None:
        return state, err
    cand = fit_sensor_noise(ctx, state.with_(noise={}), channels=tuple(findings[i]["channels"]))
    if cand is None:
        for lst in (findings, extensions, steps):
            lst.pop(i)
        remaining.append("sensor_noise")
        state = ctx.fit_level(state.with_(noise={}))
        return state, ctx.error_db(state)
    findings[i]["channels"] = list(cand.channels)
    findings[i]["evidence"].update(cand.evidence)
    extensions[i]["parameters"] = cand.parameters
    return cand.state, ctx.error_db(cand.state)


#: The road-shape fields of :class:`ModelState`: its scalars but the road level ``log_gd``.
_ROAD_SHAPE_FIELDS = tuple(f.name for f in fields(ModelState)
                           if f.name not in ("config", "log_gd", "modes", "lines", "noise", "low"))


def _without_step(final: ModelState, before: ModelState, after: ModelState) -> ModelState:
    """``final`` with what one accepted step changed (``before`` → ``after``) put back:
    the configuration paths it moved, the road shape, and the modes, lines, floors or
    low-frequency terms it added (the road level is re-fitted by the caller)."""
    fb, fa = before.config.flat(), after.config.flat()
    moved = {}
    for k in fa:
        if fa[k] != fb.get(k):
            try:
                moved[k] = before.config[k]    # also where the config derived or defaulted it (rider size, factors of 1)
            except KeyError:
                pass
    kw = {"config": final.config.replace(**moved)} if moved else {}
    # Every scalar field of the state but the road level is a road-shape parameter a step may set
    # (the cut-off's roll-off Δw was missed when listed by hand).
    for name in _ROAD_SHAPE_FIELDS:
        if getattr(after, name) != getattr(before, name):
            kw[name] = getattr(before, name)
    added = [m for m in after.modes if m not in before.modes]
    if added:
        kw["modes"] = tuple(m for m in final.modes if m not in added)
    if after.lines is not before.lines:
        kw["lines"] = before.lines
    for name in ("noise", "low"):
        b, a, f = getattr(before, name), getattr(after, name), dict(getattr(final, name))
        for c, v in a.items():
            if v is b.get(c):
                continue                  # not this step's
            if c in b:
                f[c] = b[c]
            else:
                f.pop(c, None)
        kw[name] = f
    return final.with_(**kw)


def _final_model_gains(ctx: Context, final: ModelState, findings, steps) -> None:
    """Each finding's gain judged on the final model (``evidence.final_model_*``): the
    finding band and errors of :func:`~freqscoot.diagnosis.gain.finding_band_gain` between
    the final model without that finding's extension and the final model. The step figures
    judge a finding against the model as it stood when it was accepted, whose other
    differences (calibrations accepted later) share the band; these judge what the final
    explanation loses without it."""
    def mean_error(state):
        return float(np.mean(list(ctx.error_db(state).values())))

    after = mean_error(final)
    for f, (cand, before) in zip(findings, steps):
        without = ctx.fit_level(_without_step(final, before, cand.state))
        fb = finding_band_gain(ctx, without, final, cand.channels)
        f["evidence"].update({"final_model_full_band_error_before_db": mean_error(without),
                              "final_model_full_band_error_after_db": after, "final_model_gain_db": fb["gain_db"],
                              "final_model_error_before_db": fb["error_before_db"],
                              "final_model_error_after_db": fb["error_after_db"],
                              "final_model_independent_bins": fb["independent_bins"],
                              "final_model_gain_criterion_met": fb["criterion_met"]})


def _refresh_calibration_modes(base, state: ModelState, findings, band_hz) -> None:
    """A calibration finding's frequency is its mode's in the final calibrated model (earlier
    steps may have been dropped or joined since it was accepted): the mode of the model as
    given (``base``) that the parameter is tied to, followed by shape. Where the analysed band
    ``band_hz`` [Hz] does not hold that mode the finding has no frequency
    (:func:`~freqscoot.diagnosis.causes.calibration.band_frequency`), and its statement says
    where the mode is (``evidence.fitted_mode_hz`` keeps the model's frequency)."""
    from .causes.calibration import attributed_mode, band_frequency, followed_mode

    for f in findings:
        if f["cause"] in CALIBRATION_CAUSES:
            m = followed_mode(attributed_mode(base, f["evidence"]["element"])[1], state.config)
            if m is not None:
                ev = f["evidence"]
                f["frequency_hz"] = band_frequency(m, band_hz)
                ev["fitted_mode_hz"] = m.frequency_hz
                ev["mode_in_band"] = f["frequency_hz"] is not None
                if not ev["mode_in_band"]:
                    ev["statement"] += (f"; that mode is at {m.frequency_hz:.4g} Hz in the calibrated model, outside the "
                                        f"analysed band {band_hz[0]:.4g}-{band_hz[1]:.4g} Hz: the data move the "
                                        "parameter through the modes in the band, so no frequency is given")
