"""Pooled Welch over segments and the speed-mixture expected PSD (issue #9 items 1, 4)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from freqscoot.analysis import POINTS, psd
from freqscoot.errors import FreqscootError
from freqscoot.metrics import metrics_json
from freqscoot.spectra.speed_mixture import mix_over_speeds, read_speed_profile, speed_mixture_psd
from freqscoot.spectra.welch import pooled_welch_psd, welch_dof, welch_psd

CASE = "paper-2.5bar-23kmh"


def test_pooled_welch_of_one_segment_is_scipys_welch():
    from scipy import signal
    x = np.random.default_rng(0).standard_normal((2, 20000))
    a = pooled_welch_psd([x], 100.0, resolution_hz=0.5)
    f, p = signal.welch(x, 100.0, window="hann", nperseg=256, noverlap=128, axis=-1)
    np.testing.assert_allclose(a.psd, p, rtol=1e-12)
    assert a.n_segments == (20000 - 128) // 128 and a.dof == pytest.approx(welch_dof(a.n_segments, 256))
    assert welch_psd(x, 100.0, resolution_hz=0.5).dof == a.dof


def test_pooled_welch_counts_dof_from_segments_used():
    x = np.random.default_rng(1).standard_normal(30000)
    pieces = [x[:9000], x[9000:9100], x[9100:]]     # 0.5 Hz at 100 Hz: 256-sample windows; the middle holds none
    p = pooled_welch_psd(pieces, 100.0, resolution_hz=0.5)
    k = [(n - 128) // 128 for n in (9000, 20900)]  # half-overlapped windows per usable piece
    assert p.nperseg == 256 and p.n_segments == sum(k)
    assert p.dof == pytest.approx(sum(welch_dof(ki, 256) for ki in k))


def test_pooled_welch_interval_covers_white_noise():
    # Unit-variance white noise at 100 Hz: true one-sided PSD 2/fs = 0.02. Over the interior bins
    # the 95 % interval must hold the truth in 95 % of bins (binomial 99.9 % bounds on 99 bins,
    # correlated neighbours widen it: checked over 4 seeds pooled).
    hits = total = 0
    for seed in range(4):
        x = np.random.default_rng(seed).standard_normal(40000)
        p = pooled_welch_psd([x[:13000], x[13050:27000], x[27100:]], 100.0, resolution_hz=0.5)
        inner = slice(1, -1)
        hits += int(np.sum((p.lower[inner] <= 0.02) & (p.upper[inner] >= 0.02)))
        total += p.psd[inner].size
    lo = stats.binom.ppf(0.0005, total, 0.95) - 0.05 * total     # allowance for bin correlation
    assert lo <= hits <= total


def test_pooled_welch_too_short_everywhere():
    with pytest.raises(FreqscootError, match="record too short"):
        pooled_welch_psd([np.ones(100), np.ones(150)], 100.0, resolution_hz=0.5)


def test_one_speed_bin_is_the_steady_psd():
    f = np.linspace(1, 100, 300)
    a = psd(CASE, f, outputs=POINTS)
    b = speed_mixture_psd(CASE, f, [23.0 / 3.6], [1.0], outputs=POINTS)
    for p in POINTS:
        np.testing.assert_allclose(b.psd[p], a.psd[p], rtol=1e-12)


def test_mixture_is_the_time_weighted_sum_and_softens_the_cutoff():
    from freqscoot.config import load_config
    f = np.linspace(1, 100, 400)
    v, w = np.array([15.0, 25.0]) / 3.6, np.array([0.25, 0.75])
    m = speed_mixture_psd(CASE, f, v, w, outputs=("deck",))
    parts = [psd(load_config(CASE).replace(speed_kmh=vk * 3.6), f, outputs=("deck",)).psd["deck"] for vk in v]
    np.testing.assert_allclose(m.psd["deck"], w[0] * parts[0] + w[1] * parts[1], rtol=1e-12)
    # Between the two cut-offs (41.7 and 69.4 Hz) only the faster stretch contributes.
    between = (f > 45) & (f < 65)
    assert np.all(parts[0][between] == 0) and np.all(m.psd["deck"][between] > 0)


def test_mix_over_speeds_checks_its_bins():
    with pytest.raises(FreqscootError):
        mix_over_speeds(lambda v: v, [1.0, -2.0], [0.5, 0.5])
    with pytest.raises(FreqscootError):
        mix_over_speeds(lambda v: v, [1.0], [0.5, 0.5])
    assert mix_over_speeds(lambda v: np.array([v, 1.0]), [2.0, 4.0], [1.0, 3.0]) == pytest.approx([3.5, 1.0])


def test_metrics_of_one_speed_bin_equal_the_steady_metrics():
    a = metrics_json(CASE)
    b = metrics_json(CASE, speed_profile=([23.0 / 3.6], [1.0]))
    assert b["deck"]["wk_rms"] == pytest.approx(a["deck"]["wk_rms"], rel=1e-9)
    assert b["front"]["dlc"] == pytest.approx(a["front"]["dlc"], rel=1e-9)


def test_metrics_mix_mean_squares(tmp_path):
    from freqscoot.cli import main
    from freqscoot.config import load_config
    trace = tmp_path / "speed.csv"
    # 10 s at 15 km/h, 30 s at 25 km/h, sampled at 10 Hz: time weights 1/4, 3/4 up to the linear ramp.
    t = np.arange(0, 40.0, 0.1)
    v = np.where(t < 10.0, 15.0, 25.0)
    trace.write_text("time_s,speed_kmh\n" + "\n".join(f"{a:.1f},{b:.1f}" for a, b in zip(t, v)) + "\n")
    doc = metrics_json(CASE, speed_profile=read_speed_profile(trace))
    parts = [metrics_json(load_config(CASE).replace(speed_kmh=s)) for s in (15.0, 25.0)]
    want = np.sqrt(0.25 * parts[0]["deck"]["wk_rms"] ** 2 + 0.75 * parts[1]["deck"]["wk_rms"] ** 2)
    # The 0.1 s ramp between the fixes puts one sample of 400 in between: < 0.5 % of the weight.
    assert doc["deck"]["wk_rms"] == pytest.approx(want, rel=5e-3)
    out = tmp_path / "mix.csv"
    assert main(["psd", "--config", CASE, "--fmax", "80", "--df", "0.5", "--speed-profile", str(trace),
                 "--csv", str(out)]) == 0
    assert main(["metrics", "--config", CASE, "--speed-profile", str(trace), "--json"]) == 0


def test_a_speed_profile_operating_point_reads_as_a_mean_over_its_bins(tmp_path):
    """The mixture's mean speed is no steady speed: the operating point line gives it as a mean with
    the bins' range (it read '16.4719 km/h')."""
    from freqscoot.metrics import describe_operating_point
    trace = tmp_path / "speed.csv"
    trace.write_text("time_s,speed_kmh\n0,12\n60,12\n60.01,20\n120,20\n")
    op = metrics_json(CASE, speed_profile=read_speed_profile(trace))["operating_point"]
    txt = describe_operating_point(op)
    assert txt.startswith(f"mean {op['speed_kmh']:.3g} km/h over {len(op['speed_bins_kmh'])} speed bins (12-20 km/h), ")


