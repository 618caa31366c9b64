"""Input validation with one-line errors that name the field, the value and what is allowed.

Every user-facing check in freqscoot raises :class:`FreqscootError` (a ``ValueError``)
through the helpers here, so the message format is the same everywhere and the CLI can
print it as a single line and exit non-zero without a traceback.
"""

from __future__ import annotations

import math
from typing import Any


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


#: The ``value`` of a :class:`FreqscootError` for an input that is not given at all: the
#: message then reads ``FIELD: allowed`` (not ``FIELD = None``, which reads like a given None).
MISSING = _Missing()


class FreqscootWarning(UserWarning):
    """An input is accepted but not all of it is used (``str(w)`` is a single line naming the
    field): the CLI prints it as ``freqscoot: warning: …``."""


class FreqscootError(ValueError):
    """A user input is invalid. ``str(err)`` is a single line naming the field."""

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: {allowed}" if value is MISSING else f"{field} = {value!r}: {allowed}")


def check_finite(field: str, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not a finite real number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise FreqscootError(field, value, "must be a finite number") from None
    if isinstance(value, bool) or not math.isfinite(x):
        raise FreqscootError(field, value, "must be a finite number")
    return x


def check_positive(field: str, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not finite and > 0."""
    x = check_finite(field, value)
    if x <= 0:
        raise FreqscootError(field, value, "must be > 0")
    return x


def check_nonnegative(field: str, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not finite and >= 0."""
    x = check_finite(field, value)
    if x < 0:
        raise FreqscootError(field, value, "must be >= 0")
    return x


def check_range(field: str, value: Any, lo: float, hi: float, unit: str = "") -> float:
    """Return ``value`` as float, or raise if it lies outside ``[lo, hi]``."""
    x = check_finite(field, value)
    if not lo <= x <= hi:
        u = f" {unit}" if unit else ""
        raise FreqscootError(field, value, f"must be within [{lo:g}, {hi:g}]{u}")
    return x


class MissingExtraError(FreqscootError, ImportError):
    """An optional dependency is not installed: a one-line :class:`FreqscootError` (the CLI
    prints it as such) that is also an ``ImportError``, so ``except ImportError`` catches it."""


def missing_extra(field: str, module: str, extra: str, *, value: Any = None) -> MissingExtraError:
    """The error for ``module`` missing, with the one install hint for ``extra``.

    ``value``: what the user gave that needs ``module`` (a file path, say); without it the
    message names the module as the value. The hint is quoted, as zsh needs for brackets.
    """
    hint = f"pip install 'freqscoot[{extra}]'"
    if value is None:
        return MissingExtraError(field, module, f"is not installed: {hint}")
    return MissingExtraError(field, value, f"needs the optional package {module}, which is not installed: {hint}")
