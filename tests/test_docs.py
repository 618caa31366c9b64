"""The documentation site builds from the code with warnings as errors, and holds every page.

``sphinx-build -W -b html docs OUT`` (see docs/conf.py): every ``docs/*.md`` page, one API
page per module of the package (from its docstrings), one gallery page per notebook.
"""

from __future__ import annotations

import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import freqscoot

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Bound on the build [s] so that a hung build fails instead of blocking CI; not a timing
#: test (the build takes ≈ 20 s of CPU; the shared machine stretches that several times).
BOUND_S = 600


def test_docs_build_without_warnings(tmp_path):
    out = tmp_path / "html"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(DOCS),
                           str(out)], capture_output=True, text=True, timeout=BOUND_S, env=env)
    assert proc.returncode == 0, proc.stderr[-5000:]
    # Every Markdown page in docs/ is in the site (the index's toctree glob), ...
    for page in DOCS.glob("*.md"):
        assert (out / f"{page.stem}.html").is_file(), page.name
    # ... every module has its API page, built from its docstring, ...
    modules = ["freqscoot"] + [m.name for m in pkgutil.walk_packages(freqscoot.__path__, "freqscoot.")
                               if not m.name.endswith("__main__")]
    for name in modules:
        assert (out / "_autosummary" / f"{name}.html").is_file(), name
    api = (out / "_autosummary" / "freqscoot.analysis.html").read_text(encoding="utf-8")
    assert "Output PSDs computed directly" in api and "default_frequencies" in api
    # ... and every notebook is in the gallery.
    for nb in (ROOT / "notebooks").glob("*.ipynb"):
        assert (out / "gallery" / f"{nb.stem}.html").is_file(), nb.name
