"""Road causes: the road spectrum's exponent (``road_waviness``), extent (``road_cutoff``) and
the tire's short-wavelength filter (``tire_enveloping``)."""

from __future__ import annotations

import numpy as np

from ...road import N0
from ..expected import ModelState
from ..road_level import Context
from .base import _DB, Candidate, _helped
from .sensor import MAX_NOISE_DENSITY, noise_floor_minimum


def _road_shape_scan(ctx: Context, state: ModelState, field: str, grid, refine: int = 15) -> float:
    """Best value of the road-shape ``field`` (a :class:`ModelState` attribute) over ``grid``,
    then over ``refine`` points between the best's neighbours: each a batched evaluation
    (:meth:`Context.unit_batch` ``roads=``, road level fitted per member)."""
    def chi(values):
        roads = [state.with_(**{field: float(x)}) for x in values]
        return ctx.chi2_level_batch(state, ctx.unit_batch(state, roads=roads))[1]

    grid = np.asarray(grid, dtype=float)
    vals = chi(grid)
    i = int(np.argmin(vals))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if hi <= lo:
        return float(grid[i])
    fine = np.linspace(lo, hi, refine)
    vf = chi(fine)
    return float(fine[int(np.argmin(vf))]) if np.min(vf) < vals[i] else float(grid[i])


#: Steepest long-wave road exponent w + Δw_L [-] a long-wave break may reach: measured roads
#: span w = 1.5-3.5 (Andrén 2006, Int. J. Vehicle Design 40:2-14), so with the model's w = 2
#: the break adds at most Δw_L = 1.5. A best Δw_L on this limit is not accepted (the data want
#: more low-frequency content than a measured road's shape gives: not this form), nor a best
#: n_b on either end of its range (as every road and calibration parameter's range edge,
#: docs/diagnosis.md).
LONGWAVE_WAVINESS_MAX = 3.5
#: Highest break n_b [cycles/m] the scan tries: 1 cycles/m (λ = 1 m), so the break stays at the
#: long wavelengths where two-slope spectra put it (Dodds & Robson 1973, J. Sound Vib.
#: 31:175-183: at 1/(2π) cycles/m) and where a shorter-wavelength change of slope is the single
#: exponent's (assumption: 1 m, a little over a scooter's wheelbase, 0.8 m in the paper case,
#: separates the two). The lowest is the band's bottom, ``f_lo/v``: a break below it does not
#: show in the band.
LONGWAVE_BREAK_N_MAX = 1.0
#: Coarse scan: break spatial frequencies (log-spaced) × extra exponents (equally spaced in
#: (0, w_max − w]), then each refined on ``LONGWAVE_REFINE_POINTS`` between the best's
#: neighbours (:func:`_road_shape_scan`).
LONGWAVE_BREAK_POINTS = 12
LONGWAVE_SLOPE_POINTS = 6
LONGWAVE_REFINE_POINTS = 7


def _longwave_break(ctx: Context, state: ModelState) -> ModelState | None:
    """The best long-wave break (:func:`~freqscoot.diagnosis.expected.longwave_factor`) on
    ``state``'s road, its exponent kept, road level fitted; None where the band holds no
    spatial frequency below :data:`LONGWAVE_BREAK_N_MAX`, the exponent leaves no room below
    :data:`LONGWAVE_WAVINESS_MAX`, the best Δw_L lies on that limit or the best n_b on an end of
    its range.

    A batched scan over (n_b, Δw_L) (:meth:`Context.unit_batch` ``roads=``, the road level
    refitted per member), then n_b and Δw_L each refined around the best."""
    v = state.speed_m_s
    n_lo = float(ctx.f[0]) / v
    dw_max = LONGWAVE_WAVINESS_MAX - float(state.waviness)
    if n_lo >= LONGWAVE_BREAK_N_MAX or dw_max <= 0:
        return None
    nb = np.geomspace(n_lo, LONGWAVE_BREAK_N_MAX, LONGWAVE_BREAK_POINTS)
    dw = np.linspace(0.0, dw_max, LONGWAVE_SLOPE_POINTS + 1)[1:]
    NB, DW = (a.ravel() for a in np.meshgrid(nb, dw, indexing="ij"))
    roads = [state.with_(longwave_break_n=float(a), longwave_slope=float(b)) for a, b in zip(NB, DW)]
    i = int(np.argmin(ctx.chi2_level_batch(state, ctx.unit_batch(state, roads=roads))[1]))
    n_b = _road_shape_scan(ctx, state.with_(longwave_slope=float(DW[i])), "longwave_break_n", nb,
                           LONGWAVE_REFINE_POINTS)
    slope = _road_shape_scan(ctx, state.with_(longwave_break_n=n_b), "longwave_slope", dw, LONGWAVE_REFINE_POINTS)
    if slope >= dw_max * (1.0 - 1e-9) or not nb[0] * (1.0 + 1e-9) < n_b < nb[-1] * (1.0 - 1e-9):
        return None
    return ctx.fit_level(state.with_(longwave_break_n=n_b, longwave_slope=slope))


