"""Comfort and road-holding metrics from the direct PSDs, vectorised over configurations.

Comfort (rider interfaces: ``feet`` = deck or isolation plate, ``grip`` = handlebar or
sleeve): frequency-weighted RMS ``a_w = sqrt(∫|W(f)|² S(f) df)`` with ISO 2631-1 ``Wk`` at
the feet and ISO 5349-1 ``Wh`` at the grip, the ISO 2631-1 Annex C comfort label and the
daily exposure A(8) for a riding time against Directive 2002/44/EC.

Road holding (per tire): dynamic load coefficient ``DLC = σ_F / F_static``; the
probability of contact loss under the Gaussian assumption,
``P(F_static + F_dyn < 0) = Φ(−1/DLC) = ½·erfc(1/(√2·DLC))``; the RMS dynamic tire
deflection [m]; the static load [N] and static deflection (sag) [m] of each tire, from the
statics of the rigid frame on its two tires and the tire law (paper Eqs. 1-2), which set the
linearised stiffness ``k = a1 + 2·a2·δ`` every dynamic figure rests on.

:func:`evaluate` takes a base configuration and arrays of overrides (dotted paths) and
returns every metric as an array over the configurations, computed in batches with
stacked linear algebra (no Python loop over configurations). Points whose parameters
are physically invalid (outside the schema bounds, a tire unloaded, an unstable model)
are marked ``valid = False`` with NaN metrics and a reason, instead of aborting.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from scipy.special import erfc

from .comfort import comfort_reaction, daily_exposure_a8, weighting
from .config import OPTIONAL_SECTIONS, SCHEMA, Config, load_config, not_numeric_path
from .enveloping import model_of, wheel_gains, wheel_lengths
from .errors import MISSING, FreqscootError
from .model import tire
from .model.assembly import POINTS, assemble, options, static_state
from .model.response import modal_form, road_power
from .road import ROAD_CLASSES, class_gd_n0
from .spectra.direct import road_psd_at

#: Default metric grid: 512 log-spaced frequencies over 0.5-200 Hz [Hz]; log spacing
#: resolves the 4.5 Hz pitch peak (Δf ≈ 0.05 Hz there) and reaches past v/λ_min.
DEFAULT_METRIC_FREQUENCIES = np.geomspace(0.5, 200.0, 512)

#: Outputs the metrics need, in this order. Tire forces follow from the deflections,
#: ``F = (k + j2πf·c)·δ``, so they cost no output of their own.
METRIC_OUTPUTS = ("front_hub", "rear_hub", "feet", "grip", "tire_deflection_front", "tire_deflection_rear")


def trapezoid_weights(f) -> np.ndarray:
    """Weights w with ``Σ w·y = np.trapezoid(y, f)`` on the grid ``f`` [Hz]."""
    f = np.asarray(f, dtype=float)
    w = np.zeros_like(f)
    d = np.diff(f) / 2.0
    w[:-1] += d
    w[1:] += d
    return w

#: Scalar metrics returned by :func:`evaluate` (name -> unit).
METRICS = {
    "deck.wk_rms": "m/s²", "deck.rms": "m/s²", "deck.a8": "m/s²",
    "handlebar.wh_rms": "m/s²", "handlebar.rms": "m/s²", "handlebar.a8": "m/s²",
    "front_hub.rms": "m/s²", "rear_hub.rms": "m/s²",
    "front.dlc": "-", "front.contact_loss_probability": "-", "front.deflection_rms_m": "m",
    "rear.dlc": "-", "rear.contact_loss_probability": "-", "rear.deflection_rms_m": "m",
    "mode.pitch_hz": "Hz", "mode.front_wheel_hz": "Hz", "mode.rear_wheel_hz": "Hz",
    "mode.pitch_mac": "-", "mode.front_wheel_mac": "-", "mode.rear_wheel_mac": "-",
    "front.contact_length_m": "m", "rear.contact_length_m": "m",
    "front.static_load_n": "N", "rear.static_load_n": "N",
    "front.static_deflection_m": "m", "rear.static_deflection_m": "m",
}


_FEET = "at the rider's feet (the deck, or the isolation plate when [isolation_deck] is fitted)"
_GRIP = "at the rider's grip (the handlebar, or the grip sleeve when [isolation_handlebar] is fitted)"

#: What each of :data:`METRICS` measures, and where (a sweep's ``attrs["description"]``). ``deck.*`` and
#: ``handlebar.*`` are the rider's interfaces ``feet`` and ``grip``: with an isolation layer they
#: are not the frame's ``deck`` / ``handlebar`` outputs of :func:`freqscoot.psd` (nor the ``psd``
#: of ``evaluate(..., return_psd=True)``, which holds the frame points).
METRIC_DESCRIPTIONS = {
    "deck.wk_rms": f"ISO 2631-1 Wk-weighted RMS vertical acceleration {_FEET}",
    "deck.rms": f"unweighted RMS vertical acceleration {_FEET}",
    "deck.a8": "daily exposure A(8) of deck.wk_rms for the riding time (Directive 2002/44/EC, whole body)",
    "handlebar.wh_rms": f"ISO 5349-1 Wh-weighted RMS vertical acceleration {_GRIP}",
    "handlebar.rms": f"unweighted RMS vertical acceleration {_GRIP}",
    "handlebar.a8": "daily exposure A(8) of handlebar.wh_rms for the riding time (Directive 2002/44/EC, hand-arm)",
    "front_hub.rms": "unweighted RMS vertical acceleration of the front wheel hub",
    "rear_hub.rms": "unweighted RMS vertical acceleration of the rear wheel hub",
    "front.dlc": "front tire dynamic load coefficient sigma_F / F_static",
    "front.contact_loss_probability": "front tire contact-loss probability, Gaussian: erfc(1/(sqrt(2)·DLC))/2",
    "front.deflection_rms_m": "RMS dynamic deflection of the front tire",
    "rear.dlc": "rear tire dynamic load coefficient sigma_F / F_static",
    "rear.contact_loss_probability": "rear tire contact-loss probability, Gaussian: erfc(1/(sqrt(2)·DLC))/2",
    "rear.deflection_rms_m": "RMS dynamic deflection of the rear tire",
    "mode.pitch_hz": "frequency of the mode with the base design's pitch-mode shape",
    "mode.front_wheel_hz": "frequency of the mode with the base design's front-wheel-mode shape",
    "mode.rear_wheel_hz": "frequency of the mode with the base design's rear-wheel-mode shape",
    "mode.pitch_mac": "mass-weighted MAC of mode.pitch_hz's mode with the base design's pitch mode",
    "mode.front_wheel_mac": "mass-weighted MAC of mode.front_wheel_hz's mode with the base design's front-wheel mode",
    "mode.rear_wheel_mac": "mass-weighted MAC of mode.rear_wheel_hz's mode with the base design's rear-wheel mode",
    "front.contact_length_m": "front tire contact-patch length (tire enveloping; NaN on the cut-off road)",
    "rear.contact_length_m": "rear tire contact-patch length (tire enveloping; NaN on the cut-off road)",
    "front.static_load_n": "static radial load on the front tire (rigid frame on two tires: frame, rider and added masses)",
    "rear.static_load_n": "static radial load on the rear tire (rigid frame on two tires: frame, rider and added masses)",
    "front.static_deflection_m": "static deflection (sag) of the front tire under its load, on the tire law F = a1·δ + a2·δ² "
                                 "(paper Eq. 1)",
    "rear.static_deflection_m": "static deflection (sag) of the rear tire under its load, on the tire law F = a1·δ + a2·δ² "
                                "(paper Eq. 1)",
}


def contact_loss_probability(dlc):
    """Gaussian probability that the dynamic load exceeds the static load, ``½·erfc(1/(√2·DLC))`` [-]."""
    dlc = np.asarray(dlc, dtype=float)
    with np.errstate(divide="ignore"):
        return 0.5 * erfc(1.0 / (np.sqrt(2.0) * dlc))


def _batch_size(overrides: Mapping) -> int:
    sizes = {np.size(v) for v in overrides.values() if np.ndim(v) > 0}
    if len(sizes) > 1:
        raise FreqscootError("overrides", sorted(sizes), "all override arrays must have one length")
    return sizes.pop() if sizes else 1


def _shown(v):
    """An override value for a one-line message: a scalar, or the first values of an array."""
    a = np.asarray(v, dtype=object).ravel()
    if np.ndim(v) == 0:
        return a[0]
    return a[:3].tolist() + (["..."] if a.size > 3 else [])


def _validity(cfg: Config, overrides: Mapping, n: int):
    """Per-configuration validity from the schema bounds and the model's own constraints."""
    valid = np.ones(n, dtype=bool)
    reason = np.full(n, "", dtype=object)

    def mark(bad, why):
        new = bad & valid
        reason[new] = why
        valid[new] = False

    flat = cfg.flat()
    par = {}
    for path, v in overrides.items():
        if path == "road_class":
            continue
        if path not in SCHEMA:
            raise FreqscootError(path, _shown(v), not_numeric_path(path))
        try:
            x = np.broadcast_to(np.asarray(v, dtype=float), (n,))
        except (TypeError, ValueError):
            raise FreqscootError(path, _shown(v), f"must be numbers [{SCHEMA[path].unit}] (a scalar or an array "
                                                  "of one length for all overrides)") from None
        spec = SCHEMA[path]
        lo_ok = x > spec.lo if spec.lo_open else x >= spec.lo
        mark(~(np.isfinite(x) & lo_ok & (x <= spec.hi)),
             f"{path} outside {'(' if spec.lo_open else '['}{spec.lo:g}, {spec.hi:g}] {spec.unit}")
        par[path] = x
    full = {k: par.get(k, v) for k, v in flat.items()}
    for path, v in par.items():
        if path not in flat:
            full[path] = v
    for section, fields in OPTIONAL_SECTIONS.items():
        given = [fl for fl in fields if f"{section}.{fl}" in full]
        if given and len(given) < len(fields):
            missing = next(fl for fl in fields if fl not in given)
            raise FreqscootError(f"{section}.{missing}", MISSING,
                                 f"is required: the base configuration has no [{section}] section, so a sweep "
                                 f"over it must give all of {', '.join(fields)}")
    # At least one array of length n, so every chunk is a batch of models.
    full["speed_kmh"] = np.broadcast_to(np.asarray(full["speed_kmh"], dtype=float), (n,))
    for name in ("frame.deck_x_m", "frame.handlebar_x_m", "frame.cg_x_m"):
        mark(np.broadcast_to(full[name], (n,)) > np.broadcast_to(full["wheelbase_m"], (n,)),
             f"{name} beyond the wheelbase")
    if "lambda_min_m" in par or "lambda_max_m" in par:
        mark(np.broadcast_to(full["lambda_min_m"], (n,)) >= np.broadcast_to(full["lambda_max_m"], (n,)),
             "lambda_min_m >= lambda_max_m")
    rng = tire.pressure_range(full.get("tires.law"))
    if rng is not None and "tire_pressure_bar" in par:
        x = np.broadcast_to(full["tire_pressure_bar"], (n,))
        src = "paper Table 1" if not full.get("tires.law") else "[tires.law] pressure_bar"
        mark(~((x >= rng[0]) & (x <= rng[1])), f"tire_pressure_bar outside {src} [{rng[0]:g}, {rng[1]:g}] bar")
    unsprung = sum(np.broadcast_to(full.get(f"suspension_{e}.unsprung_mass_kg", 0.0), (n,)) for e in ("front", "rear"))
    mark(unsprung >= np.broadcast_to(full["frame.mass_kg"], (n,)), "unsprung mass >= frame.mass_kg")

    def substitute():
        """Invalid points get the base values so that the batch assembles; NaN later."""
        return {k: (np.where(valid, v, flat[k]) if k in par and k in flat else v) for k, v in full.items()}

    with np.errstate(all="ignore"):
        st = static_state(substitute(), check=False)
    # A tire carrying (almost) nothing has no defined linearisation: k → a1 at δ → 0.
    total = st.load_front_n + st.load_rear_n
    mark(~(np.broadcast_to(st.load_front_n / total, (n,)) > 1e-6), "front tire unloaded (static)")
    mark(~(np.broadcast_to(st.load_rear_n / total, (n,)) > 1e-6), "rear tire unloaded (static)")
    return valid, reason, substitute()


