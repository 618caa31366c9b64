"""Expected PSD of a ride at varying speed: the time-weighted mixture of steady-speed PSDs.

The road is stationary in distance (ISO 8608; paper Eq. 2). Over the time the ride spends
at speed ``v_k`` (share ``w_k``, Σ w_k = 1) the output is the steady-speed response, so the
expected PSD of the whole ride is

    S(f) = Σ_k w_k · |H(f; v_k)|² · G_d(f/v_k) / v_k,

with ``|H(f; v)|² = |H_f + H_r·e^{-j2πf p/v}|²`` the front+delayed-rear road response
(:func:`freqscoot.analysis.psd`). Each term carries its own cut-off ``v_k/λ_min`` and
wheelbase ripple ``v_k/p``, so a mixture has a soft cut-off where one mean speed would
put a hard one. Mean squares mix the same way, so RMS values, dynamic load coefficients
and exposures of a ride follow from the per-bin ones (:func:`mix_metrics`).

Bins ``(v_k, w_k)`` come from a speed trace (:func:`freqscoot.measured.speed.speed_bins`)
or a speed-profile file (:func:`read_speed_profile`).
"""

from __future__ import annotations

import numpy as np

from ..errors import FreqscootError

__all__ = ["check_speed_bins", "mix_over_speeds", "speed_mixture_psd", "read_speed_profile", "mix_metrics"]


def check_speed_bins(speeds_m_s, weights) -> tuple[np.ndarray, np.ndarray]:
    """Speeds [m/s] (> 0) and weights (>= 0, normalised to sum 1) as arrays, or a one-line error."""
    v = np.atleast_1d(np.asarray(speeds_m_s, dtype=float))
    w = np.atleast_1d(np.asarray(weights, dtype=float))
    if v.shape != w.shape or v.ndim != 1 or v.size == 0:
        raise FreqscootError("speed_bins", f"{v.shape} speeds, {w.shape} weights", "need one weight per speed")
    if not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise FreqscootError("speed_bins", v.tolist(), "speeds must be finite and > 0 m/s")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise FreqscootError("speed_bins", w.tolist(), "weights must be finite, >= 0 and not all zero")
    return v, w / w.sum()


def mix_over_speeds(term, speeds_m_s, weights):
    """``Σ_k w_k · term(v_k)`` over speed bins: the mixture of any steady-speed quantity.

    ``term(v)`` returns an array (any shape) for speed ``v`` [m/s]; e.g. the diagnosis's
    ``|h(f; v)|²·G(f; v)`` on its fine grid. Speeds and weights as for :func:`check_speed_bins`.
    """
    v, w = check_speed_bins(speeds_m_s, weights)
    total = None
    for vk, wk in zip(v, w):
        x = wk * np.asarray(term(float(vk)))
        total = x if total is None else total + x
    return total


def speed_mixture_psd(config, f, speeds_m_s, weights, *, road_class: str | None = None,
                      lambda_min_m: float | None = None, outputs=None):
    """Mixture PSD (module docstring) of ``outputs`` on ``f`` [Hz].

    Parameters
    ----------
    config : str, Path or Config
        The model case; its ``speed_kmh`` is replaced by each bin's speed.
    f : array_like
        Frequencies [Hz].
    speeds_m_s, weights : array_like, shape (K,)
        Bin speeds [m/s] and time shares [-].
    road_class, lambda_min_m, outputs
        As for :func:`freqscoot.analysis.psd`.

    Returns
    -------
    OutputPSD
        ``psd[name]`` the mixture [(unit)²/Hz]; ``road_psd`` the mixed road input
        ``Σ w_k G_d(f/v_k)/v_k`` [m²/Hz]; no cross spectra.
    """
    from ..analysis import OutputPSD, psd
    from ..config import load_config

    cfg = load_config(config)

    def steady(v):
        r = psd(cfg.replace(speed_kmh=v * 3.6), f, road_class=road_class, lambda_min_m=lambda_min_m, outputs=outputs)
        return np.vstack([r.road_psd] + [r.psd[o] for o in r.outputs])

    first = psd(cfg, f, road_class=road_class, lambda_min_m=lambda_min_m, outputs=outputs)
    mixed = mix_over_speeds(steady, speeds_m_s, weights)
    return OutputPSD(first.frequency_hz, {o: mixed[1 + i] for i, o in enumerate(first.outputs)}, first.units,
                     first.outputs, mixed[0], None)


def read_speed_profile(path) -> tuple[np.ndarray, np.ndarray]:
    """Bins ``(v_k [m/s], w_k)`` of a speed trace file (time + speed columns, as ``--speed``).

    Stretches below :data:`freqscoot.measured.speed.MIN_SPEED_KMH` are left out, as in a
    diagnosis; the trace is sampled at 10 Hz between its first and last fix.
    """
    from ..measured.speed import MIN_SPEED_KMH, read_speed_file, speed_bins

    try:
        prof = read_speed_file(path, relative=True)
    except FreqscootError as exc:
        # The reader names the diagnosis's option; here the file came with --speed-profile.
        if exc.field != "--speed":
            raise
        raise FreqscootError("--speed-profile", exc.value, exc.allowed) from None
    t = np.arange(prof.time_s[0], prof.time_s[-1], 0.1)
    v = prof.at(t if t.size else prof.time_s)
    moving = v[v >= MIN_SPEED_KMH / 3.6]
    if moving.size == 0:
        raise FreqscootError("--speed-profile", str(path), f"the trace never reaches {MIN_SPEED_KMH:g} km/h")
    return speed_bins(moving)


def mix_metrics(r: dict, weights, riding_time_h: float) -> dict:
    """Per-bin metrics of :func:`freqscoot.metrics.evaluate` (batch over speed bins) -> one ride.

    RMS values, DLCs and tire deflections mix as root of the weighted mean square; contact
    loss probabilities as the weighted mean (time share); A(8) and the comfort label are
    recomputed from the mixed weighted RMS (ISO 2631-1 / ISO 5349-1 are energy averages);
    mode frequencies do not depend on speed and are taken from the first bin.
    """
    from ..comfort import comfort_reaction, daily_exposure_a8

    w = np.asarray(weights, dtype=float)
    out = {}
    for k, x in r.items():
        if not isinstance(x, np.ndarray) or x.dtype.kind != "f" or x.shape != w.shape:
            out[k] = x[:1] if isinstance(x, np.ndarray) else x
        elif k.endswith(("rms", ".dlc", "deflection_rms_m")):
            out[k] = np.sqrt(np.array([np.sum(w * x ** 2)]))
        elif k.endswith("contact_loss_probability"):
            out[k] = np.array([np.sum(w * x)])
        else:
            out[k] = x[:1]
    out["valid"] = np.array([bool(np.all(r["valid"]))])
    out["invalid_reason"] = np.array(["; ".join(sorted({s for s in r["invalid_reason"] if s}))], dtype=object)
    out["deck.a8"] = daily_exposure_a8(out["deck.wk_rms"], riding_time_h)
    out["handlebar.a8"] = daily_exposure_a8(out["handlebar.wh_rms"], riding_time_h)
    out["deck.comfort"] = np.asarray(comfort_reaction(out["deck.wk_rms"]), dtype=object).reshape(-1)
    return out
