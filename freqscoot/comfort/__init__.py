"""Comfort: ISO 2631-1 / ISO 5349-1 frequency weightings and vibration-exposure metrics.

* :mod:`~freqscoot.comfort.weighting` — analog weightings Wk, Wd, Wh as complex
  responses, :class:`control.TransferFunction` and digital SOS filters.
* :mod:`~freqscoot.comfort.metrics` — weighted r.m.s. from PSDs, weighted signals,
  vibration dose value, crest factor.
* :mod:`~freqscoot.comfort.exposure` — ISO 2631-1 Annex C comfort labels, A(8) and the
  Directive 2002/44/EC action / limit values.
"""

from .exposure import (
    COMFORT_BANDS,
    COMFORT_THRESHOLDS,
    EXPOSURE_VALUES,
    ExposureAssessment,
    comfort_reaction,
    daily_exposure_a8,
    exposure_assessment,
)
from .metrics import crest_factor, vdv, weight_signal, weighted_rms
from .weighting import (
    WEIGHTING_PARAMETERS,
    WeightingParameters,
    min_filter_rate_hz,
    settling_time_constant_s,
    weighting,
    weighting_filter,
    weighting_tf,
)

__all__ = [
    "WEIGHTING_PARAMETERS",
    "WeightingParameters",
    "weighting",
    "weighting_tf",
    "weighting_filter",
    "min_filter_rate_hz",
    "settling_time_constant_s",
    "weighted_rms",
    "weight_signal",
    "vdv",
    "crest_factor",
    "comfort_reaction",
    "daily_exposure_a8",
    "ExposureAssessment",
    "EXPOSURE_VALUES",
    "exposure_assessment",
    "COMFORT_BANDS",
    "COMFORT_THRESHOLDS",
]