def _road_gd(cfg: Config, overrides: Mapping, n: int):
    if "road_class" not in overrides:
        return np.full(n, class_gd_n0(cfg["road_class"]))
    cls = np.broadcast_to(np.asarray(overrides["road_class"], dtype=object), (n,))
    bad = [c for c in cls if not (isinstance(c, str) and c.upper() in ROAD_CLASSES and len(c) == 1)]
    if bad:
        raise FreqscootError("road_class", bad[0], "must be one of A, B, C, D, E, F, G, H")
    return np.array([class_gd_n0(c) for c in cls])


#: Modes the metrics follow: metric name -> the base design's mode character.
FOLLOWED_MODES = {"mode.pitch_hz": "pitch", "mode.front_wheel_hz": "front_wheel", "mode.rear_wheel_hz": "rear_wheel"}


def reference_modes(cfg: Config) -> dict:
    """The base design's followed modes: metric name -> Mode (None if it has no such mode)."""
    from .model.modes import by_character, mode_list

    ms = by_character(mode_list(assemble(cfg.flat())))
    return {name: ms.get(ch) for name, ch in FOLLOWED_MODES.items()}


def _mode_frequencies(model, mf, reference: dict) -> dict:
    """Frequency [Hz] and MAC [-] of the mode that has each base mode's shape, per configuration.

    The variant's modes are matched to the base design's pitch, front- and rear-wheel modes
    by the mass-weighted MAC on their common DOFs (optimal one-to-one assignment,
    :func:`freqscoot.model.matching.follow_modes`), so a column follows one physical mode
    through a veering instead of a frequency rank or a label.
    """
    from .model.matching import follow_modes, weighted_shape

    lam, V = mf.eigenvalues, mf.vectors                     # (B, 2n), (B, 2n, 2n)
    n = model.M.shape[-1]
    names = [k for k, m in reference.items() if m is not None]
    out = {k: np.nan for k in FOLLOWED_MODES}
    out.update({k.replace("_hz", "_mac"): np.nan for k in FOLLOWED_MODES})
    if not names:
        return out
    common = [d for d in model.dofs if d in reference[names[0]].shape]
    idx = [model.dofs.index(d) for d in common]
    ref = np.stack([weighted_shape(reference[k], common) for k in names])          # (r, n_c)
    m = np.sqrt(np.diagonal(model.M, axis1=-2, axis2=-1))[..., idx, None]
    shapes = m * V[..., :n, :][..., idx, :]                                         # (B, n_c, 2n)
    usable = lam.imag > 1e-9 * np.abs(lam)
    col, mac = follow_modes(ref, shapes, usable)
    freq = np.take_along_axis(np.abs(lam) / (2 * np.pi), col, -1)
    for j, k in enumerate(names):
        out[k] = freq[..., j]
        out[k.replace("_hz", "_mac")] = mac[..., j]
    return out


