"""Stage 1 of the diagnosis: Welch spectra of the measured run, their statistics and weights.

Pipeline: spectra (this module) → road level (:mod:`.road_level`) → candidate causes
(:mod:`.causes`) → acceptance (:mod:`.acceptance`) → gain (:mod:`.gain`) → report
(:mod:`.report`); :mod:`.diagnose` runs the stages.

Statistics of the comparison
----------------------------
A Welch PSD estimate with ν equivalent degrees of freedom satisfies
``ν·Ŝ/S ~ χ²_ν`` (Bendat & Piersol 2010, sec. 8.5.4), so ``ln Ŝ − ln S`` has mean
``ψ(ν/2) − ln(ν/2)`` and variance ``ψ′(ν/2)`` (digamma, trigamma). The fits minimise
``χ² = Σ (ln Ŝ − bias − ln S_model)² / ψ′(ν/2) / c`` over channels and bins in the band,
where ``c = 1 + 2Σρ_k ≈ 1.94`` corrects for the correlation of neighbouring Hann bins
(ρ_1 = 4/9, ρ_2 = 1/36), so that ``χ²`` counts independent bins. Every threshold of the
diagnosis is in these units: nothing is tuned per run.

Bins whose estimate is mostly leakage from elsewhere are not independent of the bins it
comes from; they are weighted out of the chi-square (:func:`resolved_weight`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis import POINTS
from ..errors import FreqscootError
from ..spectra.welch import pooled_welch_psd, welch_psd
from .expected import sidelobe_leakage

#: Usable top of a record's spectrum as a fraction of its rate [-]: above 0.4·fs the anti-alias
#: filter and the clock jitter shape the spectrum.
USABLE_FS_FRACTION = 0.4
#: Fewest Welch bins a trusted band may hold [-] (the fits have a few parameters per channel).
MIN_BAND_BINS = 16
#: Default trusted band [Hz]: the paper's 1-100 Hz plots (this default, only, is capped at 0.4·fs).
BAND_HZ = (1.0, 100.0)
#: Default Welch bin spacing [Hz] (the segment is the next power of two ≥ fs/0.5).
RESOLUTION_HZ = 0.5
#: Residual clip [dB]: a miss beyond this counts as this.
CLIP_DB = 30.0
_CLIP = CLIP_DB * np.log(10.0) / 10.0
#: Variance inflation for correlated neighbouring Hann bins, 1 + 2(4/9 + 1/36).
BIN_CORRELATION = 1.0 + 2.0 * ((0.25 / 0.375) ** 2 + (0.0625 / 0.375) ** 2)


@dataclass(frozen=True, eq=False)
class MeasuredSpectra:
    """Welch PSDs of a run's channels restricted to the trusted band.

    ``frequency_hz`` (nb,) [Hz], ``psd`` (n_channels, nb) [(m/s²)²/Hz], ``dof`` ν [-],
    ``df_hz`` bin spacing [Hz]; ``full`` the whole :class:`~freqscoot.spectra.welch.WelchPSD`.
    """

    channels: tuple
    frequency_hz: np.ndarray
    psd: np.ndarray
    dof: float
    df_hz: float
    band: tuple
    full: object


def measured_spectra(channels: dict, fs: float, *, band=BAND_HZ, resolution_hz=RESOLUTION_HZ,
                     segments=None) -> MeasuredSpectra:
    """Welch PSD (Hann, 50 % overlap) of ``channels`` {location: (n,) m/s²} within ``band`` [Hz].

    ``band`` must satisfy 0 < low < high ≤ 0.4·fs (above it the anti-alias filter and the
    clock jitter shape the spectrum); only the default :data:`BAND_HZ` is capped at 0.4·fs
    instead, so that it serves runs of any rate.

    ``segments`` ([start, stop) sample ranges of gap-free pieces, e.g. ``run.segment_ranges``):
    the PSD is pooled over them (:func:`~freqscoot.spectra.welch.pooled_welch_psd`), no window
    straddling a gap, ν counted from the windows used."""
    names = tuple(c for c in POINTS if c in channels)
    if not names:
        raise FreqscootError("channels", sorted(channels), f"no channel mapped to a location ({', '.join(POINTS)})")
    lo, hi = float(band[0]), float(band[1])
    if tuple(band) == BAND_HZ:
        hi = min(hi, USABLE_FS_FRACTION * fs)   # the default serves every rate; a band asked for is not cut silently
    if not 0 < lo < hi <= USABLE_FS_FRACTION * fs:
        raise FreqscootError("band", band, f"must satisfy 0 < low < high <= 0.4·fs = {USABLE_FS_FRACTION * fs:g} Hz")
    X = np.stack([np.asarray(channels[c], dtype=float) for c in names])
    if segments is not None and len(segments) > 1:
        w = pooled_welch_psd([X[:, a:b] for a, b in segments], fs, resolution_hz=resolution_hz)
    else:
        w = welch_psd(X, fs, resolution_hz=resolution_hz)
    sel = (w.frequency_hz >= lo) & (w.frequency_hz <= hi)
    if sel.sum() < MIN_BAND_BINS:
        raise FreqscootError("band", band, f"holds fewer than {MIN_BAND_BINS} Welch bins; widen it or refine "
                             "resolution_hz")
    S = np.maximum(w.psd[:, sel], np.finfo(float).tiny)
    return MeasuredSpectra(names, w.frequency_hz[sel], S, float(w.dof),
                           float(w.frequency_hz[1] - w.frequency_hz[0]), (lo, hi), w)


def resolved_weight(spectra: MeasuredSpectra) -> np.ndarray:
    """Weight [0-1] of each channel-bin in the chi-square: the share of it that is its own.

    The chi-square counts bins as independent (up to the neighbour correlation
    ``BIN_CORRELATION``). That fails where a bin's estimate is the Hann window's
    side-lobe leakage of content elsewhere, e.g. above a hard cut-off of a noise-free
    record: the estimate there is a copy, through the window, of the periodogram near
    the edge, so the scatter of those few source bins reappears in every leakage bin and
    would be counted some hundred times. The leakage is estimated from the data itself,
    ``Λ`` (:func:`~freqscoot.diagnosis.expected.sidelobe_leakage`, content more than 2 bins
    away), and the weight is the share of the bin not explained by it, with the estimate
    taken at its 95 % chi-square upper bound ``q = χ²_{0.975,ν}/ν`` (1.28 for ν = 108):
    ``w = clip(1 − q·Λ/Ŝ, 0, 1)``. It depends on the data only, so every model is scored
    with the same weights; resolved bins (Ŝ ≥ 20 dB above Λ, every bin of a run with
    a sensor-noise floor or road content across the band) have w > 0.98, leakage bins 0.
    """
    from scipy.stats import chi2

    w = spectra.full
    q = float(chi2.ppf(0.975, spectra.dof) / spectra.dof)
    sel = (w.frequency_hz >= spectra.band[0]) & (w.frequency_hz <= spectra.band[1])
    leak = sidelobe_leakage(np.atleast_2d(w.psd))[:, sel]
    return np.clip(1.0 - q * leak / spectra.psd, 0.0, 1.0)