#: Road exponents w [-] the exponent scan covers, and the profile of its interval in the final
#: model (:func:`refit_waviness`): measured roads span 1.5-3.5 (Andrén 2006, Int. J. Vehicle
#: Design 40:2-14); assumption: 0.7 beyond either end, so an exponent just outside that span is
#: fitted (and said) rather than stopped on the range's edge.
WAVINESS_RANGE = (0.8, 3.8)
WAVINESS_GRID_POINTS = 31


def fit_road_waviness(ctx: Context, state: ModelState) -> Candidate | None:
    """Road exponent w: the residual tilts in log-log (ISO 8608 ``(n/n0)^(−w)``); or the road
    steeper at long wavelengths, a two-slope road (``road_exponent_break``).

    Three forms of the road's exponent compete, by the information criterion's
    ``χ² + k·ln n_eff`` (as acceptance ranks candidates): one exponent w over the band
    (k = 1); the model's exponent with a long-wave break, ``× (1 + (n_b/n)²)^(Δw_L/2)``
    (:func:`_longwave_break`, k = 2: n_b, Δw_L); and the fitted w with a break (k = 3). A
    single exponent is fitted over all the bins, most of them at high frequency, so it cannot
    follow a road whose long waves alone are steeper; the break can, and it competes there with
    the low-frequency terms of ``rider_input`` and ``orientation_leak`` for the same excess.
    The break's finding frequency is ``v·n_b`` [Hz].
    """
    w = _road_shape_scan(ctx, state, "waviness", np.linspace(*WAVINESS_RANGE, WAVINESS_GRID_POINTS))
    new = ctx.fit_level(state.with_(waviness=w))
    # Detector evidence: the slope of the mean residual against log10 f [dB/decade].
    r = ctx.residual(state).mean(axis=0) * _DB
    slope = float(np.polyfit(np.log10(ctx.f), r, 1)[0])
    plain = Candidate("road_waviness", "road_exponent", new, {"waviness": w, "gd_n0_m3": new.gd_n0},
                      ctx.channels, None, 1, {"residual_slope_db_per_decade": slope})
    penalty = np.log(ctx.n_eff)
    forms = [(ctx.chi2(new) + penalty, plain)]
    starts = [(state, 2)] + ([(new, 3)] if w != state.waviness else [])
    for start, k in starts:
        brk = _longwave_break(ctx, start)
        if brk is None:
            continue
        v = brk.speed_m_s
        forms.append((ctx.chi2(brk) + k * penalty, Candidate(
            "road_waviness", "road_exponent_break", brk,
            {"waviness": float(brk.waviness), "break_n_cycles_m": brk.longwave_break_n,
             "longwave_slope": brk.longwave_slope, "longwave_waviness": float(brk.waviness) + brk.longwave_slope,
             "gd_n0_m3": brk.gd_n0},
            ctx.channels, v * brk.longwave_break_n, k,
            {"residual_slope_db_per_decade": slope, "break_wavelength_m": 1.0 / brk.longwave_break_n,
             "exponent_fitted": k == 3})))
    return min(forms, key=lambda x: x[0])[1]