def evaluate(base, overrides: Mapping | None = None, *, f=None, riding_time_h: float = 1.0,
             chunk: int = 64, return_psd: bool = False) -> dict:
    """Comfort, road-holding and modal metrics for a batch of configurations.

    Parameters
    ----------
    base : str, Path or Config
        Configuration whose parameters the overrides replace.
    overrides : mapping, optional
        Dotted path -> array (B,) or scalar; ``"road_class"`` takes an array of letters.
        All arrays must have one length B.
    f : array_like, optional
        Frequency grid [Hz] (default :data:`DEFAULT_METRIC_FREQUENCIES`).
    riding_time_h : float
        Daily riding time for A(8) [h].
    chunk : int
        Configurations per batched linear-algebra call. It bounds memory, and the default
        keeps the frequency sweep's temporaries (≈ 3 MB) near a core's L2 cache: 64 ran
        10-35 % faster than 128 here (``benchmarks/bench_sweeps.py --chunk N``).
    return_psd : bool
        Also return ``"psd"`` (B, 4, nf) float32 of the four frame points front hub, rear hub,
        deck, handlebar [(m/s²)²/Hz] and ``"frequency_hz"``. With an isolation layer the
        comfort metrics ``deck.*`` / ``handlebar.*`` are at the rider's feet / grip (the plate
        or sleeve, :data:`METRIC_DESCRIPTIONS`), not at these frame points.

    Returns
    -------
    dict
        :data:`METRICS` names -> float arrays (B,), ``"deck.comfort"`` -> labels (B,),
        ``"valid"`` (B,) bool and ``"invalid_reason"`` (B,) str.
    """
    cfg = load_config(base)
    overrides = dict(overrides or {})
    n = _batch_size(overrides)
    f = DEFAULT_METRIC_FREQUENCIES if f is None else np.asarray(f, dtype=float)
    valid, reason, par = _validity(cfg, overrides, n)
    gd = _road_gd(cfg, overrides, n)
    ref_modes = reference_modes(cfg)
    # Integration weights of the RMS values: plain, Wk-weighted, Wh-weighted (nf, 3).
    wq = trapezoid_weights(f)[:, None] * np.stack([np.ones_like(f), np.abs(weighting("Wk", f)) ** 2,
                                                    np.abs(weighting("Wh", f)) ** 2], axis=-1)
    omega2 = (2 * np.pi * f) ** 2
    out = {k: np.full(n, np.nan) for k in METRICS}
    # np.empty: every row is written below (invalid ones set to NaN at the end); filling
    # 16 kB per configuration up front costs as much as computing it.
    # float32 like the sweep that computes them (PSDs to ~1e-3 at the deepest notches).
    psd_all = np.empty((n, 4, f.size), dtype=np.float32) if return_psd else None
    for lo in range(0, n, chunk):
        sl = slice(lo, min(n, lo + chunk))
        p = {k: (v[sl] if isinstance(v, np.ndarray) and v.shape == (n,) else v) for k, v in par.items()}
        model = assemble(p)
        mf = modal_form(model)
        stable = np.all(mf.eigenvalues.real < 0, axis=-1)
        # The point PSDs reuse the metric rows: hubs always, deck/handlebar unless an isolation
        # layer makes them differ from feet/grip.
        iso = {"deck": "isolation_deck", "handlebar": "isolation_handlebar"}
        extra = tuple(p_ for p_ in ("deck", "handlebar") if iso[p_] in options(p)) if return_psd else ()
        names = METRIC_OUTPUTS + extra
        idx = [model.outputs.index(o) for o in names]
        alias = {"front_hub": "front_hub", "rear_hub": "rear_hub", "deck": "feet", "handlebar": "grip"}
        psd_rows = [names.index(p_ if p_ in extra else alias[p_]) for p_ in POINTS]
        if psd_rows == list(range(psd_rows[0], psd_rows[0] + 4)):
            psd_rows = slice(psd_rows[0], psd_rows[0] + 4)             # a view, not a copy
        G = road_psd_at(f, model.speed_m_s, gd[sl], p["road_waviness"], p["lambda_min_m"], p["lambda_max_m"])
        # Single precision for the frequency sweep: the RMS values agree with double
        # precision to ~1e-6 (PSDs to ~1e-3 at the deepest wheelbase notches).
        gains = wheel_gains(p, model.static, f, model.speed_m_s, np.float32)  # tire enveloping, or None
        S = road_power(mf, f, model.delay_s, idx, np.float32, gains)       # |h|² (b, ny, nf) per m² of road
        GW = G[..., None] * wq                                             # (b, nf, 3)
        E = np.einsum("byf,bfk->byk", S[:, :6], GW.astype(np.float32), optimize=True).astype(float)
        kc = np.abs(model.element_k[..., :2, None]) ** 2 + omega2 * model.element_c[..., :2, None] ** 2  # (b, 2, nf)
        force_var = np.einsum("byf,byf,bf->by", S[:, 4:6], kc.astype(np.float32), GW[..., 0].astype(np.float32))
        rms = np.sqrt(E[..., 0])
        res = {
            "front_hub.rms": rms[:, 0], "rear_hub.rms": rms[:, 1], "deck.rms": rms[:, 2], "handlebar.rms": rms[:, 3],
            "deck.wk_rms": np.sqrt(E[:, 2, 1]), "handlebar.wh_rms": np.sqrt(E[:, 3, 2]),
            "front.dlc": np.sqrt(force_var[:, 0]) / model.static.load_front_n,
            "rear.dlc": np.sqrt(force_var[:, 1]) / model.static.load_rear_n,
            "front.deflection_rms_m": rms[:, 4], "rear.deflection_rms_m": rms[:, 5],
            "front.static_load_n": model.static.load_front_n, "rear.static_load_n": model.static.load_rear_n,
            "front.static_deflection_m": model.static.deflection_front_m,
            "rear.static_deflection_m": model.static.deflection_rear_m,
        }
        res.update(_mode_frequencies(model, mf, ref_modes))
        Lf, Lr = wheel_lengths(p, model.static) if model_of(p) == "enveloping" else (np.nan, np.nan)
        res["front.contact_length_m"], res["rear.contact_length_m"] = Lf, Lr
        bad = ~stable & valid[sl]
        reason[sl][bad] = "unstable model"
        valid[sl] &= stable
        for k, v in res.items():
            out[k][sl] = np.broadcast_to(v, (sl.stop - sl.start,))
        if return_psd:
            np.multiply(S[:, psd_rows], G[..., None, :].astype(np.float32), out=psd_all[sl])
    out["deck.a8"] = daily_exposure_a8(out["deck.wk_rms"], riding_time_h)
    out["handlebar.a8"] = daily_exposure_a8(out["handlebar.wh_rms"], riding_time_h)
    out["front.contact_loss_probability"] = contact_loss_probability(out["front.dlc"])
    out["rear.contact_loss_probability"] = contact_loss_probability(out["rear.dlc"])
    for k in METRICS:
        out[k] = np.where(valid, out[k], np.nan)
    labels = np.full(n, "", dtype=object)
    labels[valid] = np.asarray(comfort_reaction(out["deck.wk_rms"][valid]), dtype=object).reshape(-1)
    out["deck.comfort"] = labels
    out["valid"] = valid
    out["invalid_reason"] = reason
    if return_psd:
        psd_all[~valid] = np.nan
        out["psd"], out["frequency_hz"] = psd_all, f
    return out


