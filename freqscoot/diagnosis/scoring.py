"""Grading diagnoses of synthetic runs against their hidden effects (tests and benchmark).

Only this module reads :attr:`SyntheticRun.truth`; the diagnosis never sees it.
"""

from __future__ import annotations

import numpy as np

from .diagnose import diagnose
from .generator import hidden_effect_run
from ..testbench.grading import floor_is_the_sensors
from .significance import NARROW_CAUSES, gain_criterion

#: Causes that change the road input every channel shares (its spectrum's level, slope or
#: extent). The finding band removes the shared road-level shift by construction, so for
#: these the issue's gain figure is the full-band ``gain_db``; for every other cause the
#: effect sits at some frequencies or channels and the figure is ``gain_db_finding_band``.
ROAD_CAUSES = frozenset({"road_cutoff", "road_waviness", "tire_enveloping"})


def issue_band_errors(cause: str, row: dict) -> dict:
    """The figures the issue's gain criterion is judged on, for one graded row (see ROAD_CAUSES):
    ``gain_db``, the errors before and after over the same band [dB], the Welch ``dof`` and
    the band's ``independent_bins``; ``criterion_met`` is
    :func:`~freqscoot.diagnosis.significance.gain_criterion` on them (issue #8 item 5)."""
    keys = (("gain_db", "error_before_db", "error_after_db", "independent_bins") if cause in ROAD_CAUSES else
            ("gain_db_finding_band", "finding_band_error_before_db", "finding_band_error_after_db",
             "finding_band_independent_bins"))
    out = dict(zip(("gain_db", "error_before_db", "error_after_db", "independent_bins"), (row.get(k) for k in keys)))
    out["dof"] = row.get("welch_dof")
    out["criterion_met"] = (out["dof"] is not None and out["independent_bins"] is not None and
                            gain_criterion(out["gain_db"], out["error_before_db"], out["error_after_db"], out["dof"],
                                           out["independent_bins"]))
    return out


def grade(truth: tuple, result: dict) -> list[dict]:
    """One row per hidden effect: hit, relative frequency error [-] (or None), gains [dB]."""
    rows = []
    by_cause = {f["cause"]: (f, e) for f, e in zip(result["findings"], result["extensions"])}
    for t in truth:
        f, e = by_cause.get(t["cause"], (None, None))
        ferr = None
        if f is not None and t.get("frequency_hz") and f["frequency_hz"]:
            ferr = abs(f["frequency_hz"] - t["frequency_hz"]) / t["frequency_hz"]
        rows.append({"cause": t["cause"], "hit": f is not None, "frequency_error": ferr,
                     "gain_db": e["gain_db"] if e else None,
                     "gain_db_affected_band": f["evidence"]["gain_db_affected_band"] if f else None,
                     "gain_db_finding_band": f["evidence"]["gain_db_finding_band"] if f else None,
                     "finding_band_error_before_db": f["evidence"]["finding_band_error_before_db"] if f else None,
                     "finding_band_error_after_db": f["evidence"]["finding_band_error_after_db"] if f else None,
                     "finding_band_independent_bins": f["evidence"]["finding_band_independent_bins"] if f else None,
                     "independent_bins": result.get("independent_bins"), "welch_dof": result.get("welch_dof"),
                     "error_before_db": result["error_db"]["before"], "error_after_db": result["error_db"]["after"],
                     "extra_findings": [g["cause"] for g in result["findings"] if g["cause"] not in
                                        {x["cause"] for x in truth}],
                     "extra_narrow_findings": [g["cause"] for g in result["findings"] if g["cause"] in NARROW_CAUSES
                                               and g["cause"] not in {x["cause"] for x in truth}]})
    return rows


def run_seed(seed: int, effects, **kw) -> tuple:
    """Generate, diagnose and grade one seed: (rows, result dict)."""
    sr = hidden_effect_run(seed, effects, **kw)
    res = diagnose(sr.run, sr.config).to_dict()
    return grade(sr.truth, res), res


def detection_table(causes, seeds, **kw) -> list[dict]:
    """Per cause: hit rate, median frequency error [%], median gains [dB] over ``seeds``;
    plus a ``none`` row whose hit rate is the fraction of clean runs with no finding."""
    table = []
    for cause in causes:
        rows = [run_seed(s, cause, **kw)[0][0] for s in seeds]
        fe = [r["frequency_error"] for r in rows if r["frequency_error"] is not None]
        g = [r["gain_db"] for r in rows if r["gain_db"] is not None]
        gl = [r["gain_db_affected_band"] for r in rows if r["gain_db_affected_band"] is not None]
        gf = [r["gain_db_finding_band"] for r in rows if r["gain_db_finding_band"] is not None]
        judged = [issue_band_errors(cause, r) for r in rows]
        gi = [j["gain_db"] for j in judged if j["gain_db"] is not None]
        ceil = [j["error_before_db"] for j in judged if j["error_before_db"] is not None]
        table.append({"cause": cause, "n": len(rows), "hit_rate": float(np.mean([r["hit"] for r in rows])),
                      "median_frequency_error_pct": 100 * float(np.median(fe)) if fe else None,
                      "median_gain_db": float(np.median(g)) if g else None,
                      "median_gain_db_affected_band": float(np.median(gl)) if gl else None,
                      "median_gain_db_finding_band": float(np.median(gf)) if gf else None,
                      "finding_band_3db": int(sum(x >= 3.0 for x in gf)),
                      "issue_gain_band": "full" if cause in ROAD_CAUSES else "finding",
                      "issue_gain_3db": int(sum(x >= 3.0 for x in gi)),
                      "ceiling_3db": int(sum(x >= 3.0 for x in ceil)),
                      "min_gain_db": float(np.min(g)) if g else None})
    clean = [run_seed(s, None, **kw)[1] for s in seeds]
    table.append({"cause": "none", "n": len(clean), "hit_rate": float(np.mean([not r["findings"] for r in clean])),
                  "median_frequency_error_pct": None, "median_gain_db": None,
                  "median_gain_db_affected_band": None, "median_gain_db_finding_band": None,
                  "finding_band_3db": None, "issue_gain_band": None, "issue_gain_3db": None, "ceiling_3db": None,
                  "min_gain_db": None})
    return table


