"""Frequency-domain reading of R_z (the paper's Fig. 13)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Peak", "amplitude_spectrum", "dominant_peaks"]


class Peak(NamedTuple):
    """A spectral peak: frequency [Hz] and single-sided amplitude [signal units]."""

    frequency: float
    amplitude: float


def amplitude_spectrum(signal: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum, as in Fig. 13: the 0 Hz bin is the mean.

    Returns:
        (frequencies [Hz], amplitudes [signal units]).
    """
    x = np.asarray(signal, dtype=float)
    n = x.size
    amp = np.abs(np.fft.rfft(x)) / n
    amp[1:] *= 2.0
    if n % 2 == 0:
        amp[-1] /= 2.0
    return np.fft.rfftfreq(n, 1.0 / rate_hz), amp


def dominant_peaks(signal: np.ndarray, rate_hz: float, count: int = 2, min_frequency: float = 0.2,
                   resolution_hz: float = 0.05) -> list[Peak]:
    """The strongest spectral peaks of a long record, strongest first.

    The spectrum is a Welch average over segments of ``1 / resolution_hz``
    seconds, so the peaks of a stochastic record are stable; each amplitude is
    the RMS-equivalent sinusoid amplitude ``sqrt(2 * PSD * df)`` of its bin.

    Args:
        signal: Samples at ``rate_hz``.
        rate_hz: Sample rate [Hz].
        count: Number of peaks to return.
        min_frequency: Ignore content below this [Hz] (the mean and the drift).
        resolution_hz: Frequency resolution of the average [Hz].
    """
    x = np.asarray(signal, dtype=float)
    nperseg = min(x.size, round(rate_hz / resolution_hz))
    from scipy.signal import find_peaks, welch  # here, not at import: scipy.signal takes ~2 s to load

    freq, psd = welch(x - x.mean(), fs=rate_hz, nperseg=nperseg)
    keep = freq >= min_frequency
    freq, psd = freq[keep], psd[keep]
    idx, _ = find_peaks(psd)
    if idx.size == 0:
        idx = np.array([int(np.argmax(psd))])
    idx = idx[np.argsort(psd[idx])[::-1][:count]]
    df = freq[1] - freq[0]
    return [Peak(float(freq[i]), float(np.sqrt(2.0 * psd[i] * df))) for i in idx]
