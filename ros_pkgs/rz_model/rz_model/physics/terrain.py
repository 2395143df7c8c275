"""Stochastic terrain: an ISO 8608 height profile and a peak-friction profile tied to it.

Heights here are REP 103 heights (z up, metres); the dynamics take
``z_g = -height`` (see :mod:`rz_model.parameters.conventions`).

The height profile is a sum of sinusoids (ISO 8608:2016, annex on profile
generation): ``h(x) = sum_i sqrt(2 G_d(n_i) dn) cos(2 pi n_i x + phi_i)`` with
phases uniform on [0, 2 pi) from a seeded generator, over the band
``[min_frequency, max_frequency]``.  The n_i are the harmonics of the profile
length, so one inverse real FFT evaluates the sum exactly on the grid and the
profile is periodic: a run longer than the profile wraps without a seam.

Peak friction (the paper's Fig. 5 and its ref [17]): hollows hold more
moisture, so mu_px is lower there.  We model
``mu_px = mu_mean (1 + variation tanh(u))`` with
``u = rho h / sigma_h + sqrt(1 - rho^2) e``, where ``e`` is an independent
standardised profile of the same spectrum.  It is bounded in
``mu_mean (1 +- variation)`` and correlates with height with coefficient
about ``rho``.  Like the paper, this is for demonstration; terramechanics has
no measured statistics of mu_px.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rz_model.errors import ParameterError
from rz_model.parameters.params import ValidatedParams, ranged

__all__ = ["ISO_8608_CLASSES", "TerrainParams", "TerrainProfile", "generate_terrain", "iso8608_psd"]

ISO_8608_CLASSES: dict[str, float] = {
    # Geometric mean of G_d(n0) per class [m^3], n0 = 0.1 cycles/m (ISO 8608:2016, Table 1).
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}


@dataclass(frozen=True)
class TerrainParams(ValidatedParams):
    """Roughness class, spectral shape, grid and friction statistics of a terrain."""

    PREFIX: ClassVar[str] = "terrain"

    terrain_class: str = "E"
    roughness: float = ranged(0.0, 0.0, 1.0, unit="m^3", doc="G_d(n0) in place of the class's geometric mean "
                              "(a roughness between the classes); 0 = the class's")
    reference_frequency: float = ranged(0.1, 0.0, 10.0, low_open=True, unit="cycles/m", doc="n0 of ISO 8608")
    waviness: float = ranged(2.0, 0.5, 4.0, unit="1", doc="w, PSD slope exponent")
    min_frequency: float = ranged(0.05, 0.0, 100.0, low_open=True, unit="cycles/m", doc="lowest spatial frequency")
    max_frequency: float = ranged(10.0, 0.0, 1000.0, low_open=True, unit="cycles/m", doc="highest spatial frequency")
    spacing: float = ranged(0.01, 1e-4, 1.0, unit="m", doc="grid step of the generated profile")
    length: float = ranged(2000.0, 1.0, 1e7, unit="m", doc="profile length before it repeats")
    seed: int = 0
    friction_mean: float = ranged(0.0, 0.0, 3.0, unit="1",
                                  doc="mean peak friction mu_px; 0 derives it from the soil (Mohr-Coulomb)")
    friction_variation: float = ranged(0.2, 0.0, 0.95, unit="1", doc="relative half-range of mu_px")
    friction_height_correlation: float = ranged(0.8, 0.0, 1.0, unit="1", doc="rho between mu_px and height")

    @property
    def reference_psd(self) -> float:
        """G_d(n0) [m^3]: ``roughness`` if set, else the class's geometric mean."""
        return self.roughness or ISO_8608_CLASSES[self.terrain_class]

    def cross_check(self) -> None:
        """Refuse an unknown ISO 8608 class, a negative or non-integer seed and a reversed frequency band."""
        if self.terrain_class not in ISO_8608_CLASSES:
            raise ParameterError("terrain.terrain_class", self.terrain_class, "one of " + ", ".join(ISO_8608_CLASSES))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("terrain.seed", self.seed, "an integer >= 0")
        if self.max_frequency <= self.min_frequency:
            raise ParameterError("terrain.max_frequency", self.max_frequency,
                                 f"> terrain.min_frequency ({self.min_frequency:g})")
        nyquist = 0.5 / self.spacing
        if self.max_frequency >= nyquist:
            raise ParameterError("terrain.max_frequency", self.max_frequency,
                                 f"< the grid's Nyquist frequency 1/(2 spacing) = {nyquist:g} cycles/m")
        if self.min_frequency < 1.0 / self.length:
            raise ParameterError("terrain.min_frequency", self.min_frequency,
                                 f">= 1/length = {1.0 / self.length:g} cycles/m")