def refit_waviness(ctx: Context, state: ModelState, findings, extensions) -> ModelState:
    """The road exponent's finding re-fitted in the final model, with its 95 % interval, as the
    calibrations are (:func:`~.calibration.refit_calibration`): the profile of the misfit over
    the parameter that makes the road differ from the model's — the single exponent w [-]
    (``road_exponent``, on :data:`WAVINESS_RANGE`) or the long-wave break's extra exponent
    Δw_L [-] (``road_exponent_break``, on [0, :data:`LONGWAVE_WAVINESS_MAX` − w]; the model's
    value 0 is that range's end, where the break vanishes whatever n_b) — with the road level
    re-fitted at each value and the other extensions held, deviance scaled to the sandwich
    variance with the calibrated configuration paths, the other fitted parameters (n_b, and
    a fitted w beside a break) and the road level as nuisances. A finding whose interval holds
    the model's value is then set apart as consistent with the model
    (:func:`~.calibration.holds_model_value`); a break whose exponent was fitted too (k = 3) only
    where the interval of its w, profiled the same way, holds the model's w as well.

    Why: the acceptance's information criterion counts the chi-square drop in
    Welch-independent bins, and a model that misses the data elsewhere (a scooter that is not
    the model) leaves a tilt the exponent takes up: 19 of 20 test-bench runs without a named
    effect, whose road has w = 2 exactly, named ``road_waviness`` at w = 1.70-2.76
    (docs/diagnosis.md). The interval, widened for residuals correlated along frequency and
    across channels, says whether the data tell that road from the model's.

    The finding's evidence gains the interval entries of
    :func:`~.calibration.refit_calibration` for the profiled parameter, ``road_parameter`` (its
    name: ``waviness`` or ``longwave_slope``), ``road_parameter_model_value``,
    ``road_parameter_range``, ``estimate_at_acceptance``, ``estimate`` (None where the
    final model does not identify it) and a ``statement`` (:func:`waviness_statement`); a k = 3
    break also ``waviness_check`` (its w's ``model_value``, ``interval_95``,
    ``interval_covers_range``, ``interval_note``). Its extension's parameter is the re-fitted value.
    Findings and extensions are updated in place; returns the final state.
    """
    model_w = float(ctx.base_config["road_waviness"])
    for f, e in zip(findings, extensions):
        if e["name"] == "road_exponent":
            state, entries = _refit_road_parameter(ctx, state, findings, "waviness", *WAVINESS_RANGE)
            model_value = model_w
        elif e["name"] == "road_exponent_break":
            state, entries = _refit_road_parameter(ctx, state, findings, "longwave_slope", 0.0,
                                                   LONGWAVE_WAVINESS_MAX - float(state.waviness))
            model_value = 0.0
            if float(state.waviness) != model_w:
                # The exponent fitted beside the break: consistent with the model only if it is too.
                _, w_entries = _refit_road_parameter(ctx, state, findings, "waviness", *WAVINESS_RANGE, move=False)
                entries["waviness_check"] = {"model_value": model_w, "interval_95": w_entries["interval_95"],
                                             "interval_covers_range": bool(w_entries.get("interval_covers_range")),
                                             "interval_note": w_entries["interval_note"]}
        else:
            continue
        name = entries.pop("road_parameter")
        val = float(getattr(state, name))
        f["evidence"].update({**entries, "road_parameter": name, "road_parameter_model_value": model_value,
                              "estimate_at_acceptance": float(e["parameters"][name]),
                              "estimate": val if entries["identifiable"] else None})
        e["parameters"] = {**e["parameters"], name: val}
        if name == "longwave_slope":
            e["parameters"]["longwave_waviness"] = float(state.waviness) + val
        f["evidence"]["statement"] = waviness_statement(e, f["evidence"], model_w)
    return state


def _refit_road_parameter(ctx: Context, state: ModelState, findings, name: str, lo: float, hi: float,
                          move: bool = True) -> tuple:
    """Profile and interval of the road-shape field ``name`` of ``state`` (``waviness`` or
    ``longwave_slope`` [-], absolute) on ``[lo, hi]`` (:func:`~.calibration._profile_refit`), the
    calibrated paths of ``findings`` and the final model's other fitted parameters as nuisances.
    Returns ``(state with the re-fitted value, or unchanged without move, evidence entries)``."""
    from .calibration import CALIBRATION_CAUSES, LEVEL_LABEL, _profile_refit, single_block

    paths = [g["evidence"]["parameter"] for g in findings if g["cause"] in CALIBRATION_CAUSES]
    J, S, labels = road_parameter_jacobian(ctx, state, paths, name)
    x0 = float(getattr(state, name))
    x, entries = _profile_refit(single_block(ctx, J, S), labels + [LEVEL_LABEL], x0, lo, hi,
                                road_profile(ctx, state, name), float, level_pivot=name == "waviness")
    if move and x != x0:
        state = ctx.fit_level(state.with_(**{name: x}))
    return state, {**entries, "road_parameter": name, "road_parameter_range": [float(lo), float(hi)]}


