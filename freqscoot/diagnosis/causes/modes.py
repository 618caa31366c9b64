"""A resonance the model lacks (``unmodelled_mode``): an added base-excited modal DOF.

Detector: a resonance-shaped peak in the residual, narrow against its local continuum
(matched filter, :mod:`freqscoot.diagnosis.resonance`), significant at the cause's
Bonferroni share of the family-wise false-alarm rate over channels × templates
(:mod:`freqscoot.diagnosis.significance`), and not a shifted copy of a model mode: a
peak within ±10 % of a model mode (:data:`SAME_MODE`), or within ±30 % of one that the
data lacks (significant dip at the model mode's own frequency and damping), is that
mode's stiffness/damping mismatch. After calibrations the peak must be significant
against both the calibrated model and the model as given (a calibration that moves a
model mode away from a peak of the data does not turn that peak into a new mode). Nor is a
peak tested on a channel where its half-power band holds a zero of the model's wheelbase filter
whose level the front-rear phase sets (:func:`phase_sensitive_bins`): a zero misplaced is no
resonance. The extension is fitted only on the channels where the peak is significant.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ...model.assembly import assemble
from ...model.modes import mode_list
from .. import resonance
from ..expected import AddedMode, ModelState
from ..road_level import Context
from ..significance import chi2_threshold, normal_threshold, per_test_alpha, quasi_dispersion
from .base import _DB, Candidate, batched_jacobian


#: Relative distance [-] within which a peak next to a model mode that the data lacks (a
#: significant dip at the model mode) is that mode shifted — a calibration difference —
#: and not an added mode: a stiffness factor 0.5-2 moves a mode by up to ~30 %
#: (f ∝ √k with a partial strain-energy share).
SHIFTED_COPY = 0.30
#: Relative distance [-] within which a peak is the model's own mode, whatever the data
#: show at the model mode: its height and width are that mode's damping, its place its
#: stiffness (calibration causes), not a mode the model lacks. 10 %: a stiffness factor
#: of ±20 % moves a mode holding its strain energy by ±10 % (f ∝ √k).
SAME_MODE = 0.10
#: Model parameters whose local effect on the spectrum is continuum to the peak test (a
#: peak that a small change of a model mode explains is that mode's mismatch): both
#: tires' stiffness and damping.
CALIBRATION_PATHS = ("tires.stiffness_scale_front", "tires.stiffness_scale_rear", "tires.damping_front_Ns_m",
                     "tires.damping_rear_Ns_m")
#: One-sided family-wise level of the dip test [-] over model modes × channels: a model mode
#: is "missing" from the data if its template's z is below the Bonferroni point of 5 %
#: (per test at 5 %, four channels × five modes would call some mode missing in most runs).
DIP_ALPHA = 0.05
#: Plausible damping ratio [-] of an added structural mode (resonance.ZETAS' source; the
#: upper end doubles the widest template): outside it the peak is not accepted as a mode.
ZETA_RANGE = (0.005, 0.08)
#: Upper end [-] of the damping ratio a resonance is refitted with to tell whether the data
#: want one wider than ``ZETA_RANGE``: 0.5, a heavily damped response far wider than any
#: structural mode (the test needs only the wider optimum, not its exact value).
ZETA_WIDE = 0.5
#: Level [-] of that test, per fitted peak: a mode at the range's end is declined for
#: wanting to be wider in at most 5 % of the cases where it is not.
WIDER_ALPHA = 0.05
#: Coherence ρ [-] of the front and rear inputs in the model a peak must also stand against
#: (:func:`~freqscoot.diagnosis.expected.wheelbase_mixture`): the delayed sum averaged over a
#: front-rear phase uncertainty of σ_φ = √(−2 ln ρ) = 0.46 rad, so the model's wheelbase zeros
#: are filled to at least 1 − ρ = −10 dB of the incoherent sum. Where the front and rear paths
#: nearly cancel at a channel (the deck near the pitch node, the handlebar at 40-55 Hz: −16 to
#: −37 dB in the paper case), the model's level there is set by their phase, which a scooter
#: that is not the model has otherwise: a wheel-hop mode 15 % lower, 17.8 Hz at ζ 0.20 against
#: the model's 21 Hz at 0.12, turns the front path by 0.67 rad at 16 Hz (assumption: a real
#: scooter's wheel-hop modes lie within the diagnosis's calibration ranges of the model's, so its
#: phase differs by that order; 0.46 rad is the smaller, conservative figure). A zero of the model
#: misplaced by it leaves a narrow peak in the residual that is no resonance of the data (clean
#: test-bench runs at 18 km/h: the deck at 16.3-16.9 Hz in 3 of 20, at the model's −16 dB zero at
#: 16.1 Hz, the data's zero at 14.2 Hz).
WHEELBASE_COHERENCE = 0.9
#: Change [dB] of the model's level under that phase uncertainty above which a bin is the model's
#: zero rather than evidence (:func:`phase_sensitive_bins`): the 3 dB a finding must be worth (the
#: gain criterion, issue #8 item 5). A peak found where the model's own level is uncertain by more
#: cannot be told from the zero misplaced; a shallower zero is kept (own-model ride, 15 km/h: a
#: 66 Hz handlebar mode on the model's zero at 65.4 Hz, which the phase moves by 2.3 dB). The cost,
#: on data the model made, where its zeros are exact: own-model seed 4's 40.5 Hz handlebar mode, on
#: a zero the phase moves by 3.1 dB, is no longer named (10 seeds: 8/10 -> 7/10).
PHASE_SENSITIVE_DB = 3.0


def _peak_statistic(ctx: Context, state: ModelState) -> tuple:
    """``(f0s, zetas, z (templates, channels), r)`` of the resonance templates on the residual of
    ``state``: the wheelbase ripple removed over the band (at the logged delay and at the
    one the residual holds most), the channels' common part removed, and the model's own
    tire calibration as continuum (:mod:`freqscoot.diagnosis.resonance`); ``r`` is the
    residual with the ripple removed and the channels' common part kept (a model mode
    missing from the data is missing on most channels alike)."""
    tau0 = float(state.config["wheelbase_m"]) / state.speed_m_s
    r0 = ctx.residual(state)
    r = resonance.remove_ripple(ctx, r0, (tau0, resonance.ripple_delay(ctx, r0, tau0)))
    J = resonance.calibration_jacobian(ctx, state, CALIBRATION_PATHS)
    r_all = r
    if len(ctx.channels) >= 3:
        # The road's spectrum multiplies every channel's PSD alike, so a misfit of its shape
        # (contact-patch filter, cut-off, slope) is common to all channels in the log
        # residual; a mode moves channels by different amounts. Only the channel-specific
        # part (residual less its median over channels) is evidence of a mode.
        r = r - np.median(r, axis=0, keepdims=True)
        J = J - np.median(J, axis=1, keepdims=True)
    return resonance.scan(ctx, r, J) + (r_all,)


def patch_zeros_hz(f, flat, speed_m_s: float) -> np.ndarray:
    """Frequencies [Hz] of the grid ``f`` [Hz] where either tire's contact-patch filter of the
    configuration ``flat`` (a flat mapping) is zero at ``speed_m_s`` [m/s]: where its signed
    gain (:func:`freqscoot.enveloping.patch_gain`, n = f/v) changes sign between neighbouring
    bins. Empty unless ``short_wavelength = "enveloping"`` (the physical patch)."""
    from ...enveloping import patch_gain, pressure_of, wheel_lengths
    from ...model.assembly import static_state

    if flat.get("short_wavelength") != "enveloping":
        return np.empty(0)
    f = np.asarray(f, dtype=float)
    out = []
    for L in wheel_lengths(flat, static_state(flat)):
        g = patch_gain(f / speed_m_s, float(L), pressure_of(flat))
        out.append(f[np.nonzero(np.signbit(g[1:]) != np.signbit(g[:-1]))[0]])
    return np.concatenate(out)


def phase_sensitive_bins(ctx: Context, state: ModelState) -> np.ndarray:
    """(n_channels, nb) bool: the bins where the model's level depends on the front-rear phase by
    more than ``PHASE_SENSITIVE_DB``: ``|10·log10(S_ρ/S)|`` above it, ``S_ρ`` the model (Welch-smoothed,
    unit road) with the front and rear inputs of coherence ``WHEELBASE_COHERENCE``
    (:func:`~freqscoot.diagnosis.expected.wheelbase_mixture`). With ρ = 0.9 and 3 dB that is where the
    delayed sum lies more than about 10 dB below the incoherent one: ``ρ + (1 − ρ)/q = 2`` at q = −10.4 dB."""
    S = ctx.broadband_unit(state)
    S_rho = ctx.broadband_unit(state.with_(wheelbase_coherence=WHEELBASE_COHERENCE))
    return np.abs(_DB * np.log(np.maximum(S_rho, 1e-300) / np.maximum(S, 1e-300))) > PHASE_SENSITIVE_DB


def _at_wheelbase_zero(ctx: Context, f0s, zetas, states) -> np.ndarray:
    """(templates, channels) bool: the template's half-power band ``f₀(1 ± ζ)`` (at least ±1 bin)
    holds a :func:`phase_sensitive_bins` bin of the channel under any of ``states``. There the
    residual's shape is the model's zero, placed by a phase the data need not share, as much as
    the data's: a misplaced zero leaves a narrow peak that is no resonance (``WHEELBASE_COHERENCE``)."""
    bad = np.zeros((len(ctx.channels), ctx.f.size), dtype=bool)
    for st in states:
        bad |= phase_sensitive_bins(ctx, st)
    # Per template, any bad bin in [f₀ − h, f₀ + h]: a cumulative count over the bins.
    cum = np.concatenate([np.zeros((bad.shape[0], 1)), np.cumsum(bad, axis=1)], axis=1)
    h = np.maximum(zetas * f0s, ctx.df)
    lo = np.searchsorted(ctx.f, f0s - h, side="left")
    hi = np.searchsorted(ctx.f, f0s + h, side="right")
    return (cum[:, hi] - cum[:, lo]).T > 0


