"""The scripts of ``benchmarks/`` as modules, for the tests that run them (they are not a package)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def load(name: str):
    """``benchmarks/<name>.py`` imported as the module ``name``."""
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def module_fixture(name: str):
    """A module-scoped pytest fixture ``bench`` holding ``benchmarks/<name>.py`` (loaded once per
    test file)."""

    @pytest.fixture(scope="module")
    def bench():
        return load(name)

    return bench


def pavement_data(tmp_path: Path, duration_s: float, name: str = "20990101_000000") -> Path:
    """A ``pavement_data`` folder with one session in the public pavement set's layout
    (:func:`ride_fixtures.pavement_session`) and no sidecar: the scripts write their own."""
    try:
        import ride_fixtures as rf
    except ImportError:  # pragma: no cover
        from tests import ride_fixtures as rf
    session = tmp_path / "pavement_data" / name
    session.mkdir(parents=True)
    rf.pavement_session(session, name=name, duration_s=duration_s)
    (session / f"{name}.toml").unlink()
    return session.parent