def road_profile(ctx: Context, state: ModelState, name: str):
    """``chi_at(x)``: the misfit χ² of ``state`` with its road-shape field ``name`` at each value of
    the array ``x`` [-], the road level re-fitted at each, in one batch."""
    def chi_at(x):
        return ctx.chi2_level_batch(state, ctx.unit_batch(state, roads=[state.with_(**{name: float(v)}) for v in x]))[1]
    return chi_at


def road_parameter_jacobian(ctx: Context, state: ModelState, paths, name: str) -> tuple:
    """``(J, S, labels)`` of :func:`~.calibration._jacobian` with the road-shape field ``name``
    (``waviness`` or ``longwave_slope`` [-], absolute) first: the calibrated configuration
    ``paths`` and the final model's other fitted parameters the nuisances, the road level last."""
    from .calibration import _jacobian

    J, S, labels = _jacobian(ctx, state, paths)
    x0 = float(getattr(state, name))
    # The field's own column is among the Jacobian's nuisances (a road exponent that differs from
    # the model's, or a break, is a fitted parameter of the final model): w's in w itself, Δw_L's in
    # ln Δw_L, made a derivative in Δw_L here.
    own = {"waviness": "road waviness", "longwave_slope": "road long-wave slope"}[name]
    k = labels.index(own)
    keep = [i for i in range(len(labels)) if i != k]
    col = J[..., k] if name == "waviness" else J[..., k] / x0
    if name == "waviness":
        # ∂ln S/∂w with the road level held at the band's centre n_c (geometric mean of its
        # spatial frequencies) rather than at ISO 8608's n0 = 0.1 cycles/m, below most bands. The
        # pivot moves neither w's variance nor the profile (the level is re-fitted at each w); it
        # keeps the level-w correlation a property of the data rather than of where n0 lies (at n0
        # it read 0.99, "confounded", on test-bench runs whose profile is well curved). Since
        # session 22 w is not judged confounded with the level at all (``level_pivot``): a
        # second-scooter session whose cut-off at 25 Hz leaves the level read below it read -0.990
        # at this pivot, and -0.997 pivoted where the two are orthogonal in the information. The
        # break's Δw_L needs none: its factor is 1 at short wavelengths, where the level is read.
        n_c = float(np.sqrt(ctx.f[0] * ctx.f[-1])) / state.speed_m_s
        col = col + np.log(n_c / N0) * J[..., -1]
    J = np.concatenate([col[..., None], J[..., keep], J[..., -1:]], axis=-1)
    labels = [own] + [labels[i] for i in keep]
    return J, S, labels


def waviness_statement(extension: dict, evidence: dict, model_w: float) -> str:
    """The road exponent's finding in words: the fitted w [-] against the model's (ISO 8608 Eq. 2,
    ``G_d(n) = G_d(n0)·(n/n0)^(−w)``), or the long-wave break's exponent below n_b
    (:func:`~freqscoot.diagnosis.expected.longwave_factor`); where the final model does not
    identify the profiled parameter, no number for it (issue #8 item 4). Numbers from the
    extension's ``parameters``; ``evidence`` as :func:`refit_waviness` leaves it."""
    p = extension["parameters"]
    toward = evidence.get("misfit_toward_end")
    if extension["name"] == "road_exponent_break":
        n_b = float(p["break_n_cycles_m"])
        what = (f"the road is steeper at long wavelengths than the model's single exponent w = {model_w:g}: "
                f"a break at n_b = {n_b:.3g} cycles/m (wavelengths above {1 / n_b:.3g} m)")
        if not evidence["identifiable"]:
            return what + ", but the final model does not identify its long-wave exponent: no estimate"
        text = (what + f", below which the exponent is {p['longwave_waviness']:.3g} (w = {p['waviness']:.3g} "
                f"above, Δw_L = {p['longwave_slope']:.3g})")
    else:
        w = float(p["waviness"])
        if not evidence["identifiable"]:
            return (f"the road's PSD exponent differs from the model's w = {model_w:g} and fitting it lowers the "
                    "misfit, but the final model does not identify its value: no estimate")
        steeper = w > model_w
        text = (f"the road's PSD exponent is w = {w:.3g}, not the model's {model_w:g} (ISO 8608 Eq. 2): its PSD "
                f"falls {'faster' if steeper else 'more slowly'} with spatial frequency, relatively more "
                f"{'long' if steeper else 'short'}-wave content than the model's road")
    if toward:
        text += f"; the misfit falls on toward the plausible range's {toward[0]} end, {toward[1]:.3g}"
    return text


