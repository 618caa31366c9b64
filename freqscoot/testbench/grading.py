"""Grading a diagnosis of a bench run against the bench's truth.

Only graders read :class:`~freqscoot.testbench.Truth`; the diagnosis gets the run. A
diagnosis is graded from its JSON dict (``Diagnosis.to_dict()`` or ``freqscoot diagnose
--json``), so any version of the diagnosis that keeps the JSON keys ``findings``
(``cause``, ``channels``, ``frequency_hz``, ``evidence``), ``extensions`` (``cause``,
``parameters``, ``gain_db``), ``error_db`` and ``gain_db`` can be graded.

What is graded
--------------
* per named effect: **hit** (a finding of that cause), the **frequency error**
  ``|f_found − f_true| / f_true`` where the effect has a frequency, the finding's channels
  against the truth's, and its gains;
* **false narrow findings**: findings of a narrow cause (:data:`~freqscoot.testbench.NARROW`)
  the run does not hold (``sensor_noise`` counts as false only where no floor was set, and
  not where its floors are the sensors' own background noise, :func:`floor_is_the_sensors`);
* **extra findings**: every finding whose cause the run does not hold as a named effect;
* **fitted parameters against the truth** (:func:`fitted_parameters`): stiffness and
  damping factors, speed, waviness, contact length, noise floors, cut-off, frequencies;
* the **gain** ``gain_db`` and the errors before/after.
"""

from __future__ import annotations

import numpy as np

from .bench import Truth
from .effects import NARROW

#: Causes that act on the road input all channels share: judged on the full-band gain.
ROAD_CAUSES = frozenset({"road_cutoff", "road_waviness", "tire_enveloping"})


def _truth_dict(truth) -> dict:
    return truth.to_dict() if isinstance(truth, Truth) else truth


#: Largest ratio [-] between a fitted floor's density and the sensor's true one at which a
#: ``sensor_noise`` finding on a run without the named effect is the sensor's own floor (the
#: bench's background noise, 20-80 µg/√Hz, which shows where the road input is low: slow,
#: smooth runs) rather than a false finding. Assumption: the level to within 6 dB in PSD.
FLOOR_AGREEMENT = 2.0


def floor_is_the_sensors(truth, diagnosis: dict) -> bool:
    """Whether the diagnosis's ``sensor_noise`` floors are the bench sensors' own: on every
    channel they name, density within :data:`FLOOR_AGREEMENT` of the true one (background
    noise, plus the named effect's where it is on)."""
    t = _truth_dict(truth)
    back = {e["cause"]: e for e in t["background"]}
    noise = dict(back["sensor_noise"]["parameters"]["noise_density_m_s2_rthz"])
    for e in t["named"]:
        if e["cause"] == "sensor_noise":
            for c in e["parameters"]["channels"]:
                noise[c] = float(np.hypot(noise[c], e["parameters"]["noise_density_m_s2_rthz"]))
    ext = next((e for e in diagnosis.get("extensions", []) if e["cause"] == "sensor_noise"), None)
    floors = (ext or {}).get("parameters", {}).get("floor_m2_s4_per_hz") or {}
    return bool(floors) and all(1.0 / FLOOR_AGREEMENT <= np.sqrt(v) / noise[c] <= FLOOR_AGREEMENT
                                for c, v in floors.items())


def fitted_parameters(truth, diagnosis: dict) -> list[dict]:
    """Fitted extension parameters next to the bench's true values.

    Returns rows ``{"cause", "parameter", "fitted", "true", "ratio"}`` (ratio fitted/true, or
    None) for every extension parameter the bench has a truth for: any calibration
    parameter (``tires.damping_front_Ns_m`` …, by name), ``speed_kmh`` (true speed),
    ``waviness`` (the high-n slope of the bench road), ``lambda_min_m`` (the road knee λ_c
    or, without a cut-off effect, None), ``cutoff_slope`` (the extra exponent Δw beyond it: 4
    for the bench's fourth-order knee), ``patch_sigma_m`` (against the Gaussian σ with the
    same second moment as the bench's parabolic averaging, ``a/√5``), ``floor_m2_s4_per_hz``
    per channel (against the channel's white density², the in-band PSD of the noise),
    ``frequency_hz`` of an added mode and ``fundamental_hz`` of lines.
    """
    t = _truth_dict(truth)
    cal = {c["parameter"]: c["bench_value"] for c in t["calibration"]}
    named = {e["cause"]: e for e in t["named"]}
    back = {e["cause"]: e for e in t["background"]}
    op = t["operating"]
    rows = []

    def add(cause, name, fitted, true):
        ratio = (float(fitted) / float(true)) if (fitted is not None and true not in (None, 0)) else None
        rows.append({"cause": cause, "parameter": name, "fitted": fitted, "true": true, "ratio": ratio})

    noise = dict(back["sensor_noise"]["parameters"]["noise_density_m_s2_rthz"])
    if "sensor_noise" in named:
        extra = named["sensor_noise"]["parameters"]
        for c in extra["channels"]:
            noise[c] = float(np.hypot(noise[c], extra["noise_density_m_s2_rthz"]))
    for ext in diagnosis.get("extensions", []):
        cause, par = ext["cause"], ext.get("parameters", {})
        for name, value in par.items():
            if name in cal and isinstance(value, (int, float)):
                add(cause, name, float(value), cal[name])
        if "speed_kmh" in par:
            add(cause, "speed_kmh", par["speed_kmh"], op["true_speed_kmh"])
        if "waviness" in par:
            w = named.get("road_waviness", {}).get("parameters", {}).get("waviness_high", 2.0)
            add(cause, "waviness", par["waviness"], w)
        if "lambda_min_m" in par:
            add(cause, "lambda_min_m", par["lambda_min_m"],
                named["road_cutoff"]["parameters"]["lambda_c_m"] if "road_cutoff" in named else None)
        if "cutoff_slope" in par:
            # The bench's knee 1/(1 + (n·λ_c)⁴) (simulate.road_spectrum) falls as an extra n⁻⁴
            # beyond λ_c: the split power law's Δw = 4 (None fitted: the hard cut, Δw = ∞).
            add(cause, "cutoff_slope", par["cutoff_slope"], 4.0 if "road_cutoff" in named else None)
        if "patch_sigma_m" in par:
            a = (named.get("tire_enveloping") or {}).get("parameters", {}).get("averaging_half_length_m") \
                or back["tire_enveloping"]["parameters"]["contact_half_length_m"]
            add(cause, "patch_sigma_m", par["patch_sigma_m"], float(np.mean(list(a.values()))) / np.sqrt(5.0))
        if isinstance(par.get("floor_m2_s4_per_hz"), dict):
            for c, v in par["floor_m2_s4_per_hz"].items():
                add(cause, f"floor_m2_s4_per_hz.{c}", v, noise.get(c, 0.0) ** 2)
        if cause == "unmodelled_mode" and "frequency_hz" in par:
            add(cause, "frequency_hz", par["frequency_hz"],
                named["unmodelled_mode"]["frequency_hz"] if "unmodelled_mode" in named else None)
        if "fundamental_hz" in par:
            pe = named.get("periodic_excitation")
            add(cause, "fundamental_hz", par["fundamental_hz"],
                pe["frequency_hz"] if pe else None)
    return rows