def iso8608_psd(spatial_frequency: np.ndarray | float, terrain_class: str, reference_frequency: float = 0.1,
                waviness: float = 2.0) -> np.ndarray:
    """One-sided displacement PSD G_d(n) [m^3] of an ISO 8608 class: G_d(n0) (n / n0)^-w."""
    ratio = np.asarray(spatial_frequency, dtype=float) / reference_frequency
    psd: np.ndarray = ISO_8608_CLASSES[terrain_class] * ratio ** (-waviness)
    return psd


@dataclass(frozen=True)
class TerrainProfile:
    """A periodic terrain on a uniform grid.

    Attributes:
        spacing: Grid step [m].
        height: Height at ``x = i * spacing`` [m], REP 103 (up positive).
        peak_friction: mu_px on the same grid.
    """

    spacing: float
    height: np.ndarray
    peak_friction: np.ndarray

    @property
    def length(self) -> float:
        """Period of the profile [m]."""
        return self.spacing * self.height.size

    @property
    def x(self) -> np.ndarray:
        """Grid positions [m]."""
        return np.arange(self.height.size) * self.spacing

    def height_at(self, x: np.ndarray | float) -> np.ndarray:
        """Height [m] at distance ``x`` along the track, linearly interpolated, wrapping around."""
        return self._periodic(self.height, x)

    def _periodic(self, values: np.ndarray, x: np.ndarray | float) -> np.ndarray:
        # The grid is uniform, so the interval is found by division: O(len(x)), where np.interp
        # with ``period`` sorts the whole profile on every call (the live simulator's hot spot).
        pos = np.asarray(x, dtype=float) / self.spacing
        base = np.floor(pos)
        frac = pos - base
        i = base.astype(np.int64) % values.size
        j = np.where(i + 1 == values.size, 0, i + 1)
        height: np.ndarray = values[i] * (1.0 - frac) + values[j] * frac
        return height

    def enveloped(self, length: float) -> TerrainProfile:
        """The profile as a tire with a flat contact of ``length`` metres feels it.

        A tire cannot follow wavelengths shorter than its contact patch; the
        simplest enveloping model averages the profile (and the friction) over
        the contact length.  On the periodic grid the moving average is exact
        in the frequency domain: a multiplication by ``sinc(n * length)``.
        """
        if length <= self.spacing:
            return self
        n = self.height.size
        kernel = np.sinc(np.fft.rfftfreq(n, self.spacing) * length)
        height = np.fft.irfft(np.fft.rfft(self.height) * kernel, n)
        friction = np.fft.irfft(np.fft.rfft(self.peak_friction) * kernel, n)
        return TerrainProfile(spacing=self.spacing, height=height, peak_friction=friction)

    def friction_at(self, x: np.ndarray | float) -> np.ndarray:
        """mu_px at distance ``x``, linearly interpolated, wrapping around."""
        return self._periodic(self.peak_friction, x)


def _sum_of_sinusoids(params: TerrainParams, rng: np.random.Generator) -> np.ndarray:
    n_points = round(params.length / params.spacing)
    n_points += n_points % 2
    length = n_points * params.spacing
    freq = np.arange(n_points // 2 + 1) / length
    band = (freq >= params.min_frequency) & (freq <= params.max_frequency)
    amplitude = np.zeros_like(freq)
    scale = params.reference_psd / ISO_8608_CLASSES[params.terrain_class]  # 1 unless roughness is set
    amplitude[band] = np.sqrt(2.0 * scale * iso8608_psd(freq[band], params.terrain_class, params.reference_frequency,
                                                        params.waviness) / length)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=freq.size)
    spectrum = 0.5 * n_points * amplitude * np.exp(1j * phase)  # irfft scales by 1/N and doubles the one-sided terms
    return np.fft.irfft(spectrum, n_points)


def generate_terrain(params: TerrainParams, friction_mean: float) -> TerrainProfile:
    """Generate the height and peak-friction profile of ``params`` from its seed.

    Args:
        params: Class, band, grid and seed.
        friction_mean: mu_mean [-], used when ``params.friction_mean`` is 0
            (callers pass the soil's Mohr-Coulomb estimate).
    """
    mean = params.friction_mean or friction_mean
    if not 0.0 < mean <= 3.0:
        raise ParameterError("terrain.friction_mean", mean, "in (0, 3]")
    rng = np.random.default_rng(params.seed)
    height = _sum_of_sinusoids(params, rng)
    independent = _sum_of_sinusoids(params, rng)
    rho = params.friction_height_correlation
    u = rho * height / height.std() + np.sqrt(1.0 - rho * rho) * independent / independent.std()
    friction = mean * (1.0 + params.friction_variation * np.tanh(u))
    return TerrainProfile(spacing=params.spacing, height=height, peak_friction=friction)
