"""Interactive design explorer: sliders, live PSDs, modes and metrics (Jupyter or a web page).

* :mod:`~freqscoot.explorer.state` — the adjustable parameters and one evaluation of a
  design (no widgets; testable and benchmarked on its own).
* :mod:`~freqscoot.explorer.figure` — the report's PSD panels, updated in place.
* :mod:`~freqscoot.explorer.app` — the ipywidgets container (``pip install 'freqscoot[explore]'``).
* :mod:`~freqscoot.explorer.serve` — ``freqscoot explore --config CASE``: the same as a
  web page served by Voilà on 127.0.0.1.
"""

from ..errors import missing_extra
from .state import Control, Snapshot, controls, snapshot

#: Modules of the ``explore`` extra (pyproject.toml); a missing one gets the install hint.
EXTRA_MODULES = ("ipywidgets", "voila", "ipykernel")


def explore(config, **kwargs):
    """Interactive explorer; see :func:`freqscoot.explorer.app.explore` (needs ipywidgets).

    Raises
    ------
    MissingExtraError
        ipywidgets is not installed (a :class:`~freqscoot.errors.FreqscootError` and an
        ``ImportError`` naming ``pip install 'freqscoot[explore]'``).
    """
    try:
        from .app import explore as _explore
    except ModuleNotFoundError as exc:
        root = (exc.name or "").partition(".")[0]
        if root not in EXTRA_MODULES:
            raise
        raise missing_extra("explore", root, "explore") from None

    return _explore(config, **kwargs)


__all__ = ["Control", "Snapshot", "controls", "explore", "snapshot"]
