"""benchmarks/bench_sweep_cost.py: run small, its table against the constants of freqscoot.sweeps.run
that ``freqscoot sweep`` checks a sweep against before any work (resource_estimate, check_resources).

The constants were measured at 4096-65536 configurations; here the sweeps are 1024 and 2048 (the
smallest the script accepts: one chunk of 1024, so that the chunk's own memory cancels from the
result's slope) and the chunks 1024 and 2048: nine processes, ~30 s. What holds at this size:

* the chunk's ``.npz`` at 1024 (the constants' chunk) is the same file as then: ``np.savez`` stores
  uncompressed, so its size follows the arrays' shapes and dtypes alone;
* the ``.nc`` is a header (names, attributes, coordinates: ~9 kB) plus the same bytes per
  configuration, so at 1024 configurations it is at most ~9 B per configuration above the figure at
  4096 (within 5 %); the CSV's per-configuration size varies with the length of its numbers (2120
  and 2145 B in two runs at 4096 with 22 metrics, the module says);
* the chunk's memory slope with PSDs spans 1024 configurations × 33.9 kB = 35 MB, against a run-to-run
  noise of the peak of < 1 MB (33.4-34.9 kB in five runs here): within 15 %, less than the share of
  one copy of the chunk's PSDs (4 points × 512 frequencies, float32: 8 kB of the 33.9 kB), so an
  evaluation that holds one copy more or less than the module says fails.

Not checked at this size: the memory slopes without PSDs (1024 × 633-640 B < 0.7 MB, within that
noise) and the result's slope with PSDs, which is not yet the module's asymptotic 50.0 kB here
(57-70 kB per configuration between 1024 and 4096, 39-50 kB between 4096 and 16384, measured with
this script's ``measure``; the constant is the slope between 4096 and 32768).
"""

from __future__ import annotations

import math
import sys

import pytest

from freqscoot.sweeps import run

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="the script reads the peak from /proc/self/status (VmHWM, Linux)")

SMALL = ["--small", "1024", "--large", "2048", "--psd-large", "2048", "--chunks", "1024", "2048"]


@pytest.fixture(scope="module")
def bench():
    return benchmark_scripts.load("bench_sweep_cost")


@pytest.fixture(scope="module")
def table(bench):
    """The printed table's rows ``(constant, psd, measured, used)`` of one small run."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert bench.main(SMALL) == 0
    lines = buf.getvalue().splitlines()
    assert lines[0] == "| constant | psd | measured [B/configuration] | in freqscoot.sweeps.run |"
    rows = []
    for line in lines[2:]:
        name, psd, got, used = (c.strip() for c in line.strip("|").split("|"))
        rows.append((name, psd == "True", float(got), int(used)))
    return rows


def _row(table, name, psd):
    (row,) = [r for r in table if r[0] == name and r[1] == psd]
    return row


def test_the_table_names_every_constant_the_sweep_checks_with_its_value(table):
    want = [(name, psd, value[psd]) for psd in (False, True)
            for name, value in (("RESULT_BYTES", run.RESULT_BYTES), ("CHUNK_BYTES", run.CHUNK_BYTES),
                                ("PARTS_BYTES", run.PARTS_BYTES),
                                ("OUTPUT_BYTES .nc", {p: run.OUTPUT_BYTES[(".nc", p)] for p in (False, True)}))]
    want.append(("OUTPUT_BYTES .csv", False, run.OUTPUT_BYTES[(".csv", False)]))
    assert [(n, p, u) for n, p, _, u in table] == want
    assert all(math.isfinite(got) for _, _, got, _ in table)


@pytest.mark.parametrize("psd", [False, True])
def test_disk_per_configuration_is_the_modules(table, psd):
    _, _, got, used = _row(table, "PARTS_BYTES", psd)
    assert abs(got - used) <= 1.0                        # the same chunk of 1024 as the constant's
    _, _, got, used = _row(table, "OUTPUT_BYTES .nc", psd)
    assert used - 1.0 <= got <= 1.05 * used              # plus the header's share at 1024 configurations


def test_csv_per_configuration_is_the_modules(table):
    _, _, got, used = _row(table, "OUTPUT_BYTES .csv", False)
    assert 0.95 * used <= got <= 1.05 * used


def test_chunk_memory_with_psds_is_the_modules(table):
    _, _, got, used = _row(table, "CHUNK_BYTES", True)
    assert 0.85 * used <= got <= 1.15 * used


def test_refuses_sizes_whose_slopes_would_not_measure_the_constants(bench, capsys):
    for argv in (["--small", "512"], ["--small", "4096", "--large", "4096"], ["--chunks", "2048", "1024"]):
        with pytest.raises(SystemExit) as exc:
            bench.main(argv)
        assert exc.value.code == 2
        assert "must be" in capsys.readouterr().err