#: Longest road cut-off wavelength λ_c [m] the scan tries: 1/2.83 m, the short end of the
#: spatial-frequency range over which ISO 8608 classifies roads (0.011-2.83 cycles/m). Within
#: that range a road is described by its level and exponent (a break there is a change of
#: exponent, ``road_waviness``); its short-wavelength end lies beyond it (the paper: 0.1 m).
CUTOFF_LAMBDA_MAX_M = 1.0 / 2.83
#: Extra exponents Δw [-] of the road beyond its cut-off the scan tries (``inf``: the paper's
#: hard cut at λ_min, Section 4). Assumption: a cut-off steepens the road at least as one
#: first-order smoothing of the profile does (Δw = 2; less is a change of the exponent,
#: ``road_waviness``); at Δw = 8 the road is 28 dB down one octave above the break, at the
#: residual's ±30 dB clip, so steeper roll-offs are the hard cut.
CUTOFF_SLOPES = (2.0, 3.0, 4.0, 6.0, 8.0, float("inf"))
#: Cut-off frequencies of the coarse scan (log-spaced from v/CUTOFF_LAMBDA_MAX_M to 1.5× the
#: band top, where a cut-off no longer shows in the band) and of its refinement around the best.
CUTOFF_GRID_POINTS = 32
CUTOFF_REFINE_POINTS = 12


#: Candidate sensor floors per channel the cut-off scan profiles out (log-spaced over the
#: sensor's plausible range, :mod:`.sensor`).
CUTOFF_FLOOR_POINTS = 16


def sensor_floors(ctx: Context, state: ModelState) -> np.ndarray:
    """(nch, CUTOFF_FLOOR_POINTS) plausible white floors [(m/s²)²/Hz] per channel, from
    :func:`~.sensor.noise_floor_minimum` to ``MAX_NOISE_DENSITY²``; none where the state has one."""
    out = np.zeros((len(ctx.channels), CUTOFF_FLOOR_POINTS))
    for i, c in enumerate(ctx.channels):
        lo = noise_floor_minimum(ctx.spectra.psd[i])
        if c not in state.noise and lo < MAX_NOISE_DENSITY ** 2:
            out[i] = np.geomspace(lo, MAX_NOISE_DENSITY ** 2, CUTOFF_FLOOR_POINTS)
    return out


def cutoff_chi2(ctx: Context, state: ModelState, f_cut, slopes, floors=None):
    """Road level and chi-square for the road cut at ``f_cut`` [Hz] with roll-off ``slopes``
    Δw [-] (equal-length arrays; one batched evaluation, :meth:`Context.chi2_level_batch`),
    with a plausible sensor floor per channel profiled out if ``floors`` (:func:`sensor_floors`)."""
    v = state.speed_m_s
    roads = [state.with_(lambda_min_m=float(v / fc), cutoff_slope=float(dw)) for fc, dw in zip(f_cut, slopes)]
    return ctx.chi2_level_batch(state, ctx.unit_batch(state, roads=roads), floors=floors)


def _memo(ctx: Context, name: str, state: ModelState, make):
    """``make()`` once per (name, state) on this context: the cut-off and tire-enveloping
    causes of one round share their scans (the state object is the round's)."""
    key = (name, id(state))
    hit = ctx.memo.get(key)
    if hit is None or hit[0] is not state:
        hit = ctx.memo[key] = (state, make())
    return hit[1]


def _cutoff_scan(ctx: Context, state: ModelState) -> tuple:
    """The coarse cut-off scan: ``(grid (nf,), fc, dw, chi (nf·n_slopes,), floors)``, f_c
    log-spaced from ``v/CUTOFF_LAMBDA_MAX_M`` to 1.5× the band top jointly with
    :data:`CUTOFF_SLOPES`, sensor floors profiled out."""
    def make():
        grid = np.geomspace(state.speed_m_s / CUTOFF_LAMBDA_MAX_M, 1.5 * float(ctx.f[-1]), CUTOFF_GRID_POINTS)
        fc = np.repeat(grid, len(CUTOFF_SLOPES))
        dw = np.tile(np.asarray(CUTOFF_SLOPES), grid.size)
        floors = sensor_floors(ctx, state)
        return grid, fc, dw, cutoff_chi2(ctx, state, fc, dw, floors)[1], floors
    return _memo(ctx, "cutoff_scan", state, make)