def test_speed_profile_errors_name_the_option(tmp_path, capsys):
    from freqscoot.cli import main

    # The reader is shared with `diagnose --speed`; from psd/metrics the error names --speed-profile.
    assert main(["metrics", "--config", CASE, "--speed-profile", str(tmp_path / "missing.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("freqscoot: error: --speed-profile = ") and "\n" not in err


@pytest.mark.parametrize("cmd", [["metrics", "--config", CASE], ["psd", "--config", CASE, "--csv", "{tmp}/p.csv"]])
def test_a_speed_trace_above_the_models_range_is_refused_where_it_is(tmp_path, capsys, cmd):
    # 500 km/h fixes (a GNSS glitch) failed as "a_w = nan" in metrics and as "speed_kmh = 211.9" (a bin's
    # speed the user never wrote) in psd and diagnose (session 14).
    from freqscoot.cli import main

    trace = tmp_path / "speed.csv"
    trace.write_text("time_s,speed_kmh\n" + "".join(f"{0.5 * i:g},{500 if i >= 30 else 20}\n" for i in range(60)))
    assert main([c.format(tmp=tmp_path) for c in cmd] + ["--speed-profile", str(trace)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("freqscoot: error: --speed-profile = '500 km/h at 15 s in speed.csv': speed must be at most "
                   "200 km/h, the model's speed_kmh range (30 value(s) above: a GNSS glitch or a wrong unit in the "
                   "header; write bad fixes as empty fields)")
    assert not (tmp_path / "p.csv").exists()


def test_metrics_of_speed_bins_outside_the_model_name_the_speed():
    with pytest.raises(FreqscootError, match=r"^speed_profile = '288 km/h': is a speed at which the model is invalid"):
        metrics_json(CASE, speed_profile=([5.0, 80.0], [0.5, 0.5]))


def test_the_daily_exposure_example_in_comfort_road_holding_md_prints_what_it_says():
    """docs/comfort-road-holding.md's mixed-speed and mixed-road A(8) example: the snippet runs and its
    quoted numbers are what it gives (and the mixed-speed A(8) is ISO 2631-1's energy sum by hand)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "comfort-road-holding.md").read_text(encoding="utf-8")
    code = text.split("## Rides at varying speed", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    ns: dict = {}
    exec(compile(code, "comfort-road-holding.md", "exec"), ns)
    doc, a8 = ns["doc"], ns["a8"]
    quoted = re.findall(r"# ([0-9.]+) m/s², ([0-9.]+) m/s², '([a-z ]+)'", code)[0]
    assert (f"{doc['deck']['wk_rms']:.3f}", f"{doc['deck']['a8']:.3f}", doc["deck"]["exposure"]) == quoted
    assert re.search(r"# ([0-9.]+) m/s², 'above action value'", code).group(1) == f"{a8:.3f}"
    steady = [metrics_json(ns["cfg"].replace(speed_kmh=v))["deck"]["wk_rms"] for v in (10.0, 20.0)]
    by_hand = np.sqrt((steady[0] ** 2 * 0.5 + steady[1] ** 2 * 20 / 60) / 8.0)   # Σ a_wi² T_i / 8 h
    assert doc["deck"]["a8"] == pytest.approx(by_hand, rel=1e-6)