def operating_point(config, result: dict | None = None) -> dict:
    """Where a configuration's metrics hold: speed, road, short-wavelength model.

    Keys: ``speed_kmh`` [km/h], ``road_class``, ``short_wavelength`` ("enveloping" or
    "cutoff"), ``lambda_min_m`` [m] (the road's cut-off, or under enveloping its numerical
    limit), ``metric_band_hz`` [Hz] (the band the RMS values integrate over: the frequencies of
    ``result`` if given, else :data:`DEFAULT_METRIC_FREQUENCIES`), and under enveloping
    ``enveloping_pressure`` and ``contact_length_front_m`` / ``contact_length_rear_m`` [m] (from
    ``result`` of :func:`evaluate` if given).
    """
    cfg = load_config(config)
    f = np.asarray(result["frequency_hz"]) if result is not None and "frequency_hz" in result \
        else DEFAULT_METRIC_FREQUENCIES
    op = {"speed_kmh": float(cfg["speed_kmh"]), "road_class": str(cfg["road_class"]).upper(),
          "short_wavelength": model_of(cfg), "lambda_min_m": float(cfg["lambda_min_m"]),
          "metric_band_hz": [float(f[0]), float(f[-1])]}
    if op["short_wavelength"] == "enveloping":
        from .enveloping import pressure_of

        r = evaluate(cfg) if result is None else result
        op.update(enveloping_pressure=pressure_of(cfg), contact_length_front_m=float(r["front.contact_length_m"][0]),
                  contact_length_rear_m=float(r["rear.contact_length_m"][0]))
    return op


