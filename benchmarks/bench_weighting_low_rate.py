"""Accuracy of :func:`freqscoot.comfort.weight_signal` (the analog weighting applied in the frequency
domain) against the analog ISO 2631-1 / ISO 5349-1 weighting, at rates below and above twice the
band-limiting low-pass corner ``2 f2``; above it, for comparison, the in-band error of the bilinear
digital filter :func:`freqscoot.comfort.weighting_filter` (which ``weight_signal`` used there until
2026-12-24).

    python benchmarks/bench_weighting_low_rate.py [--duration 60]

For each weighting and sampling rate, unit cosines at 40 log-spaced frequencies over the weighting's
band (0.5-80 Hz for Wk/Wd, 8-1000 Hz for Wh, cut at 0.95·fs/2) and at 0.95, 0.99, 0.999·fs/2 (each
shifted off the DFT grid by a seeded draw of up to 1 mHz) are weighted; amplitude and phase are fitted
by least squares over the record without its first and last ``EDGE_S`` seconds, and compared with
``W(j2πf)`` (:func:`freqscoot.comfort.weighting`). Prints a markdown table: the largest relative
magnitude error ``||H|/|W| - 1|`` and phase error [rad], in band and up to 0.999·fs/2, and the bilinear
filter's largest in-band magnitude error from its exact response (``scipy.signal.sosfreqz``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402

import numpy as np  # noqa: E402

from scipy import signal  # noqa: E402

from freqscoot.comfort import min_filter_rate_hz, weight_signal, weighting, weighting_filter  # noqa: E402

#: The weightings' bands [Hz]: ISO 2631-1:1997 Table A.1 (Wk, Wd: 0.5-80 Hz) and ISO 5349-1:2001
#: (Wh: 8-1000 Hz), the bands the module docstring of freqscoot.comfort.weighting tabulates.
BANDS = {"Wk": (0.5, 80.0), "Wd": (0.5, 80.0), "Wh": (8.0, 1000.0)}

#: Sampling rates [Hz]: 100 and 197.8 Hz (phones; the public pavement rides are at 197.8 Hz),
#: 200 Hz (= 2 f2 of Wk/Wd), 250 Hz and 2600 Hz (just above 2 f2), 1000, 2000 (the project's
#: simulation rate) and 5000 Hz, 2517 Hz (just below 2 f2 of Wh).
RATES = {"Wk": (100.0, 197.8, 200.0, 250.0, 1000.0, 2000.0), "Wd": (197.8, 200.0, 250.0, 1000.0),
         "Wh": (197.8, 1000.0, 2000.0, 2517.0, 2600.0, 5000.0)}

#: Seconds left out at each end of the record in the fit: 9 time constants of the slowest pole of
#: Wk/Wd (0.563 s, freqscoot.comfort.settling_time_constant_s) is 5 s, the start-up transient.
EDGE_S = 10.0

NYQUIST_FRACTIONS = (0.95, 0.99, 0.999)


def response(name: str, fs: float, freqs: np.ndarray, duration_s: float) -> np.ndarray:
    """Complex response [-] of ``weight_signal`` at ``freqs`` [Hz], fitted to weighted unit cosines."""
    t = np.arange(int(round(duration_s * fs))) / fs
    y = weight_signal(np.cos(2 * np.pi * freqs[:, None] * t), fs, name)
    keep = slice(int(EDGE_S * fs), t.size - int(EDGE_S * fs))
    out = np.empty(freqs.size, dtype=complex)
    for i, f in enumerate(freqs):
        a = np.column_stack([np.cos(2 * np.pi * f * t[keep]), -np.sin(2 * np.pi * f * t[keep])])
        (re, im), *_ = np.linalg.lstsq(a, y[i, keep], rcond=None)
        out[i] = re + 1j * im
    return out


def accuracy(name: str, fs: float, duration_s: float = 60.0, seed: int = 0) -> dict:
    """``{"method", "band_mag", "band_phase", "all_mag", "all_phase"}``: largest errors of the
    response in the weighting's band (below 0.95·fs/2) and up to 0.999·fs/2."""
    rng = np.random.default_rng(seed)
    lo, hi = BANDS[name]
    band = np.geomspace(lo, min(hi, 0.95 * fs / 2), 40)
    freqs = np.concatenate([band, np.array(NYQUIST_FRACTIONS) * fs / 2])
    freqs = freqs + rng.uniform(0.0, 1e-3, freqs.size)
    ratio = response(name, fs, freqs, duration_s) / weighting(name, freqs)
    mag, phase = np.abs(np.abs(ratio) - 1.0), np.abs(np.angle(ratio))
    inb = np.arange(freqs.size) < band.size
    filt = None
    if fs > min_filter_rate_hz(name):
        _, h = signal.sosfreqz(weighting_filter(name, fs), worN=band, fs=fs)
        filt = float(np.max(np.abs(np.abs(h) / np.abs(weighting(name, band)) - 1.0)))
    return {"band_mag": float(mag[inb].max()), "band_phase": float(phase[inb].max()),
            "all_mag": float(mag.max()), "all_phase": float(phase.max()), "filter_band_mag": filt}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="record length [s] (default 60)")
    args = ap.parse_args(argv)
    print("| weighting | fs [Hz] | max mag. error in band | phase [rad] | max mag. error to 0.999·fs/2 "
          "| phase [rad] | bilinear filter, in band |")
    print("|---|---|---|---|---|---|---|")
    for name, rates in RATES.items():
        for fs in rates:
            a = accuracy(name, fs, args.duration)
            filt = "–" if a["filter_band_mag"] is None else f"{a['filter_band_mag']:.1e}"
            print(f"| {name} | {fs:g} | {a['band_mag']:.1e} | {a['band_phase']:.1e} "
                  f"| {a['all_mag']:.1e} | {a['all_phase']:.1e} | {filt} |")


if __name__ == "__main__":
    main()