def _in_band_modes(ctx: Context, cfg) -> list:
    """``[(f [Hz], ζ)]`` of the modes of ``cfg`` inside the band."""
    return [(m.frequency_hz, m.damping_ratio) for m in mode_list(assemble(cfg.flat())) if ctx.f[0] < m.frequency_hz < ctx.f[-1]]


def _own_modes(ctx: Context, state: ModelState) -> tuple[list, list]:
    """The model's in-band modes ``[(f [Hz], ζ)]`` as calibrated so far, and those together
    with the modes of the model as the user gave it."""
    base = ctx.base_config or state.config
    calibrated = _in_band_modes(ctx, state.config)
    return calibrated, calibrated + (_in_band_modes(ctx, base) if base is not state.config else [])


def _residual_peaks(ctx: Context, state: ModelState, n_max: int = 3) -> list[tuple]:
    """Significant resonance peaks in the residual (:mod:`freqscoot.diagnosis.resonance`).

    Returns up to ``n_max`` ``(f0 [Hz], ζ, channels, z per channel, threshold)``, strongest
    first, none within ±5 % of a stronger one, none a shifted copy of a model mode and none, on
    a channel, at a zero of the model's wheelbase filter there (:func:`_at_wheelbase_zero`).
    """
    f0s, zetas, z, r = _peak_statistic(ctx, state)
    if f0s.size == 0:
        return []
    thr = normal_threshold(per_test_alpha("unmodelled_mode", z.size))
    # Where the model's road ends in a hard cut (paper Section 4), its spectrum has an edge
    # there and nothing road-driven above it: a window reaching the cut sees a step, not a
    # peak (as a window truncated by the band edge would), and is not tested.
    half = np.maximum(resonance.WINDOW_HALF_WIDTH * zetas * f0s, 4 * ctx.df)
    f_cut = state.hard_cutoff_hz
    if f_cut is not None and f_cut < ctx.f[-1]:
        z = np.where((f0s + half >= f_cut)[:, None], -np.inf, z)
    # Likewise a window holding a zero of the model's contact-patch filter (slow runs, where
    # the physical patch's side lobes are in the band): the model's notch there, not a peak of
    # the data, shapes the residual (a lobe the bench's patch makes a little higher passed as
    # a 75 Hz mode on the rear hub of a quiet run, with a floor fitted into the notch).
    zeros = patch_zeros_hz(ctx.f, ctx.flat(state.config), state.speed_m_s)
    if zeros.size:
        near = np.any(np.abs(f0s[:, None] - zeros[None, :]) <= half[:, None], axis=1)
        z = np.where(near[:, None], -np.inf, z)
    if not np.any(z > thr):
        return []
    base = ctx.base_config or state.config
    if base is not state.config:
        # A peak must also stand against the model as the user gave it (same road, lines,
        # floors): a calibration move that opens a hole next to a mode of the data is that
        # mode's calibration, not a mode the model lacks.
        z = np.minimum(z, _peak_statistic(ctx, ctx.fit_level(state.with_(config=base)))[2])
    # A peak whose half-power band holds a bin where the model's level hangs on the front-rear
    # phase (a zero of its wheelbase filter) by more than PHASE_SENSITIVE_DB is not tested there.
    z = np.where(_at_wheelbase_zero(ctx, f0s, zetas, [state] + ([state.with_(config=base)] if base is not state.config
                                                                 else [])), -np.inf, z)
    if not np.any(z > thr):
        return []
    model_modes, own_modes = _own_modes(ctx, state)
    crit = -normal_threshold(DIP_ALPHA / max(1, len(model_modes) * len(ctx.channels)))
    # Missing: a significant dip on at least half the channels (a mode shows on most of
    # them; a dip on one channel is that channel's own content, e.g. the flank of a peak).
    missing = [fm for fm, zm in model_modes
               if np.sum(resonance.dip(ctx, r, fm, float(np.clip(zm, 0.01, 0.3))) < crit) >= max(1, len(ctx.channels) / 2)]
    # Narrow content that is phase-coherent is a line, not a mode: no peak within the
    # line kernel's main lobe (±2 bins) of a line the harmonic F-test detected or the
    # model already carries.
    line_hz = [d[2] for v in ctx.memo.values() if isinstance(v, dict) and "detected" in v for d in v["detected"]]
    if state.lines is not None:
        line_hz += [k * state.lines.fundamental_hz for k in state.lines.orders]
    best = np.max(z, axis=1)
    order = np.argsort(-best)
    out: list[tuple] = []
    for t in order:
        if best[t] <= thr:
            break
        f0 = float(f0s[t])
        if any(abs(f0 / g[0] - 1) <= 0.05 for g in out):
            continue
        if any(abs(f0 / fm - 1) <= SHIFTED_COPY for fm in missing):
            continue
        if any(abs(f0 / fm - 1) <= SAME_MODE for fm, _ in own_modes):
            continue
        if any(abs(f0 - fl) <= 2 * ctx.df + float(zetas[t]) * f0 for fl in line_hz):
            continue
        # Channels: significant at any template within ±5 % of f0.
        near = np.abs(f0s / f0 - 1) <= 0.05
        zc = np.max(z[near], axis=0)
        chans = tuple(c for c, x in zip(ctx.channels, zc) if x > thr)
        out.append((f0, float(zetas[t]), chans, {c: float(x) for c, x in zip(ctx.channels, zc)}, thr))
        if len(out) == n_max:
            break
    return out


