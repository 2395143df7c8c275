"""Frequency-domain reading of R_z (the paper's Fig. 13).

Two readings: :func:`spectrum_peaks` reads a record as the paper's Fig. 13 does (the single-sided
amplitude spectrum of one record, whose amplitudes depend on its length: the paper's is 10 s), and
:func:`dominant_peaks` reads a long record's stable peaks (a Welch average, RMS-equivalent amplitudes).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["FIG13_BANDS", "FIG13_SECONDS", "PAPER_FIG13", "Peak", "amplitude_spectrum", "dominant_peaks",
           "spectrum_peaks"]


class Peak(NamedTuple):
    """A spectral peak: frequency [Hz] and single-sided amplitude [signal units]."""

    frequency: float
    amplitude: float


#: The peaks the paper reads off its Fig. 13 (section 3, the text under the figure): R_z [N] of its 10 s
#: simulation at 40 km/h, passive damping, and variable damping that holds the sprung mass still.
PAPER_FIG13: dict[str, tuple[Peak, ...]] = {
    "passive": (Peak(0.80, 1440.0),),
    "variable": (Peak(2.10, 1800.0), Peak(2.50, 1340.0)),
}
#: The length of the paper's record [s]: an amplitude spectrum's peaks scale as 1/sqrt(length) on a random road.
FIG13_SECONDS = 10.0
#: Where each of the paper's peaks is looked for [Hz]: the corner's bounce on the soft soil (passive), the
#: wheel hop under a held body (variable).
FIG13_BANDS: dict[str, tuple[float, float]] = {"passive": (0.3, 1.5), "variable": (1.0, 5.0)}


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


def spectrum_peaks(signal: np.ndarray, rate_hz: float, band: tuple[float, float], count: int) -> list[Peak]:
    """The ``count`` largest local maxima of :func:`amplitude_spectrum` in ``band`` [Hz], by frequency.

    This is how the paper reads its Fig. 13; give it a record of :data:`FIG13_SECONDS` to compare
    amplitudes with :data:`PAPER_FIG13`. With no local maximum in the band (a band at a spectrum's
    edge), its largest bin.
    """
    freq, amp = amplitude_spectrum(signal, rate_hz)
    keep = np.flatnonzero((freq >= band[0]) & (freq <= band[1]))
    if keep.size == 0:
        raise ValueError(f"no frequency of a {len(signal)}-sample record at {rate_hz} Hz lies in {band} Hz")
    from scipy.signal import find_peaks  # here, not at import: scipy.signal takes ~2 s to load

    idx, _ = find_peaks(amp[keep])
    idx = keep[idx] if idx.size else keep[[int(np.argmax(amp[keep]))]]
    top = idx[np.argsort(amp[idx])[::-1][:count]]
    return sorted(Peak(float(freq[i]), float(amp[i])) for i in top)
