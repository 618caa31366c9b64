"""pytest helpers for design repositories: acceptance bands as plain assertions.

Example (a test in a scooter team's repository)::

    from freqscoot.testing import assert_design

    def test_our_scooter_modes_and_comfort():
        assert_design("designs/our-scooter.toml", pitch=(4.0, 5.0), front_wheel=(19, 23),
                      rear_wheel=(45, 51), expect={"deck.wk_rms": (None, 1.5)})

The judgement is :func:`freqscoot.design.check.check_design`'s, so a test and
``freqscoot check`` agree on every value and band.
"""

from __future__ import annotations

from typing import Mapping

from .design.check import CheckResult, check_design


def assert_design(cfg, expect: Mapping | None = None, *, at: Mapping | None = None, riding_time_h: float = 1.0,
                  use_file_expectations: bool = True, **bands) -> CheckResult:
    """Assert that a design meets its acceptance bands.

    Parameters
    ----------
    cfg : str, Path or Config
        The design; its ``[expect]`` table counts too unless ``use_file_expectations=False``.
    expect : mapping, optional
        Target -> band, for targets that are not Python names (``{"deck.wk_rms": (None, 1.5)}``).
    at : mapping, optional
        Overrides of the checked state (see :func:`~freqscoot.design.check.check_design`).
    riding_time_h : float
        Daily riding time for A(8) [h].
    **bands
        Mode labels or metric names that are Python names: ``pitch=(4, 5)``; a band is a
        ``(lo, hi)`` pair (None for an open side) or a ``"LO:HI"`` string.

    Returns
    -------
    CheckResult
        When every expectation holds.

    Raises
    ------
    AssertionError
        One line per failed expectation (name, value, band, how it was matched).
    FreqscootError
        Bad input: unknown target, malformed band, no expectation at all.
    """
    res = check_design(cfg, {**dict(expect or {}), **bands}, at=at, riding_time_h=riding_time_h,
                       use_file_expectations=use_file_expectations)
    if not res.passed:
        lines = [o.line() for o in res.failures]
        raise AssertionError(f"{len(lines)} of {len(res.outcomes)} design expectations not met for {res.source}:\n"
                             + "\n".join(lines) + "\n" + res.summary())
    return res