def _contact_patch(ctx: Context, state: ModelState) -> tuple:
    """``(candidate or None, its chi-square with sensor floors profiled out)`` of
    :func:`fit_contact_patch`, once per state."""
    def make():
        patch = fit_contact_patch(ctx, state)
        if patch is None:
            return None, np.inf
        floors = _cutoff_scan(ctx, state)[4]
        return patch, float(ctx.chi2_level_batch(patch.state, ctx.unit_batch(patch.state), floors=floors)[1][0])
    return _memo(ctx, "contact_patch", state, make)


def fit_road_cutoff(ctx: Context, state: ModelState) -> Candidate | None:
    """The road's short-wavelength end where the data show it, shorter or longer than the model's λ_min.

    The road follows ISO 8608 (paper Eq. 2) well below the cut-off frequency ``f_c = v/λ_c``
    and falls faster by ``(f/f_c)^(−Δw)`` well above it: ``× (1 + (f/f_c)²)^(−Δw/2)``
    (:func:`~freqscoot.diagnosis.expected.rolloff_factor`, a smoothly broken power law, the
    two-slope form of measured road spectra; ``Δw = ∞`` is the paper's hard cut at λ_min,
    Section 4). ``f_c`` is scanned on both sides of the model's ``v/λ_min``, from
    ``v/CUTOFF_LAMBDA_MAX_M`` to 1.5× the band top, jointly with Δw over
    :data:`CUTOFF_SLOPES`, in batched evaluations (road level fitted per member), then refined
    around the best. The shape is chosen with a plausible white sensor floor per channel
    profiled out (:func:`sensor_floors`; the candidate itself carries no floor): above a
    road's end the data often sit at the sensor's floor, and without it the best roll-off
    would be the one that imitates the floor. A cut-off inside the band is kept only where it beats the road running
    through the band (the best break beyond the band top) by ``2·ln n_eff``, the information
    criterion's price of its two parameters; a best break on the scan's lower edge is not
    accepted (as the calibrations' range edges): the road is then taken to run through the band.

    **The cut-off the data show** is defined as the break ``f_c`` of the fitted roll-off: the
    corner frequency where its asymptotes, the ISO 8608 line below and the steeper power law
    above, meet (for a Butterworth-type knee ``1/(1 + (f/f_c)^{2m})`` the corner is also its
    −3 dB point; for a hard cut it is the cut). Not the −3 dB point of the fitted shape: with
    the log residual clipped at ±30 dB and the vehicle's own misfit beside the road's, a
    fitted shape's −3 dB point moves with the shape family (a Gaussian fitted to a
    fourth-order knee at 25-30 Hz over 1-100 Hz puts it 20-36 % high; a hard cut lands
    near the knee's −30 dB point). It is the finding's
    ``frequency_hz`` [Hz] where it lies inside the band. Where the fitted ``f_c`` lies at or
    above the band top, the data hold road content through the whole band and the cut-off
    does not show; ``frequency_hz`` is then the model's ``v/λ_min``, above which the data
    hold road content the model lacks. The model's cut-off is in the evidence as
    ``model_cutoff_hz``, the fitted one as ``data_cutoff_hz`` [Hz] (None: above the band).
    Two parameters (f_c and Δw) with the cut-off in the band; one (λ_min moved out of it) without.
    """
    v = state.speed_m_s
    f_model = v / state.lambda_min_m
    f_top = float(ctx.f[-1])
    if v / CUTOFF_LAMBDA_MAX_M >= f_top:
        return None
    # The road's shape is chosen with a plausible sensor floor per channel profiled out, so the
    # roll-off is not bent to imitate a floor that the model lacks (sensor_noise's to claim).
    grid, fc, dw, chi, floors = _cutoff_scan(ctx, state)
    # A cut-off inside the band must beat the road running through the band (the best
    # cut-off beyond the top) by the information criterion's price of its two parameters.
    beyond = fc >= f_top
    inside = ~beyond & (chi < np.min(chi[beyond]) - 2.0 * np.log(ctx.n_eff))
    i = int(np.argmin(np.where(inside, chi, np.inf))) if np.any(inside) else int(np.argmin(np.where(beyond, chi, np.inf)))
    f_fit = float(fc[i])
    if inside[i]:
        j = int(np.searchsorted(grid, fc[i]))
        fine = np.geomspace(grid[max(j - 1, 0)], min(grid[min(j + 1, grid.size - 1)], f_top), CUTOFF_REFINE_POINTS)
        _, chi_f = cutoff_chi2(ctx, state, fine, np.full(fine.size, dw[i]), floors)
        if np.min(chi_f) < chi[i]:
            f_fit = float(fine[int(np.argmin(chi_f))])
        chi_in = min(float(chi[i]), float(np.min(chi_f)))
        if f_fit <= grid[0] * (1.0 + 1e-9) or _contact_patch(ctx, state)[1] <= chi_in:
            # Best on the scan's lower edge: the roll-off is not this form's (as the
            # calibrations' range edges). Or the tires' own contact patches (the model's
            # lengths, one scale fitted; freqscoot.enveloping) take the short wavelengths away as
            # well as the cut-off does, floors profiled alike: a real scooter's tires filter the
            # road from about v/(7 L) on (≈ 40 Hz at 23 km/h for 75 mm), and a road that "ends"
            # there is the tire's filter read as road. Either way the road is taken to run
            # through the band.
            i = int(np.argmin(np.where(beyond, chi, np.inf)))
            f_fit = float(fc[i])
    slope = float(dw[i])
    in_band = f_fit < f_top
    if not in_band and f_model >= f_top:
        return None                              # neither cut-off shows in the band
    new = ctx.fit_level(state.with_(lambda_min_m=v / f_fit, cutoff_slope=slope))
    above = ctx.f > min(f_model, f_fit)
    excess = float(np.mean(ctx.residual(state)[:, above]) * _DB) if np.any(above) else 0.0
    return Candidate("road_cutoff", "lambda_min", new,
                     {"lambda_min_m": v / f_fit, "model_lambda_min_m": state.lambda_min_m,
                      "cutoff_slope": slope if np.isfinite(slope) else None},
                     _helped(ctx, state, new) or ctx.channels, f_fit if in_band else f_model, 2 if in_band else 1,
                     {"model_cutoff_hz": f_model, "data_cutoff_hz": f_fit if in_band else None,
                      "cutoff_slope": slope if np.isfinite(slope) else None, "hard_cut": not np.isfinite(slope),
                      "excess_above_cutoff_db": excess})