def describe_operating_point(op: dict) -> str:
    """One line for tables and reports, e.g. ``23 km/h, class A road, road cut at λ_min = 0.1 m
    (no tire enveloping), RMS over 0.5-200 Hz``. On the cut-off road a cut above the band's
    top is said to be left out: the unweighted RMS values and the DLC then depend on the band,
    not on λ_min (below 0.032 m at 23 km/h)."""
    bins = op.get("speed_bins_kmh")
    # A speed profile's mixture is no steady speed: its mean and range (it read "16.4719 km/h").
    speed = (f"mean {op['speed_kmh']:.3g} km/h over {len(bins)} speed bins ({min(bins):.3g}-{max(bins):.3g} km/h)"
             if bins else f"{op['speed_kmh']:g} km/h")
    head = f"{speed}, class {op['road_class']} road, "
    lo, hi = op.get("metric_band_hz", (None, None))
    band = f", RMS over {lo:g}-{hi:g} Hz" if lo is not None else ""
    if op["short_wavelength"] == "cutoff":
        fc = (max(bins) if bins else op["speed_kmh"]) / 3.6 / op["lambda_min_m"]
        left = f" (road content from {hi:g} Hz to v/λ_min = {fc:.0f} Hz left out)" if hi is not None and fc > hi else ""
        return head + f"road cut at λ_min = {op['lambda_min_m']:g} m (no tire enveloping)" + band + left
    return head + (f"tire enveloping over {1e3 * op['contact_length_front_m']:.0f}/"
                   f"{1e3 * op['contact_length_rear_m']:.0f} mm (front/rear, {op['enveloping_pressure']} pressure; "
                   f"numerical λ_min = {op['lambda_min_m']:g} m)" + band)


