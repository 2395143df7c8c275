"""ISO 8608 terrain and the peak-friction profile."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.signal import welch

from rz_model.errors import ParameterError
from rz_model.physics.terrain import ISO_8608_CLASSES, TerrainParams, generate_terrain, iso8608_psd

pytestmark = pytest.mark.offline


@pytest.mark.parametrize("terrain_class", ["A", "D", "E", "H"])
def test_profile_psd_matches_the_class_over_the_band(terrain_class: str) -> None:
    params = TerrainParams(terrain_class=terrain_class, length=20000.0, seed=11)
    profile = generate_terrain(params, 0.5)
    freq, psd = welch(profile.height, fs=1.0 / params.spacing, nperseg=2**15)
    edges = np.geomspace(params.min_frequency, params.max_frequency, 13)  # half-octave bands
    for lo, hi in itertools.pairwise(edges):
        band = (freq >= lo) & (freq < hi)
        ratio = psd[band].mean() / iso8608_psd(freq[band], terrain_class).mean()
        assert 1 / 1.5 <= ratio <= 1.5, (lo, hi, ratio)


def test_class_means_are_the_geometric_means_not_the_upper_limits() -> None:
    assert ISO_8608_CLASSES["A"] == 16e-6
    assert ISO_8608_CLASSES["H"] == 262144e-6


def test_profile_is_reproducible_from_its_seed() -> None:
    a = generate_terrain(TerrainParams(seed=4, length=500.0), 0.5)
    b = generate_terrain(TerrainParams(seed=4, length=500.0), 0.5)
    c = generate_terrain(TerrainParams(seed=5, length=500.0), 0.5)
    assert np.array_equal(a.height, b.height) and np.array_equal(a.peak_friction, b.peak_friction)
    assert not np.allclose(a.height, c.height)


def test_friction_is_bounded_and_lower_in_hollows() -> None:
    params = TerrainParams(seed=2, length=5000.0, friction_variation=0.25)
    profile = generate_terrain(params, 0.4)
    assert profile.peak_friction.min() >= 0.4 * 0.75 and profile.peak_friction.max() <= 0.4 * 1.25
    assert np.corrcoef(profile.height, profile.peak_friction)[0, 1] > 0.6
    hollows = profile.height < np.quantile(profile.height, 0.1)
    humps = profile.height > np.quantile(profile.height, 0.9)
    assert profile.peak_friction[hollows].mean() < profile.peak_friction[humps].mean()


def test_profile_wraps_without_a_seam() -> None:
    profile = generate_terrain(TerrainParams(length=300.0), 0.5)
    step = np.abs(np.diff(profile.height)).max()
    assert abs(profile.height_at(profile.length) - profile.height[0]) < 1e-12
    assert abs(profile.height[-1] - profile.height[0]) <= 2 * step


def test_fig_5_section() -> None:
    profile = generate_terrain(TerrainParams(), 0.27)
    x = np.linspace(0.0, 10.0, 1001)
    assert profile.height_at(x).shape == profile.friction_at(x).shape == x.shape


def test_bad_terrain_parameters() -> None:
    with pytest.raises(ParameterError, match=r"terrain\.terrain_class must be one of"):
        TerrainParams(terrain_class="Z")
    with pytest.raises(ParameterError, match="Nyquist"):
        TerrainParams(spacing=0.1, max_frequency=10.0)


def test_enveloping_averages_out_wavelengths_of_the_contact_length() -> None:
    profile = generate_terrain(TerrainParams(length=2000.0, seed=1), 0.5)
    smooth = profile.enveloped(0.35)
    freq, raw_psd = welch(profile.height, fs=100.0, nperseg=2**14)
    _, env_psd = welch(smooth.height, fs=100.0, nperseg=2**14)
    low = (freq > 0.1) & (freq < 0.3)
    near_null = (freq > 2.7) & (freq < 3.0)  # sinc null at 1/0.35 m = 2.86 cycles/m
    assert env_psd[low].mean() / raw_psd[low].mean() > 0.98
    assert env_psd[near_null].mean() / raw_psd[near_null].mean() < 0.01
