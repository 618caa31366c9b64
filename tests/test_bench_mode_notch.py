"""benchmarks/bench_mode_notch.py: one pack run and one clean run, its table and JSON."""

from __future__ import annotations

import json

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts

bench = benchmark_scripts.module_fixture("bench_mode_notch")


def test_one_pack_and_one_clean_run(bench, tmp_path, capsys):
    out = tmp_path / "notch.json"
    assert bench.main(["--seeds", "1", "--clean-seeds", "1", "--jobs", "1", "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "| pack | 0 |" in table and "| clean | 100 |" in table
    pack, clean = json.loads(out.read_text())
    # The pack's dip is read within ±15 % of its mount frequency; both against the peak test's point.
    assert abs(pack["at_hz"] / pack["mount_hz"] - 1) < 0.15
    assert pack["threshold"] == clean["threshold"] > 3
    assert clean["effects"] == [] and clean["min_z"] < 0
