"""Frequency-domain reading of R_z (the paper's Fig. 13).

Two readings: :func:`spectrum_peaks` reads a record as the paper's Fig. 13 does (the single-sided
amplitude spectrum of one record, whose amplitudes depend on its length: the paper's is 10 s), and
:func:`dominant_peaks` reads a long record's stable peaks (a Welch average, RMS-equivalent amplitudes).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["FIG13_BANDS", "FIG13_SECONDS", "PAPER_FIG13", "Peak", "amplitude_spectrum", "dominant_peaks",
           "fig13_reading", "paper_curve", "spectrum_peaks"]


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
    idx = _strongest(psd, find_peaks(psd)[0], np.arange(psd.size), count)
    df = freq[1] - freq[0]
    return [Peak(float(freq[i]), float(np.sqrt(2.0 * psd[i] * df))) for i in idx]


def _strongest(values: np.ndarray, peaks: np.ndarray, candidates: np.ndarray, count: int) -> np.ndarray:
    """The ``count`` largest of ``peaks`` (indices of local maxima of ``values``), strongest first; with no
    peak, the largest of ``candidates``."""
    if peaks.size == 0:
        peaks = candidates[[int(np.argmax(values[candidates]))]]
    return peaks[np.argsort(values[peaks])[::-1][:count]]


def paper_curve(mode: str) -> str:
    """Which of :data:`PAPER_FIG13`'s curves a suspension mode compares with: ``passive``, else ``variable``
    (semi-active and active damping, which the paper holds the sprung mass still with)."""
    return "passive" if mode == "passive" else "variable"


def spectrum_peaks(signal: np.ndarray, rate_hz: float, band: tuple[float, float], count: int) -> list[Peak]:
    """The ``count`` largest local maxima of :func:`amplitude_spectrum` in ``band`` [Hz], by frequency.

    This is how the paper reads its Fig. 13 (:func:`fig13_reading` applies it to the paper's record
    length and bands). A bin at the band's edge counts when it is a maximum of the whole spectrum;
    with no maximum in the band, its largest bin. A record whose bins miss the band gives none.

    Raises:
        ValueError: ``count`` below 1, or a band whose low end is not below its high end.
    """
    if count < 1 or not band[0] < band[1]:
        raise ValueError(f"count {count} must be >= 1 and band {band} must run from low to high")
    freq, amp = amplitude_spectrum(signal, rate_hz)
    inside = (freq >= band[0]) & (freq <= band[1])
    if not inside.any():
        return []
    from scipy.signal import find_peaks  # here, not at import: scipy.signal takes ~2 s to load

    maxima = find_peaks(amp)[0]
    top = _strongest(amp, maxima[inside[maxima]], np.flatnonzero(inside), count)
    return sorted(Peak(float(freq[i]), float(amp[i])) for i in top)


def fig13_reading(truth: np.ndarray, rate_hz: float, mode: str) -> tuple[float, list[Peak]]:
    """A drive's true R_z read as the paper reads its Fig. 13: its first :data:`FIG13_SECONDS` (the whole
    record if shorter), in the band of the mode's curve, one peak for each of the paper's.

    Returns:
        (the seconds read, the peaks by frequency): compare amplitudes with the paper's only at 10 s.
    """
    first = np.asarray(truth, dtype=float)[: round(FIG13_SECONDS * rate_hz)]
    curve = paper_curve(mode)
    return first.size / rate_hz, spectrum_peaks(first, rate_hz, FIG13_BANDS[curve], len(PAPER_FIG13[curve]))