def mode_fit_problem(ctx: Context, state: ModelState, f0: float, chans) -> tuple:
    """``(unpack, resids, lo, hi)`` of the added-mode fit at a peak ``f0`` [Hz] on ``chans``: the
    parameter vector x = (ln f_n, ln ζ, one participation per channel) to an :class:`AddedMode`,
    the batched weighted log residual of states with it added (road level refitted), and the
    bounds (f_n within ±10 % of ``f0``, ζ in ``ZETA_RANGE``, participations 0-2)."""
    sqrt_w = np.sqrt(ctx.weight)
    chans = tuple(chans)

    def unpack(x):
        return added_mode_of(x, chans)

    def resids(X):
        sts = ctx.fit_levels([state.with_(modes=state.modes + (unpack(x),)) for x in X], iterations=2)
        return np.stack([(sqrt_w * ctx.residual(st)).ravel() for st in sts])

    lo = np.r_[np.log(f0 / 1.10), np.log(ZETA_RANGE[0]), np.full(len(chans), 0.0)]
    hi = np.r_[np.log(f0 * 1.10), np.log(ZETA_RANGE[1]), np.full(len(chans), 2.0)]
    return unpack, resids, lo, hi


def wider_than_plausible(ctx: Context, state: ModelState, f0: float, chans, x) -> bool:
    """Whether the data prefer a resonance wider than ``ZETA_RANGE`` allows, significantly.

    Called when the bounded fit of :func:`mode_fit_problem` at ``f0`` [Hz] on ``chans`` ended at
    ``x`` with ζ on the range's upper end (its bound active): the fit is redone with ζ free up to
    ``ZETA_WIDE`` from there, and the two are compared by the quasi-likelihood ratio (Δχ² over the
    wider fit's residual dispersion, as the narrow causes' tests) against χ²₁ at ``WIDER_ALPHA``.
    A peak whose best resonance is significantly wider than a structural mode's is outside the
    cause's plausible range (issue #8 item 7: an extension outside it is not accepted as that
    cause) -- a broad misfit, left to the broad causes; a non-significant preference keeps the
    fit at the range's end.
    """
    unpack, resids, lo, hi = mode_fit_problem(ctx, state, f0, chans)
    mode = unpack(x)
    hi_w = hi.copy()
    hi_w[1] = np.log(ZETA_WIDE)
    fun, jac = batched_jacobian(lambda z: resids(z[None])[0], resids, lo, hi_w)
    wide = least_squares(fun, np.clip(x, lo + 1e-9, hi_w - 1e-9), jac=jac, bounds=(lo, hi_w), x_scale="jac",
                         max_nfev=60)
    chi_c = ctx.chi2(ctx.fit_level(state.with_(modes=state.modes + (mode,))))
    chi_w = ctx.chi2(ctx.fit_level(state.with_(modes=state.modes + (unpack(wide.x),))))
    return prefers_wider(chi_c, chi_w, unpack(wide.x).damping_ratio, ctx.n_eff, len(x))


