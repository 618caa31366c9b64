"""Measured data vs model: what the simulation gets wrong, the cause, the fitted extension, the gain.

>>> from freqscoot.measured import read_run
>>> from freqscoot.diagnosis import diagnose
>>> d = diagnose(read_run("RUN.csv"), "paper-2.5bar-23kmh")   # doctest: +SKIP
>>> d.to_dict()["findings"]                                    # doctest: +SKIP
"""

from .causes import CAUSES, DESCRIPTIONS, Candidate
from .road_level import Comparison, Context, compare, error_db, operating_config
from .spectra import BAND_HZ, CLIP_DB, RESOLUTION_HZ
from .diagnose import Diagnosis, diagnose

__all__ = ["CAUSES", "DESCRIPTIONS", "Candidate", "BAND_HZ", "CLIP_DB", "RESOLUTION_HZ", "Comparison", "Context",
           "compare", "error_db", "operating_config", "Diagnosis", "diagnose"]
