"""Identify model parameters from a measured run: estimates, 95 % intervals, identifiability.

Two entry points:

* :func:`identify` — a :class:`~freqscoot.measured.MeasuredRun` in, the run's Welch
  spectra (Hann, 50 % overlap, the diagnosis's ``measured_spectra``) and resolved-bin
  weights computed here;
* :func:`identify_spectra` — Welch spectra in (frequency, PSD per channel, ν), for the
  diagnosis to call on its own spectra.

Procedure: maximum likelihood (:mod:`.fit`) of the free parameters and the road level
under the Whittle likelihood (:mod:`.likelihood`); Wald intervals and identifiability
from the Fisher information (:mod:`.intervals`). Parameters found unidentifiable are
then held at the model's values and the rest refitted, so that a parameter the data
cannot see does not move the others; this repeats until the set is stable.

Nuisance parameters (``nuisance=``) are fitted and profiled out like the others but are
not results: they are held only where they have no information at all, never for being
confounded (held at the model's value, a confounder would hand its bias to the result).
A parameter asked for that is confounded with a nuisance parameter gets its profile
traced across its box (:func:`.intervals.profile_intervals`). Optionally the intervals
carry a model-discrepancy term (:mod:`.discrepancy`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..config import Config, load_config
from ..errors import FreqscootError
from ..road import class_level, classify
from .fit import Problem, maximise
from .intervals import Z95, beyond_bounds, profile_intervals, uncertainty
from .likelihood import SpectralModel, WelchData, bin_correlation, diagnosis_name, profile_loglik
from .parameters import FreeParameter, as_free

#: Default band [Hz] and Welch resolution [Hz]: the diagnosis's (paper's 1-100 Hz plots).
BAND_HZ = (1.0, 100.0)
RESOLUTION_HZ = 0.5
METHOD = ("Whittle likelihood of the Welch spectra, road level profiled out; 95 % profile-likelihood intervals "
          "adjusted by the sandwich covariance (bin correlation and cross-channel residual covariance)")


@dataclass(frozen=True)
class ParameterEstimate:
    """One free parameter: ``estimate`` and ``interval_95`` (None when unidentifiable) [unit]."""

    path: str
    unit: str
    bounds: tuple
    model_value: float
    estimate: float | None
    interval_95: tuple | None
    standard_error: float | None
    identifiable: bool
    reason: str

    def to_dict(self) -> dict:
        return {"estimate": self.estimate, "interval_95": None if self.interval_95 is None else list(self.interval_95),
                "identifiable": self.identifiable, "model_value": self.model_value, "unit": self.unit,
                "bounds": list(self.bounds), "standard_error": self.standard_error,
                "reason": self.reason or None}


@dataclass(frozen=True, eq=False)
class Identification:
    """Result of :func:`identify` / :func:`identify_spectra`.

    ``parameters`` path -> :class:`ParameterEstimate`; ``config`` the configuration with
    the identifiable estimates (the rest at the model's values); ``error_db_before`` /
    ``error_db_after`` the mean |dB| error (the diagnosis's figure) of the model before
    and after, each with its own fitted road level; ``gd_n0`` the fitted road level
    [m³]; ``correlation`` the (p + 1)² correlation matrix of (parameters, ln G_d(n0));
    ``band_hz``; ``dof`` ν; ``evaluations`` model configurations evaluated in
    ``batched_calls`` batched calls.
    """

    parameters: dict
    config: Config
    error_db_before: float
    error_db_after: float
    error_db_per_channel: dict
    gd_n0: float
    gd_n0_before: float
    loglik: float
    loglik_before: float
    correlation: np.ndarray
    band_hz: tuple
    dof: float
    evaluations: int
    batched_calls: int
    residual_correlation_bins: float = float("nan")
    method: str = METHOD
    notes: tuple = field(default=())
    nuisance: dict = field(default_factory=dict)   #: path -> ParameterEstimate of the nuisance parameters
    discrepancy: object = None                     #: the fitted :class:`~.discrepancy.Discrepancy` (or None)
    waviness: float = 2.0                          #: road exponent w [-] of ``gd_n0`` (fitted or the config's)
    class_gd_n0: float = float("nan")              #: w = 2 level the class is read from [m³] (road.class_level)

    def to_dict(self) -> dict:
        """The ``freqscoot calibrate --run ... --json`` document."""
        names = list(self.parameters) + list(self.nuisance)
        corr = {a: {b: (None if not np.isfinite(self.correlation[i, j]) else float(self.correlation[i, j]))
                    for j, b in enumerate(names + ["road_level"]) if j != i}
                for i, a in enumerate(names)}
        return {
            "parameters": {k: v.to_dict() for k, v in self.parameters.items()},
            "nuisance": {k: v.to_dict() for k, v in self.nuisance.items()},
            "discrepancy": None if self.discrepancy is None else self.discrepancy.to_dict(self.error_db_per_channel),
            "error_db": {"before": self.error_db_before, "after": self.error_db_after,
                         "per_channel_after": self.error_db_per_channel},
            "method": self.method,
            "road": {"gd_n0": self.gd_n0, "class": classify(self.class_gd_n0), "gd_n0_before": self.gd_n0_before,
                     "waviness": self.waviness, "class_gd_n0": self.class_gd_n0},
            "correlation": corr,
            "loglik": {"before": self.loglik_before, "after": self.loglik},
            "band_hz": list(self.band_hz),
            "residual_correlation_bins": self.residual_correlation_bins,
            "dof": self.dof,
            "units": {"estimate": "unit of the parameter (see parameters.*.unit)", "error_db": "dB",
                      "gd_n0": "m³", "loglik": "nepers", "band_hz": "Hz", "residual_correlation_bins": "bins"},
            "notes": list(self.notes),
        }


def error_worse_note(before_db: float, after_db: float, loglik_before: float, loglik_after: float) -> str | None:
    """A note when the fit leaves the mean |dB| error [dB] higher than it found it, else None.

    The fit maximises the Whittle likelihood [nepers] of the Welch spectra, which weighs the
    bins by the estimator's statistics; the error figure is the df/f-weighted mean |dB|. The
    two can disagree where the model cannot follow the data (a structural misfit), and the
    user should not read the written configuration as an improvement of the figure shown.
    """
    # A rise the printed figures (two decimals) do not show is none: "rose from 0.19 to 0.19 dB".
    if not round(after_db, 2) > round(before_db, 2):
        return None
    lik = (f"although the likelihood the fit maximises rose from {loglik_before:.1f} to {loglik_after:.1f}: the two "
           "weigh the bins differently, and " if loglik_after >= loglik_before else
           f"and the likelihood the fit maximises fell from {loglik_before:.1f} to {loglik_after:.1f} (parameters held "
           "at the model's values or on their bounds): ")
    return (f"the mean |dB| error rose from {before_db:.2f} to {after_db:.2f} dB {lik}"
            "the model cannot follow the data with these free parameters; check the per-channel errors and the "
            "intervals before using the written configuration")


def _error_db(data: WelchData, S) -> dict:
    err = diagnosis_name("error_db")
    return {c: float(err(data.frequency_hz, data.psd[i], S[i])) for i, c in enumerate(data.channels)}


#: Residual correlation length, in units of the estimator's own (1.94 bins), above which
#: the result carries a misfit note. Measured: the median raw c_e is 0.55-0.7× the estimator's
#: own on reference runs and ≈ 5× on test-bench runs (docs/identification.md).
MISFIT_CORRELATION = 2.0
#: Bins kept clear below the model's road cut-off: the Hann main lobe spreads an edge
#: over ±2 bins; one more for the edge's cell-fraction.
EDGE_BINS = 3


def road_band_limit(cfg: Config, params, df_hz: float) -> float:
    """Highest bin frequency [Hz] the fit uses: ``min over the box of v/λ_min − EDGE_BINS·Δf``.

    Above the model's road cut-off ``v/λ_min`` (paper Sec. 4) the model has no road input
    — it predicts only the Welch window's side-lobe leakage — and the position of that
    hard edge in wavelength is an idealisation (real tires envelope short wavelengths
    gradually). On a run the band above it holds either no content (a noise-free reference
    run) or content the model cannot make; near it, the Welch estimates at the edge are
    dominated by a few main-lobe bins and are not the independent-looking χ²_ν the
    likelihood assumes (in trials with the edge in the band, the speed's interval covered
    the truth in only 62-78 % of seeds). So the fit keeps below the lowest cut-off any
    allowed parameter value gives: the speed's lower bound if the speed is free, the
    largest λ_min if λ_min is free.
    """
    box = {p.path: p for p in params}
    v = (box["speed_kmh"].lo if "speed_kmh" in box else float(cfg["speed_kmh"])) / 3.6
    lam = box["lambda_min_m"].hi if "lambda_min_m" in box else float(cfg["lambda_min_m"])
    return v / lam - EDGE_BINS * df_hz


def identify_spectra(data: WelchData, config, free, *, nuisance=(), additive=None, multiplier=None,
                     discrepancy: bool = False, seed: int = 0, speed_bins=None) -> Identification:
    """Identify ``free`` parameters of ``config`` from Welch spectra.

    Parameters
    ----------
    data : WelchData
        Measured Welch spectra (frequency [Hz], PSD per channel [(m/s²)²/Hz], ν, optional
        weights), restricted to the band to fit; bins above :func:`road_band_limit` are
        dropped.
    config : str, Path or Config
        The model at the run's operating point (speed, pressure, rider mass already set).
    free : mapping path -> (lo, hi) or None, or sequence of ``"NAME[=LO:HI]"``
        Parameters to identify (:mod:`.parameters`; None: default bounds).
    nuisance : mapping or sequence of specs, or ``"structural"``
        Parameters fitted and profiled out but not reported as results (``nuisance`` of
        the result): never held at the model value for being confounded or unresolved
        (only for having no information), so their confounding enters the intervals of
        ``free``. ``"structural"``: :func:`~.parameters.structural_nuisance`.
    additive : (n_channels, n_bins) ndarray, optional
        Fixed additive part of the expected estimate on ``data``'s bins [(m/s²)²/Hz], not
        scaled by the road level (a caller's lines and noise floor, Welch-smoothed). The
        road level is then profiled by Fisher scoring instead of in closed form.
    multiplier : callable, optional
        ``multiplier(f_hz) -> (n_channels, n_f)`` or ``(n_f,)`` factor [-] on the
        model's ``|h|²·G`` before the Welch kernel (added modes, a contact-patch filter);
        evaluated once on the internal fine grid.
    discrepancy : bool
        Add the model-discrepancy term to the intervals (:mod:`.discrepancy`).
    seed : int
        Seed of the start scan's Sobol scrambling.
    speed_bins : (ratios, weights), optional
        A ride at varying speed: the model is the mixture over these speed bins (ratios to
        ``speed_kmh`` [-], time shares [-]; :class:`~.likelihood.SpectralModel`).

    Returns
    -------
    Identification
    """
    cfg = load_config(config)
    targets: list[FreeParameter] = as_free(free, cfg)
    nuis = as_free(nuisance, cfg, allow_empty=True, exclude=[p.path for p in targets], field="--nuisance")
    params = targets + nuis
    paths = [p.path for p in params]
    if len(set(paths)) < len(paths):
        raise FreqscootError("--nuisance", sorted({p for p in paths if paths.count(p) > 1})[0],
                             "is also a --free parameter (or given twice)")
    is_nuis = np.arange(len(params)) >= len(targets)
    notes = []
    if additive is not None:
        additive = np.asarray(additive, dtype=float)
        if additive.shape != data.psd.shape:
            raise FreqscootError("additive", additive.shape, f"must have the spectra's shape {data.psd.shape}")
    f_cap = road_band_limit(cfg, params, data.df_hz)
    if data.frequency_hz[-1] > f_cap:
        kept = int(np.sum(data.frequency_hz <= f_cap))
        if kept < 8:
            # It read "band = 'up to 62.7 Hz': holds fewer than 8 Welch bins", with no why nor what to change.
            raise FreqscootError("band", f"{data.frequency_hz[0]:.4g}-{data.frequency_hz[-1]:.4g} Hz",
                                 f"holds {kept} Welch bin(s) at or below {f_cap:.4g} Hz, the model's lowest road "
                                 f"cut-off v/lambda_min over the bounds less {EDGE_BINS} bins (the fit uses no bin above "
                                 "it: the model has no road input there), of the 8 the fit needs; lower the band's "
                                 "low edge (--fmin), or raise the lowest speed_kmh (lower the largest "
                                 "lambda_min_m) the bounds allow")
        data = data.below(f_cap)
        additive = None if additive is None else additive[:, : data.frequency_hz.size]
        notes.append(f"band cut at {data.frequency_hz[-1]:.2f} Hz, {EDGE_BINS} bins below the model's lowest road "
                     f"cut-off v/lambda_min over the bounds (no road input above it)")
    model = SpectralModel(data, cfg, paths, additive=additive, multiplier=multiplier, speed_bins=speed_bins)
    lo, hi = np.array([p.lo for p in params]), np.array([p.hi for p in params])
    theta0 = np.array([float(cfg[p]) for p in paths])
    B0, valid0 = model.unit_psd(theta0[None, :])
    if not valid0[0]:
        raise FreqscootError("config", str(config), "is not a physically valid model at the run's operating point")
    ll0, g0 = profile_loglik(data, B0, model.additive)
    fixed = np.zeros(len(params), bool)
    reasons: dict = {}
    # Fit; hold what has no information or is confounded and refit; then profile, and
    # hold (and refit) what the profile finds covering its whole box; until stable.
    for _ in range(2 * len(params) + 2):
        # A held parameter stays at the model's value, the one NEW.toml keeps, even where the bounds
        # given exclude it: clipped to them, the others were refitted with it on a bound (a rider mass
        # "kept at model value 80 kg" while the damping was fitted at its 85 kg bound).
        prob = Problem(model, lo, hi, fixed, np.where(fixed, theta0, np.clip(theta0, lo, hi)))
        res = maximise(prob, seed=seed)
        unc = uncertainty(data, res.jacobian, res.S, res.u, paths, fixed, discrepancy=discrepancy)
        # A nuisance parameter is held only where it has no information at all: held at the
        # model value because it is confounded, it would hand its confounding to the bias.
        no_info = np.array([r.startswith("no information") for r in unc.reasons])
        # A parameter asked for that is confounded with a nuisance parameter is on a ridge the
        # nuisance's bounds end: its profile is traced across its box (intervals.profile_intervals).
        nuis_labels = tuple(f"confounded with {paths[k]} " for k in np.flatnonzero(is_nuis))
        trace = [j for j in range(len(params)) if not is_nuis[j] and not fixed[j]
                 and unc.reasons[j].startswith(nuis_labels)] if nuis_labels else []
        newly = ~unc.identifiable & ~fixed & (~is_nuis | no_info)
        newly[trace] = False
        # A parameter the data place beyond a bound is no result of its bounds: held at the
        # model value like an unidentifiable one (a nuisance parameter stays free: a bound
        # there is the plausible range its confounding is profiled over).
        past = beyond_bounds(data, res, unc, fixed)
        for j in np.flatnonzero((past > Z95) & ~fixed & ~is_nuis):
            if j in trace:
                continue
            p = params[j]
            u1 = past[j] * unc.sigma_u[j]
            side, b = ("lower", p.lo) if res.u[j] < 0.5 else ("upper", p.hi)
            reasons[p.path] = (f"the data place it beyond its {side} bound {b:g} {p.unit} (by {past[j]:.1f} standard "
                               f"errors at the fit's one Newton step, about {u1 * p.width:.3g} {p.unit} past it): no "
                               f"value within {p.lo:g}-{p.hi:g} {p.unit} is inside the 95 % confidence set; where "
                               "the bounds are the plausible range, what the model misses is its structure, not this "
                               "parameter (widen the bounds if a value beyond them is plausible)")
            newly[j] = True
        if not newly.any():
            prof = profile_intervals(prob, res, unc, trace)
            for j, iv in prof.items():
                if iv.covers_box and not is_nuis[j]:
                    newly[j] = True
                    reasons[paths[j]] = ("its 95 % profile interval covers both bounds "
                                         "(the curvature is below what the data resolve)")
            if not newly.any():
                break
        for j in np.flatnonzero(newly):
            reasons.setdefault(paths[j], unc.reasons[j])
        fixed = fixed | newly
    out = {}
    for j, p in enumerate(params):
        if not (unc.identifiable[j] or j in trace) or j not in prof or prof[j].covers_box:
            # (a nuisance parameter's profile may cover its box: it stayed free, it is not a result)
            reason = reasons.get(p.path) or unc.reasons[j] or ("its 95 % profile interval covers both bounds "
                                                             "(the curvature is below what the data resolve)")
            out[p.path] = ParameterEstimate(p.path, p.unit, (p.lo, p.hi), float(theta0[j]), None, None, None, False,
                                            reason)
        else:
            # (a traced parameter's local σ is that of a near-singular information: no meaning)
            s = None if j in trace else float(unc.sigma_u[j] * p.width)
            if j in trace:
                notes.append(f"{p.path}: {unc.reasons[j]}; its 95 % interval is the profile traced across its bounds "
                             "with the nuisance parameters free within theirs")
            est = float(res.theta[j])
            iv = (float(p.lo + prof[j].lo * p.width), float(p.lo + prof[j].hi * p.width))
            out[p.path] = ParameterEstimate(p.path, p.unit, (p.lo, p.hi), float(theta0[j]), est, iv, s, True, "")
    nuis_out = {k: out.pop(k) for k in paths if is_nuis[paths.index(k)]}
    new_cfg = cfg.replace(**{k: v.estimate for k, v in out.items() if v.identifiable})
    e0 = _error_db(data, model.spectra(g0[0], B0[0]))
    e1 = _error_db(data, res.S)
    for k, v in out.items():
        if v.identifiable and (v.interval_95[0] <= v.bounds[0] or v.interval_95[1] >= v.bounds[1]):
            notes.append(f"{k}: the 95 % interval reaches a bound ({v.bounds[0]:g}-{v.bounds[1]:g} {v.unit}); "
                         "widen the bounds if the value is plausible beyond it")
    disc = unc.discrepancy
    if disc is not None and np.max(disc.sigma) > np.sqrt(2.0 / data.dof):
        notes.append(f"model discrepancy: a smooth misfit of {np.max(disc.sigma_db):.1f} dB (largest channel; correlation "
                     f"length {disc.length_ln_f:g} in ln f) above the Welch estimator's own scatter; the intervals "
                     "carry it (Kennedy & O'Hagan 2001), the estimates carry the model's structural error")
    if unc.correlation_length > MISFIT_CORRELATION * bin_correlation():
        notes.append(f"the residuals after the fit are correlated over {unc.correlation_length:.1f} bins (a right model: "
                     f"{bin_correlation():.2f}): the model misses the data in ways the free parameters cannot absorb; "
                     "the intervals are widened for it, but the estimates carry the model's structural error")
    worse = error_worse_note(float(np.mean(list(e0.values()))), float(np.mean(list(e1.values()))), float(ll0[0]),
                             float(res.loglik))
    if worse:
        notes.append(worse)
    waviness = float(res.theta[paths.index("road_waviness")]) if "road_waviness" in paths else float(cfg["road_waviness"])
    v = float(cfg["speed_kmh"]) / 3.6
    if "speed_kmh" in paths:
        v = float(res.theta[paths.index("speed_kmh")]) / 3.6
    level = class_level(float(res.gd_n0), waviness,
                        (float(data.frequency_hz[0]) / v, float(data.frequency_hz[-1]) / v))
    return Identification(out, new_cfg, float(np.mean(list(e0.values()))), float(np.mean(list(e1.values()))), e1,
                          float(res.gd_n0), float(g0[0]), float(res.loglik), float(ll0[0]), unc.correlation,
                          (float(data.frequency_hz[0]), float(data.frequency_hz[-1])), float(data.dof),
                          model.evaluations, model.calls, unc.correlation_length, METHOD, tuple(notes),
                          nuis_out, unc.discrepancy, waviness, level)


def run_spectra(run, *, band=BAND_HZ, resolution_hz=RESOLUTION_HZ) -> WelchData:
    """Welch spectra of a run's channels within ``band`` [Hz] with the diagnosis's resolved-bin weights."""
    spectra = diagnosis_name("measured_spectra")(run.channels, run.sample_rate_hz, band=band,
                                                 resolution_hz=resolution_hz)
    weight = diagnosis_name("resolved_weight")(spectra)
    return WelchData(spectra.channels, spectra.frequency_hz, spectra.psd, spectra.dof, weight)


def identify(run, config=None, free=(), *, nuisance=(), band=BAND_HZ, resolution_hz=RESOLUTION_HZ,
             discrepancy: bool = False, seed: int = 0) -> Identification:
    """Identify ``free`` parameters of the model from a measured run.

    Parameters
    ----------
    run : MeasuredRun
        The run; its sidecar's speed, tire pressure and rider mass set the operating point.
    config : str, Path or Config, optional
        Model case; default the paper case nearest in tire pressure (as the diagnosis).
    free : mapping path -> (lo, hi) or None, or sequence of ``"NAME[=LO:HI]"``
        Parameters to identify; any numeric configuration path or ``speed_kmh``.
    nuisance : mapping or sequence of specs, or ``"structural"``
        Parameters profiled out (:func:`identify_spectra`).
    band : (float, float)
        Band to fit [Hz]: high ≤ 0.4·fs (the default is capped at 0.4·fs).
    resolution_hz : float
        Welch bin spacing [Hz].
    discrepancy : bool
        Model-discrepancy term in the intervals (:mod:`.discrepancy`).
    seed : int
        Seed of the start scan.

    Returns
    -------
    Identification
        ``.to_dict()`` is the JSON of ``freqscoot calibrate --run``.
    """
    cfg = diagnosis_name("operating_config")(config, run)
    data = run_spectra(run, band=band, resolution_hz=resolution_hz)
    bins = diagnosis_name("speed_ratios")(run)
    res = identify_spectra(data, cfg, free, nuisance=nuisance, discrepancy=discrepancy, seed=seed, speed_bins=bins)
    notes = tuple(run.notes)
    stats = getattr(run, "speed_stats", None)
    if stats and bins is not None:
        notes += (f"speed trace: the spectrum modelled as the time-weighted mixture over {len(bins[0])} speed bins "
                  f"about the record's mean {stats['mean_kmh']:.1f} km/h (10-90 %: {stats['p10_kmh']:.1f}-"
                  f"{stats['p90_kmh']:.1f} km/h), as the diagnosis does",)
    return replace(res, notes=notes + res.notes) if notes else res