def prefers_wider(chi_bounded: float, chi_wide: float, zeta_wide: float, n_eff: float, n_params: int) -> bool:
    """The decision of :func:`wider_than_plausible` (and of the rides' shared mode,
    :mod:`freqscoot.diagnosis.joint`): the fit with ζ free up to ``ZETA_WIDE`` ended wider than
    ``ZETA_RANGE`` (ζ ``zeta_wide`` [-]) and beats the bounded one by a quasi-likelihood ratio
    (Δχ² of the misfits ``chi_bounded``, ``chi_wide`` over the wider fit's residual dispersion
    with ``n_eff`` independent bins and ``n_params`` parameters) above χ²₁ at ``WIDER_ALPHA``."""
    lr = (chi_bounded - chi_wide) / quasi_dispersion(chi_wide, n_eff, n_params)
    # Only a wider optimum counts: a refit that walks back inside the range says the bound was not
    # what held the fit.
    return zeta_wide > ZETA_RANGE[1] and lr > chi2_threshold(1, WIDER_ALPHA)


def fit_unmodelled_mode(ctx: Context, state: ModelState) -> Candidate | None:
    """An added base-excited modal DOF at the channels that show a resonance the model lacks."""
    peaks = _residual_peaks(ctx, state)
    if not peaks:
        return None
    _, own = _own_modes(ctx, state)
    r0 = ctx.residual(state)
    best = None
    for f0, z_t, chans, zc, thr in peaks:
        i0 = int(np.argmin(np.abs(ctx.f - f0)))
        h = np.exp(np.clip(r0[[ctx.channels.index(c) for c in chans], i0], 0, None))
        # Two starts in ζ (light / moderate damping): from one start the trust region can
        # stall in the valley where a wider, detuned mode trades f_n against ζ.
        starts = [np.r_[np.log(f0), np.log(z0), np.clip(2 * z0 * np.sqrt(h), 0.05, 1.5)] for z0 in (0.02, 0.05)]
        sol = _fit_mode(ctx, state, f0, chans, starts)
        if sol is None:
            continue
        mode = added_mode_of(sol.x, chans)
        if sol.active_mask[1] > 0 and wider_than_plausible(ctx, state, f0, chans, sol.x):
            continue                  # a broad misfit there, not a structural mode (item 7)
        if any(abs(mode.frequency_hz / fm - 1) <= SAME_MODE for fm, _ in own):
            continue                  # the fit walked onto a model mode: that mode's mismatch
        if not ctx.f[0] < mode.frequency_hz < ctx.f[-1]:
            continue                  # a resonance beyond the band: the data cannot show it
        new = ctx.fit_level(state.with_(modes=state.modes + (mode,)))
        chi = ctx.chi2(new)
        if best is None or chi < best[0]:
            best = (chi, new, mode, chans, f0, zc, thr)
    if best is None:
        return None
    _, new, mode, chans, f0, zc, thr = best

    def refit(other: Context, st: ModelState) -> Candidate | None:
        # The split-half check asks whether the mode found on the record predicts half B. Half A
        # runs the detector afresh (a weak peak must be there too: a half's fewer degrees of
        # freedom lose weak true modes, and keep weak false ones out), and what it finds counts
        # only if it is this mode, within the ±10 % a fit may move: before, half A could offer
        # another peak, whose mode then "generalised" in the finding's place (own-model seed 2,
        # 30 s: a 64.9 Hz finding passed on a 75.0 Hz mode of half A).
        c = fit_unmodelled_mode(other, st)
        if c is None or abs(np.log(c.frequency_hz / mode.frequency_hz)) > np.log(1.10):
            return None
        return c

    return _candidate(new, mode, chans,
                      {"residual_peak_hz": f0, "peak_residual_db": float(_DB * np.max(r0[:, int(np.argmin(np.abs(ctx.f - f0)))])),
                       "peak_test": "resonance matched filter against a local quadratic continuum",
                       "peak_statistic": zc, "peak_threshold": thr}, refit)


