"""The benchmark scripts that read public recordings (none is shipped) skip cleanly, exit 0 and say
so, where the data folder is absent: CI and a reader without the recordings run them as they are."""

from __future__ import annotations

import pytest

try:
    import benchmark_scripts
except ImportError:  # pragma: no cover
    from tests import benchmark_scripts

#: Every script of ``benchmarks/`` whose ``--data`` is required (bench_low_band's is optional).
DATA_SCRIPTS = ("bench_gyro_units", "bench_real_rides", "bench_second_scooter")


@pytest.mark.parametrize("name", DATA_SCRIPTS)
def test_skips_cleanly_without_data(name, tmp_path, capsys):
    bench = benchmark_scripts.load(name)
    assert bench.main(["--data", str(tmp_path / "absent")]) == 0
    assert "skip:" in capsys.readouterr().out


def test_the_list_holds_every_script_that_skips_without_data():
    # A new script that reads recordings must join the list (and so be tested), not copy the test.
    skipping = {p.stem for p in benchmark_scripts.BENCHMARKS.glob("bench_*.py") if '"skip:' in p.read_text()}
    assert skipping == set(DATA_SCRIPTS)
