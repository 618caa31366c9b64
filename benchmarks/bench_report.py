"""Runtime of the Quick-start report (`freqscoot report`: both paper cases, default settings).

Prints wall-clock and CPU time of :func:`freqscoot.report.build_report` (the CLI's work
without interpreter start-up) and the machine's load average, which on a shared VM decides
most of the wall-clock time.

    python benchmarks/bench_report.py [--format pdf|html] [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from freqscoot.config import CASES
from freqscoot.report import build_report


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--format", choices=("pdf", "html"), default="pdf")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            out = Path(tmp) / f"report.{args.format}"
            load = os.getloadavg()[0]
            w0, c0 = time.perf_counter(), time.process_time()
            build_report(list(CASES), out)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            print(f"run {k + 1}: {wall:.1f} s wall, {cpu:.1f} s CPU, {out.stat().st_size / 1e6:.2f} MB "
                  f"({args.format}); load average before {load:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