def markdown_table(table) -> str:
    def fmt(x, spec):
        return "–" if x is None else format(x, spec)
    lines = ["| cause | seeds | hit rate | median freq. error [%] | median gain, full band [dB] | min gain, full band [dB] | "
             "median gain, finding band [dB] | gain judged on | gain ≥ 3 dB | error before ≥ 3 dB (ceiling) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in table:
        def n_of(key):
            return "–" if r.get(key) is None else f"{r[key]}/{r['n']}"
        lines.append(f"| {r['cause']} | {r['n']} | {r['hit_rate']:.0%} | {fmt(r['median_frequency_error_pct'], '.2f')} | "
                     f"{fmt(r['median_gain_db'], '.2f')} | {fmt(r['min_gain_db'], '.2f')} | "
                     f"{fmt(r.get('median_gain_db_finding_band'), '.2f')} | {(r['issue_gain_band'] + ' band') if r.get('issue_gain_band') else '–'} | "
                     f"{n_of('issue_gain_3db')} | {n_of('ceiling_3db')} |")
    return "\n".join(lines)


# -- the test bench (freqscoot.testbench): a scooter that is not the model --------------------

#: Named effects of the test bench graded here, and the causes a diagnosis must not name
#: where they are absent (the issue's narrow causes, plus the two new low-frequency ones).
BENCH_NARROW = ("periodic_excitation", "unmodelled_mode", "speed_mismatch", "sensor_noise")


def grade_bench(bench, result: dict) -> dict:
    """Grade one diagnosis of a test-bench run against its truth (:class:`freqscoot.testbench.Truth`).

    Returns ``{"named": [row per named effect], "narrow_findings": [...], "calibration": [...]}``;
    a row has ``cause``, ``hit``, ``frequency_error`` [-] (finding vs the bench's own
    frequency: the true wheel frequency, the coupled mode, the knee, the ripple — never the
    model's or the logged value), ``criterion_met`` (:func:`issue_band_errors`), the gain
    [dB] judged on, and ``extra_narrow_findings``. ``calibration`` pairs each calibration
    finding's fitted parameter with the bench's equivalent value where the bench lists it.
    """
    truth = bench.truth
    named = set(truth.causes)
    by_cause = {f["cause"]: (f, e) for f, e in zip(result["findings"], result["extensions"])}
    own_floor = floor_is_the_sensors(truth, result)     # the sensors' own floor is no false finding
    extra = [f["cause"] for f in result["findings"] if f["cause"] in NARROW_CAUSES and f["cause"] not in named
             and not (f["cause"] == "sensor_noise" and own_floor)]
    rows = []
    for eff in truth.named:
        f, e = by_cause.get(eff.cause, (None, None))
        ferr = None
        if f is not None and eff.frequency_hz and f["frequency_hz"]:
            ferr = abs(f["frequency_hz"] - eff.frequency_hz) / eff.frequency_hz
        row = {"cause": eff.cause, "hit": f is not None, "frequency_error": ferr, "size_scale": eff.size_scale,
               "size": eff.size, "extra_narrow_findings": extra, "welch_dof": result.get("welch_dof"),
               "independent_bins": result.get("independent_bins"),
               "gain_db": e["gain_db"] if e else None, "error_before_db": result["error_db"]["before"],
               "error_after_db": result["error_db"]["after"]}
        for k in ("gain_db_finding_band", "finding_band_error_before_db", "finding_band_error_after_db",
                  "finding_band_independent_bins"):
            row[k] = f["evidence"].get(k) if f else None
        j = issue_band_errors(eff.cause, row)
        row.update(criterion_met=bool(j["criterion_met"]), judged_gain_db=j["gain_db"])
        if eff.cause == "sensor_noise":
            # What the fit returns: the floors at the sensors' true densities (within FLOOR_AGREEMENT).
            row["floor_right"] = f is not None and own_floor
        rows.append(row)
    cal = {c.parameter: c for c in truth.calibration}
    fitted = []
    for e in result["extensions"]:
        for p, v in e["parameters"].items():
            if p in cal and isinstance(v, (int, float)):
                fitted.append({"parameter": p, "fitted": float(v), "bench": cal[p].bench_value,
                               "model": cal[p].model_value, "ratio_to_bench": float(v) / cal[p].bench_value})
    return {"named": rows, "narrow_findings": [f["cause"] for f in result["findings"] if f["cause"] in BENCH_NARROW
                                               and f["cause"] not in named
                                               and not (f["cause"] == "sensor_noise" and own_floor)],
            "calibration": fitted}


#: Riding conditions of test-bench runs per named effect where the default (23 km/h on a
#: class A/B road) hides it. A plausible accelerometer floor (≤ 1 mg/√Hz) lies 25-40 dB
#: below a ride's PSDs at 23 km/h (0.0 dB change in the 30-100 Hz median for 0.9 mg/√Hz,
#: bench seeds 0-1); it shows where the road input is low: a slow run on a smooth floor
#: (6 km/h, class A: +5 to +9 dB). Its null runs are made under the same condition.
QUIET = {"road_class": "A", "speed_kmh": 6.0}
BENCH_CONDITIONS = {"sensor_noise": QUIET}


def run_bench(seed: int, effects=(), *, duration_s: float = 60.0, fs: float = 1000.0, sizes=None,
              intervals: bool = True, **conditions) -> tuple:
    """Make, diagnose and grade one test-bench run: ``(grade, result, cpu seconds of the diagnosis)``.

    ``conditions``: riding conditions of :func:`freqscoot.testbench.bench_run` (``road_class``,
    ``speed_kmh``, ``triaxial``, …), e.g. :data:`QUIET`."""
    import time

    from ..testbench import bench_run

    b = bench_run(seed, effects, sizes, duration_s=duration_s, fs=fs, **conditions)
    t = time.process_time()
    res = diagnose(b.run, None, axes=b.axes, intervals=intervals).to_dict()
    return grade_bench(b, res), res, time.process_time() - t


def _median(x):
    x = [v for v in x if v is not None]
    return float(np.median(x)) if x else None


def summary_rows(cause: str, graded: list, times: list) -> dict:
    """One detection-table row: hit rate, false narrow findings, median frequency error [%],
    median judged gain [dB], gain criterion count, median diagnosis time [s]."""
    if cause == "none":
        return {"cause": "none", "n": len(graded), "hit_rate": None,
                "runs_with_false_narrow": int(sum(bool(g["narrow_findings"]) for g in graded)),
                "median_frequency_error_pct": None, "median_gain_db": None, "criterion_met": None,
                "median_time_s": _median(times)}
    rows = [g["named"][0] for g in graded]
    fe = [r["frequency_error"] for r in rows]
    return {"cause": cause, "n": len(rows), "hit_rate": float(np.mean([r["hit"] for r in rows])),
            "runs_with_false_narrow": int(sum(bool(r["extra_narrow_findings"]) for r in rows)),
            "median_frequency_error_pct": None if _median(fe) is None else 100 * _median(fe),
            "median_gain_db": _median([r["judged_gain_db"] for r in rows]),
            "criterion_met": int(sum(r["criterion_met"] for r in rows)), "median_time_s": _median(times)}


def markdown_summary(table) -> str:
    """The issue's detection table: cause × hit rate × false narrow findings × median frequency
    error × median gain × median time (plus the gain-criterion count)."""
    def fmt(x, spec):
        return "–" if x is None else format(x, spec)
    out = ["| cause | runs | hit rate | runs with a false narrow finding | median freq. error [%] | "
           "median gain [dB] | gain criterion met | median time [s] |", "|---|---|---|---|---|---|---|---|"]
    for r in table:
        crit = "–" if r["criterion_met"] is None else f"{r['criterion_met']}/{r['n']}"
        out.append(f"| {r['cause']} | {r['n']} | {fmt(r['hit_rate'], '.0%')} | {r['runs_with_false_narrow']}/{r['n']} | "
                   f"{fmt(r['median_frequency_error_pct'], '.2f')} | {fmt(r['median_gain_db'], '.2f')} | {crit} | "
                   f"{fmt(r['median_time_s'], '.2f')} |")
    return "\n".join(out)


def own_model_rows(causes, seeds, **kw) -> list:
    """The same table on the project's own model (the hidden-effect generator)."""
    import time

    table = []
    for cause in list(causes) + ["none"]:
        graded, times = [], []
        for s in seeds:
            sr = hidden_effect_run(s, None if cause == "none" else cause, **kw)
            t = time.process_time()
            res = diagnose(sr.run, sr.config).to_dict()
            times.append(time.process_time() - t)
            rows = grade(sr.truth, res)
            narrow = [f["cause"] for f in res["findings"] if f["cause"] in NARROW_CAUSES and f["cause"] != cause]
            for r in rows:
                j = issue_band_errors(cause, r)
                r.update(criterion_met=bool(j["criterion_met"]), judged_gain_db=j["gain_db"],
                         extra_narrow_findings=narrow)
            graded.append({"named": rows, "narrow_findings": narrow})
        table.append(summary_rows(cause, graded, times))
    return table