#: Short-wavelength assumptions of ``freqscoot metrics --sensitivity``: name -> overrides.
#: Enveloping variants use a numerical λ_min of at most 0.02 m (well below the contact
#: length, where the answer no longer depends on it: tests/test_enveloping.py).
SENSITIVITY = {
    "enveloping": {"short_wavelength": "enveloping"},
    "enveloping, length x0.5": {"short_wavelength": "enveloping", "enveloping_scale": 0.5},
    "enveloping, length x1.5": {"short_wavelength": "enveloping", "enveloping_scale": 1.5},
    "enveloping, uniform pressure": {"short_wavelength": "enveloping", "enveloping_pressure": "uniform"},
    "cutoff, lambda_min 0.05 m": {"short_wavelength": "cutoff", "lambda_min_m": 0.05},
    "cutoff, lambda_min 0.1 m": {"short_wavelength": "cutoff", "lambda_min_m": 0.1},
    "cutoff, lambda_min 0.2 m": {"short_wavelength": "cutoff", "lambda_min_m": 0.2},
}


def sensitivity(config, *, riding_time_h: float = 1.0) -> dict:
    """Each metric under the short-wavelength assumptions of :data:`SENSITIVITY`.

    Returns
    -------
    dict
        ``{"base": {metric: value}, "operating_point": …, "variants": {name: {"operating_point": …,
        "metrics": {metric: value}, "change": {metric: relative change vs base [-]}}}}``; metrics are
        the non-modal :data:`METRICS` (the modes do not depend on the road).
    """
    cfg = load_config(config)
    names = [k for k in METRICS if not k.startswith("mode.") and "contact_length" not in k]

    def run(c):
        r = evaluate(c, riding_time_h=riding_time_h)
        if not r["valid"][0]:
            raise FreqscootError("config", str(config), f"is physically invalid: {r['invalid_reason'][0]}")
        return r, {k: float(r[k][0]) for k in names}

    r0, base = run(cfg)
    out = {"base": base, "operating_point": operating_point(cfg, r0), "variants": {}}
    for name, over in SENSITIVITY.items():
        over = dict(over)
        if over["short_wavelength"] == "enveloping":
            over.setdefault("lambda_min_m", min(float(cfg["lambda_min_m"]), 0.02))
        c = cfg.replace(**over)
        r, vals = run(c)
        with np.errstate(divide="ignore", invalid="ignore"):
            change = {k: (vals[k] / base[k] - 1.0) if base[k] != 0 else float("nan") for k in names}
        out["variants"][name] = {"operating_point": operating_point(c, r), "metrics": vals, "change": change}
    return out


