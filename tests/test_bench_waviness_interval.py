"""benchmarks/bench_waviness_interval.py: one clean bench run and one own-model run, its table and JSON."""

from __future__ import annotations

import json

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts

bench = benchmark_scripts.module_fixture("bench_waviness_interval")


def test_one_clean_and_one_own_model_run(bench, tmp_path, capsys):
    out = tmp_path / "w.json"
    assert bench.main(["--clean-seeds", "1", "--bench-seeds", "0", "--own-seeds", "1", "--duration", "30",
                       "--jobs", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| clean | 100 | 2.000 |" in text and "| own | 0 |" in text
    clean, own = json.loads(out.read_text())
    assert clean["true_w"] == 2.0 and clean["fate"] in ("named", "set apart", "none")
    # The own model's exponent is named, its interval holding the generator's w (seed 0: 1.444).
    assert own["fate"] == "named" and own["interval_95"][0] <= own["true_w"] <= own["interval_95"][1]
    assert "own: named before 1/1, named now 1/1" in text