def added_mode_of(x, chans) -> AddedMode:
    """The :class:`AddedMode` of a parameter vector x = (ln f_n, ln ζ, one participation per channel)."""
    return AddedMode(float(np.exp(x[0])), float(np.exp(x[1])), {c: float(x[2 + i]) for i, c in enumerate(chans)})


def frequency_on_bound(sol) -> bool:
    """Whether a bounded added-mode fit (a :func:`scipy.optimize.least_squares` result on x = (ln f_n,
    ln ζ, participations), as :func:`mode_fit_problem` sets it) ended with its frequency on a bound:
    the resonance fitted is then not the one its range was placed about but one placed to lean its
    flank on a misfit elsewhere (own-model seed 1: a 1.8 dB peak at 62.4 Hz fitted at 56.7 Hz, ζ on
    its bound, lifting a +23 dB excess at 37 Hz and opening a −18 dB hole where it sat). As a scan
    whose best is on its range's edge (``calibration.scan_parameter``), that is no estimate of a
    mode there. The rule of the single-run fit (:func:`_fit_mode`) and of the rides' shared one
    (:mod:`freqscoot.diagnosis.joint`)."""
    return bool(sol.active_mask[0] != 0)


def _fit_mode(ctx: Context, state: ModelState, f0: float, chans, starts):
    """The bounded least-squares fit of an added mode at ``f0`` [Hz] on ``chans``
    (:func:`mode_fit_problem`) from each start (the lowest cost kept), or None where it ends on
    its frequency bound (:func:`frequency_on_bound`)."""
    _, resids, lo, hi = mode_fit_problem(ctx, state, f0, chans)
    # The Jacobian's columns (f₀, ζ, participations) evaluated as one batch.
    fun, jac = batched_jacobian(lambda x: resids(x[None])[0], resids, lo, hi)
    sol = None
    for x0 in starts:
        s = least_squares(fun, np.clip(x0, lo + 1e-9, hi - 1e-9), jac=jac, bounds=(lo, hi), x_scale="jac",
                          max_nfev=60)
        if sol is None or s.cost < sol.cost:
            sol = s
    return None if frequency_on_bound(sol) else sol


def _candidate(state: ModelState, mode: AddedMode, chans, evidence: dict, refit=None) -> Candidate:
    return Candidate("unmodelled_mode", "added_mode", state,
                     {"frequency_hz": mode.frequency_hz, "damping_ratio": mode.damping_ratio,
                      "participation": dict(mode.participation)},
                     chans, mode.frequency_hz, 2 + len(chans), evidence, refit)