def metrics_json(config, *, riding_time_h: float = 1.0, result: dict | None = None, speed_profile=None) -> dict:
    """The ``freqscoot metrics --json`` document of one configuration.

    ``result``: an :func:`evaluate` result of this configuration (first point), to reuse
    instead of evaluating again (the explorer evaluates PSDs and metrics in one call).
    ``speed_profile`` (speeds [m/s], time weights), if given, makes it the document of a
    ride at varying speed (:func:`freqscoot.spectra.speed_mixture.mix_metrics`).
    """
    from .comfort import exposure_assessment

    if speed_profile is not None:
        from .spectra.speed_mixture import check_speed_bins, mix_metrics
        v, w = check_speed_bins(*speed_profile)
        per_bin = evaluate(config, {"speed_kmh": v * 3.6}, riding_time_h=riding_time_h)
        bad = np.flatnonzero(~np.asarray(per_bin["valid"], dtype=bool))
        if bad.size:
            # A bin outside the model went on into the mixture as NaN and failed as "a_w = nan".
            raise FreqscootError("speed_profile", f"{v[bad[0]] * 3.6:g} km/h", "is a speed at which the model is "
                                 f"invalid: {per_bin['invalid_reason'][bad[0]]} ({bad.size} of {v.size} speed bins)")
        r = mix_metrics(per_bin, w, riding_time_h)
    else:
        r = evaluate(config, riding_time_h=riding_time_h) if result is None else result
    if not r["valid"][0]:
        raise FreqscootError("config", str(config), f"is physically invalid: {r['invalid_reason'][0]}")
    g = {k: float(v[0]) for k, v in r.items() if k in METRICS}
    wb = exposure_assessment(g["deck.a8"], "whole_body")
    ha = exposure_assessment(g["handlebar.a8"], "hand_arm")
    doc = {
        "deck": {"wk_rms": g["deck.wk_rms"], "comfort": str(r["deck.comfort"][0]), "rms": g["deck.rms"],
                 "a8": g["deck.a8"], "exposure": wb.status, "riding_time_h": riding_time_h},
        "handlebar": {"wh_rms": g["handlebar.wh_rms"], "rms": g["handlebar.rms"], "a8": g["handlebar.a8"],
                      "exposure": ha.status},
        "front": {"dlc": g["front.dlc"], "contact_loss_probability": g["front.contact_loss_probability"],
                  "deflection_rms_m": g["front.deflection_rms_m"], "hub_rms": g["front_hub.rms"],
                  "static_load_n": g["front.static_load_n"], "static_deflection_m": g["front.static_deflection_m"]},
        "rear": {"dlc": g["rear.dlc"], "contact_loss_probability": g["rear.contact_loss_probability"],
                 "deflection_rms_m": g["rear.deflection_rms_m"], "hub_rms": g["rear_hub.rms"],
                 "static_load_n": g["rear.static_load_n"], "static_deflection_m": g["rear.static_deflection_m"]},
        "modes_hz": {"pitch": g["mode.pitch_hz"], "front_wheel": g["mode.front_wheel_hz"],
                     "rear_wheel": g["mode.rear_wheel_hz"]},
        "operating_point": operating_point(config, r),
        "units": {"wk_rms": "m/s²", "wh_rms": "m/s²", "rms": "m/s²", "hub_rms": "m/s²", "a8": "m/s²",
                  "riding_time_h": "h", "dlc": "-", "contact_loss_probability": "-", "deflection_rms_m": "m",
                  "static_load_n": "N", "static_deflection_m": "m",
                  "modes_hz": "Hz", "speed_kmh": "km/h", "lambda_min_m": "m", "contact_length_front_m": "m",
                  "contact_length_rear_m": "m"},
    }
    if speed_profile is not None:
        doc["operating_point"].update(speed_kmh=float(np.sum(w * v) * 3.6),
                                      speed_bins_kmh=[float(x) for x in v * 3.6], speed_weights=[float(x) for x in w])
    return doc


