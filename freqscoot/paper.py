"""What the paper reports, for checks and for the report's comparison tables.

All values from Asperti, Vignati, Braghin, Section 4 (Figures 4 and 5 and their text).
"""

from __future__ import annotations

#: Mode frequencies the paper states [Hz]. The pitch mode is visible in Figure 5 only.
PAPER_MODES = {
    "paper-2.5bar-23kmh": {"pitch": 4.5, "front_wheel": 21.0, "rear_wheel": 50.0},
    "paper-1.5bar-17kmh": {"pitch": 4.5, "front_wheel": 21.0, "rear_wheel": 45.0},
}

#: Wheelbase-filter frequency v/p the paper states [Hz] (Eq. 3: "about 8 Hz", "about 6 Hz").
PAPER_WHEELBASE_FILTER_HZ = {"paper-2.5bar-23kmh": 8.0, "paper-1.5bar-17kmh": 6.0}

#: Road-input cut-off the paper states [Hz]: at 23 km/h "at frequencies above 60 Hz the simulated
#: PSDs strongly deviate" (Figure 4, a lower bound), at 17 km/h "the numerical road input cut-off
#: frequency ... switches to about 50 Hz" (Figure 5). Not the model's own v/λ_min (63.9 and
#: 47.2 Hz with λ_min = 0.1 m), which the report compares with these.
PAPER_CUTOFF_HZ = {"paper-2.5bar-23kmh": 60.0, "paper-1.5bar-17kmh": 50.0}


def paper_case(cfg) -> str | None:
    """The paper case ``cfg`` is (its ``case`` key, e.g. ``"paper-2.5bar-23kmh"``), or None.

    Only a configuration with the shipped case's own parameters is that case: a design started
    from ``freqscoot config show CASE`` keeps the key, and once any parameter differs
    (:func:`freqscoot.config.differences_from_case`) its modes and cut-off are not the paper's to
    compare with."""
    from .config import differences_from_case

    name = cfg.get("case")
    return str(name) if name in PAPER_MODES and differences_from_case(cfg) == [] else None


def wheelbase_filter_hz(cfg) -> float:
    """Wheelbase-filter frequency ``f = v/p`` [Hz], paper Eq. 3."""
    return cfg["speed_kmh"] / 3.6 / cfg["wheelbase_m"]


def road_cutoff_hz(cfg, lambda_min_m: float | None = None) -> float:
    """Road-input cut-off ``f = v/λ_min`` [Hz] (paper Section 4)."""
    return cfg["speed_kmh"] / 3.6 / (lambda_min_m or cfg["lambda_min_m"])


def rear_wheel_gap(config, target_hz: float = 45.0) -> dict:
    """Why the 1.5 bar rear-wheel mode cannot reach the paper's ≈45 Hz on Table 1 data.

    Fits the rear tire stiffness that would put the ``rear_wheel`` mode at ``target_hz``
    (a scale on the Table 1 law), then inverts the law, ``k = sqrt(a1² + 4·a2·F)``
    (paper Eqs. 1-2 with δ eliminated), for the static rear load that would give that
    stiffness at the same pressure.

    Returns
    -------
    dict
        ``model_hz``, ``target_hz``, ``stiffness_model_n_m``, ``stiffness_needed_n_m``,
        ``load_model_n``, ``load_needed_n``, ``total_weight_n`` [Hz, N/m, N].
    """
    from .config import load_config
    from .model.assembly import assemble
    from .model.calibrate import calibrate, mode_frequencies

    cfg = load_config(config)
    st = assemble(cfg.flat()).static
    res = calibrate(cfg, {"rear_wheel": target_hz}, {"tires.stiffness_scale_rear": (0.2, 1.0)})
    k_needed = float(assemble(res.config.flat()).static.stiffness_rear_n_m)
    a1, a2 = float(st.a1_rear), float(st.a2_rear)          # N/mm, N/mm²
    k_mm = k_needed * 1e-3
    load_needed = (k_mm ** 2 - a1 ** 2) / (4 * a2)
    total = float(st.load_front_n + st.load_rear_n)
    return {"model_hz": mode_frequencies(cfg)["rear_wheel"], "target_hz": target_hz,
            "reached_hz": res.achieved["rear_wheel"],
            "stiffness_model_n_m": float(st.stiffness_rear_n_m), "stiffness_needed_n_m": k_needed,
            "load_model_n": float(st.load_rear_n), "load_needed_n": float(load_needed),
            "total_weight_n": total}
