"""A test bench that is not the model: a second scooter + rider + sensor simulator.

Structurally different from :mod:`freqscoot.model` (flexible frame, wheels on hub joints,
contact-patch nonlinear tires, a parallel-branch standing rider on two feet, a two-mass
hand-arm chain, an accelerometer model), it stands in for a real scooter to try the
diagnosis on. See docs/testbench.md.

>>> from freqscoot.testbench import bench_run
>>> b = bench_run(0, effects=("unmodelled_mode",), duration_s=60, fs=1000)   # doctest: +SKIP
>>> b.truth.named[0].frequency_hz                                           # doctest: +SKIP
"""

from .bench import BenchRun, Calibration, Effect, Truth, bench_run, write_bench_run
from .effects import EFFECTS, NARROW, SIZE, effect_size
from .parameters import RANGES, draw_parameters

__all__ = ["BenchRun", "Calibration", "Effect", "Truth", "bench_run", "write_bench_run", "EFFECTS", "NARROW",
           "SIZE", "effect_size", "RANGES", "draw_parameters"]