def grade(truth, diagnosis: dict) -> dict:
    """Grade one diagnosis JSON dict against a bench truth (module docstring).

    Returns
    -------
    dict
        ``named`` (one row per named effect: ``cause``, ``hit``, ``frequency_hz_true``,
        ``frequency_hz_found``, ``frequency_error`` [-], ``channels_true``, ``channels_found``,
        ``gain_db`` (the issue's figure: full band for road causes, the finding band
        otherwise), ``gain_db_extension``, ``size``, ``size_unit``, ``size_scale``),
        ``false_narrow`` (causes), ``false_narrow_at_background`` (those within 5 % of a background
        frequency such as the rider's pitch mode), ``extra_findings`` (causes), ``gain_db``,
        ``error_before_db``, ``error_after_db``, ``parameters`` (:func:`fitted_parameters`).
    """
    t = _truth_dict(truth)
    findings = diagnosis.get("findings", [])
    exts = {e["cause"]: e for e in diagnosis.get("extensions", [])}
    held = {e["cause"] for e in t["named"]}
    rows = []
    for e in t["named"]:
        f = next((g for g in findings if g["cause"] == e["cause"]), None)
        ferr = None
        if f is not None and e["frequency_hz"] and f.get("frequency_hz"):
            ferr = abs(f["frequency_hz"] - e["frequency_hz"]) / e["frequency_hz"]
        ev = (f or {}).get("evidence") or {}
        gain = diagnosis.get("gain_db") if e["cause"] in ROAD_CAUSES else ev.get("gain_db_finding_band")
        rows.append({"cause": e["cause"], "hit": f is not None, "frequency_hz_true": e["frequency_hz"],
                     "frequency_hz_found": (f or {}).get("frequency_hz"), "frequency_error": ferr,
                     "channels_true": list(e["channels"]), "channels_found": (f or {}).get("channels"),
                     "gain_db": gain if f is not None else None,
                     "gain_db_extension": exts.get(e["cause"], {}).get("gain_db"),
                     "size": e["size"], "size_unit": e["size_unit"], "size_scale": e["size_scale"]})
    # A floor at the sensors' true density is their own noise, there in every run: not false.
    own_floor = floor_is_the_sensors(t, diagnosis)
    false_narrow = [g["cause"] for g in findings if g["cause"] in NARROW and g["cause"] not in held
                    and not (g["cause"] == "sensor_noise" and own_floor)]
    # Narrow findings that sit within 5 % of a background frequency (the rider's pitch mode):
    # still false (the bench names what a run holds), but said, as the likely reason.
    bg = [e["frequency_hz"] for e in t["background"] if e["frequency_hz"]]
    at_bg = [g["cause"] for g in findings if g["cause"] in NARROW and g["cause"] not in held and g.get("frequency_hz")
             and any(abs(g["frequency_hz"] / b - 1) <= 0.05 for b in bg)]
    return {"named": rows, "false_narrow": false_narrow, "false_narrow_at_background": at_bg,
            "extra_findings": [g["cause"] for g in findings if g["cause"] not in held],
            "gain_db": diagnosis.get("gain_db"), "error_before_db": diagnosis.get("error_db", {}).get("before"),
            "error_after_db": diagnosis.get("error_db", {}).get("after"),
            "parameters": fitted_parameters(t, diagnosis)}