def cutoff_above_band(finding: dict) -> bool:
    """Whether a finding (its JSON form) is a road cut-off the data do not show in the band
    (``data_cutoff_hz`` None): its ``frequency_hz`` is then the model's own cut-off
    (:func:`fit_road_cutoff`), above which the data hold road content, not the data's."""
    ev = finding.get("evidence", {})
    return finding["cause"] == "road_cutoff" and "data_cutoff_hz" in ev and ev["data_cutoff_hz"] is None


#: Contact-length scales [-] the physical patch fit scans (× the model's own lengths from its
#: static deflections): 0.5-2, the spread of tire contact lengths at a given load between a
#: hard and a soft tire (assumption: the model's lengths are right to a factor 2).
PATCH_SCALES = np.geomspace(0.5, 2.0, 41)
#: Shortest wavelength [m] of the road under the physical patch filter (numerical only: the
#: patch attenuates shorter ones; freqscoot.enveloping, #11), and at least 1.5× above the band.
PATCH_LAMBDA_MIN_M = 0.02


def patch_lobes_in_band(ctx: Context, state: ModelState) -> bool:
    """Whether the first zero of the longer tire's contact-patch filter (model lengths, the
    state's speed) lies inside the band: above it the filter has side lobes and zeros that
    only the physical patch describes (:func:`fit_contact_patch`)."""
    from ...enveloping import first_zero_n, pressure_of, wheel_lengths
    from ...model.assembly import static_state

    flat = ctx.flat(state.config)
    L = max(float(x) for x in wheel_lengths(flat, static_state(flat)))
    return bool(first_zero_n(L, pressure_of(flat)) * state.speed_m_s < ctx.f[-1])


