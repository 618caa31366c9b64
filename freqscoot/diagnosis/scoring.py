"""Grading diagnoses of synthetic runs against their hidden effects (tests and benchmark).

Only this module reads :attr:`SyntheticRun.truth`; the diagnosis never sees it.
"""

from __future__ import annotations

import numpy as np

from .diagnose import diagnose
from .generator import hidden_effect_run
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
