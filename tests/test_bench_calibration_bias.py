"""benchmarks/bench_calibration_bias.py: one seed, its table row and the summary lines."""

from __future__ import annotations

import re

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts

bench = benchmark_scripts.module_fixture("bench_calibration_bias")


def test_one_seed_alone_and_joint(bench, capsys):
    bench.main(["--seeds", "41:42"])
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("| 41 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert len(cells) == 8
    # The joint estimate is the shared calibration's, within its pooled interval.
    est, (lo, hi) = float(cells[5]), (float(x) for x in cells[6].split("-"))
    assert lo <= est <= hi and cells[7] in ("yes", "no") and (cells[7] == "yes") == (lo <= 1.0 <= hi)
    assert re.search(r"alone \(per ride\): calibrated in \d/2, median estimate / truth \d\.\d{3}", text)
    assert re.search(r"joint: calibrated in 1/1, median estimate / truth \d\.\d{3}, interval holds the truth in [01]/1",
                     text)
