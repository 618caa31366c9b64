"""freqscoot: frequency-domain vertical dynamics of kick e-scooters and their riders.

Implements Asperti, Vignati, Braghin, *Modeling of the Vertical Dynamics of a Kick
e-Scooter on Distributed Road Irregularity*: ISO 8608 road, rigid frame on nonlinear
single-contact-point tires (linearised at the static deflection), standing rider with
ankle stiffness and hand-arm system; output PSDs computed directly in frequency.
"""

from .analysis import OutputPSD, default_frequencies, linear_model, modes, psd, state_space
from .config import CASES, Config, load_config
from .errors import FreqscootError
from .design.compare import compare

__version__ = "0.1.0"


def explore(config, **kwargs):
    """Interactive design explorer for Jupyter (an ipywidgets container); see
    :func:`freqscoot.explorer.app.explore`. Needs ``pip install 'freqscoot[explore]'``."""
    from .explorer import explore as _explore

    return _explore(config, **kwargs)


__all__ = ["CASES", "Config", "FreqscootError", "OutputPSD", "compare", "default_frequencies", "explore",
           "linear_model",
           "load_config", "modes", "psd", "state_space"]