def fit_contact_patch(ctx: Context, state: ModelState) -> Candidate | None:
    """Each tire's own contact-patch average (freqscoot.enveloping, parabolic pressure by
    default) in place of the Gaussian filter or the numerical cut-off, lengths scaled by one
    factor from the model's static deflections (scan of :data:`PATCH_SCALES` in one batch,
    parabolic refinement in log scale)."""
    from ...enveloping import wheel_lengths
    from ...model.assembly import static_state

    cfg = state.config
    if ctx.flat(cfg).get("short_wavelength") != "enveloping":
        cfg = cfg.replace(short_wavelength="enveloping")
    lam = min(state.lambda_min_m, PATCH_LAMBDA_MIN_M, state.speed_m_s / (1.5 * ctx.f[-1]))
    base = state.with_(config=cfg, lambda_min_m=lam, envelope_m=0.0)
    grid = float(ctx.flat(cfg).get("enveloping_scale", 1.0)) * PATCH_SCALES
    _, chi = ctx.chi2_level_batch(base, ctx.unit_batch(base, {"enveloping_scale": grid}))
    k = int(np.argmin(chi))
    if k in (0, grid.size - 1):
        return None                       # at the edge of the plausible lengths
    x, y = np.log(grid[k - 1:k + 2]), chi[k - 1:k + 2]
    curv = y[0] - 2 * y[1] + y[2]
    scale = float(np.exp(x[1] - 0.25 * (x[2] - x[0]) * (y[2] - y[0]) / curv)) if curv > 0 else float(grid[k])
    new = ctx.fit_level(base.with_(config=cfg.replace(enveloping_scale=scale)))
    flat = ctx.flat(new.config)
    Lf, Lr = wheel_lengths(flat, static_state(flat))
    return Candidate("tire_enveloping", "contact_patch", new,
                     {"enveloping_scale": scale, "contact_length_front_m": float(Lf), "contact_length_rear_m": float(Lr)},
                     _helped(ctx, state, new) or ctx.channels, None, 1,
                     {"pressure": flat.get("enveloping_pressure", "parabolic"), "lambda_min_m": lam,
                      "scales_scanned": [float(grid[0]), float(grid[-1])]})


def fit_tire_enveloping(ctx: Context, state: ModelState) -> Candidate | None:
    """The tire filters the short wavelengths: a Gaussian contact-patch filter
    ``exp(−(2π n a)²)`` on the road PSD, a [m] — or, where the patch's first zero lies in the
    band (slow runs: 23 km/h puts it above 100 Hz, 6 km/h near 30 Hz), the better of that and
    each tire's physical patch average (:func:`fit_contact_patch`), whose side lobes the
    Gaussian lacks and a resonance test would read as peaks (test-bench runs at 6 km/h on a
    class A road: false modes in 10 of 20 clean runs with the Gaussian, 0 of 20 with the
    patch), and where it beats a road cut-off with a sensor floor profiled out of both. At
    road speeds the physical patch is not offered: it fits the bench's roll-off
    better there too, but its cleaner residual lets the bench rider's secondary resonances
    pass the mode test (false modes in 6 of 20 clean runs against 1 of 20)."""
    gauss = _fit_gaussian_patch(ctx, state)
    if not patch_lobes_in_band(ctx, state):
        return gauss
    patch, chi_patch = _contact_patch(ctx, state)
    if patch is not None:
        # The patch and a road cut-off both take short-wavelength content away; above a road's
        # end the data sit at the sensor's floor, which the patch's lobes imitate. Offered only
        # where, with a plausible floor profiled out of both (:func:`sensor_floors`), it
        # explains the data better than the best hard cut-off (own-model runs with a cut road:
        # the cut-off; test-bench runs, whose tires have patches: the patch).
        # The comparison is with the paper's hard cut (Δw = ∞): a patch is a hard cut's
        # alternative with lobes; a smooth roll-off imitates a patch's envelope too well.
        _, _, dw, chi_cut, _ = _cutoff_scan(ctx, state)
        if np.min(chi_cut[np.isinf(dw)]) <= chi_patch:
            patch = None
    cands = [c for c in (gauss, patch) if c is not None]
    return min(cands, key=lambda c: ctx.chi2(c.state)) if cands else None


def _fit_gaussian_patch(ctx: Context, state: ModelState) -> Candidate | None:
    """Gaussian contact-patch filter ``exp(−(2π n a)²)`` on the road PSD, a [m]."""
    a = _road_shape_scan(ctx, state, "envelope_m", np.linspace(0.0, 0.08, 41))
    if a <= 0:
        return None
    new = ctx.fit_level(state.with_(envelope_m=a))
    f3 = state.speed_m_s * np.sqrt(np.log(2.0)) / (2 * np.pi * a)
    r = ctx.residual(state).mean(axis=0) * _DB
    hi = ctx.f > 0.5 * ctx.f[-1]
    return Candidate("tire_enveloping", "contact_patch_filter", new, {"patch_sigma_m": a},
                     ctx.channels, None, 1,
                     {"minus_3db_frequency_hz": float(f3), "residual_upper_half_band_db": float(r[hi].mean())})
