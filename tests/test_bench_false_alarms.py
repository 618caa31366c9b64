"""benchmarks/bench_false_alarms.py: runs small, writes its JSON, refuses an unknown condition in one line."""

from __future__ import annotations

import json

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts

bench = benchmark_scripts.module_fixture("bench_false_alarms")


def test_one_phone_run(bench, tmp_path, capsys):
    out = tmp_path / "fa.json"
    assert bench.main(["--seeds", "1", "--conditions", "phone_200Hz", "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "| phone_200Hz | 1 |" in table
    (res,) = json.loads(out.read_text())
    assert res["condition"] == "phone_200Hz" and [r["seed"] for r in res["rows"]] == [200]
    assert all(d["cause"] in res["rows"][0]["narrow"] for d in res["rows"][0]["details"])


def test_only_the_kept_channels_are_diagnosed(bench):
    from freqscoot.testbench import bench_run

    b = bench_run(200, (), None, duration_s=10.0, fs=400.0, triaxial=True, gyro=True)
    run, axes = bench.keep_channels(b, ("handlebar",))
    assert list(run.channels) == ["handlebar"] and axes and all(k.startswith("handlebar_") for k in axes)
    assert bench.keep_channels(b, None) == (b.run, b.axes)


def test_unknown_condition_is_refused(bench, capsys):
    assert bench.main(["--conditions", "18kmh,downhill"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["bench_false_alarms: error: conditions = 'downhill': must be one of " + ", ".join(bench.CONDITIONS)]


def test_tail_probability(bench):
    assert bench.tail_probability(0, 20) == 1.0
    assert abs(bench.tail_probability(1, 20) - (1 - 0.99 ** 20)) < 1e-12
