"""Parametrize a criterion over causes, with measured shortfalls as strict xfails.

``known(shortfall, criterion, causes)``: each cause as a pytest parameter, marked
``xfail(strict=True)`` with the measured reason where ``(criterion, cause)`` is in
``shortfall`` (so a change that meets the criterion shows as an unexpected pass).
"""

import pytest


def known(shortfall: dict, criterion: str, causes) -> list:
    return [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=shortfall[(criterion, c)]))
            if (criterion, c) in shortfall else c for c in causes]