#: Where :func:`time_domain_comfort` finds the rider's interfaces, and their weightings: in a
#: simulated run the feet and grip outputs (an isolation plate / grip sleeve when fitted), in a
#: measured run the deck and handlebar sensors (ISO 2631-1 Wk at the feet, ISO 5349-1 Wh at the hands).
COMFORT_CHANNELS = (("deck", "feet", "Wk"), ("handlebar", "grip", "Wh"))


def time_domain_comfort(run) -> dict:
    """VDV [m/s^1.75], crest factor [-] and weighted RMS [m/s²] of a simulated or measured run.

    Weights the feet with ``Wk`` and the grip with ``Wh`` (:func:`freqscoot.comfort.weight_signal`:
    the analog weighting applied in the frequency domain, at any sampling rate); ISO 2631-1
    clause 6.3 (VDV) and 6.2.1 (crest factor).

    ``run`` is a :class:`~freqscoot.simulation.SimulationResult` (``outputs["feet"]``,
    ``outputs["grip"]``) or a :class:`~freqscoot.measured.MeasuredRun` (channels ``deck`` and
    ``handlebar``, whichever it has; each gap-free segment is weighted on its own, since the samples
    do not join across a gap). Over segments the mean square is pooled, ``VDV = (Σ VDV_i⁴)^¼``
    (the fourth-power dose adds, ISO 2631-1 clause 6.3.2) and the crest factor is the largest peak
    over the pooled RMS: the statistics of the weighted segments end to end. Each segment's weighting starts from rest, as :func:`weight_signal` says.

    The figures cover the weighting's band up to the run's Nyquist frequency fs/2 only (at
    2 kHz, Wh's band above 1 kHz is not in the run; a 200 Hz phone holds Wh only to 100 Hz):
    see :func:`~freqscoot.comfort.weight_signal`.

    Returns
    -------
    dict
        ``{"deck": {...}, "handlebar": {...}}`` (a measured run: the locations it has), each
        ``{"weighted_rms", "vdv", "crest_factor"}``.
    """
    from .comfort import crest_factor, vdv, weight_signal

    fs_ = run.sample_rate_hz
    simulated = hasattr(run, "outputs")
    out = {}
    for key, point, name in COMFORT_CHANNELS:
        if simulated:
            pieces = [run.outputs[point]]
        elif key in run.channels:
            x = run.channels[key]
            pieces = [x[a:b] for a, b in run.segment_ranges]
        else:
            continue
        # The weighted segments end to end: the sample sums of the mean square and of a⁴ (VDV)
        # are then the pooled ones, and the peak the largest.
        xw = np.concatenate([weight_signal(x, fs_, name) for x in pieces])
        out[key] = {"weighted_rms": float(np.sqrt(np.mean(xw ** 2))), "vdv": float(vdv(xw, fs_)),
                    "crest_factor": float(crest_factor(xw))}
    return out
