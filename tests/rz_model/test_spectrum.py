"""Dominant frequencies of R_z against the paper's Fig. 13."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.parameters.params import SuspensionParams
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.reference.spectrum import amplitude_spectrum, dominant_peaks

pytestmark = pytest.mark.offline


@pytest.mark.parametrize(("mode", "expected_hz"), [("passive", 0.80), ("active", 2.10)])
def test_dominant_frequency_matches_the_paper(mode: str, expected_hz: float) -> None:
    run = drive(Scenario(suspension=SuspensionParams(mode=mode)), 600.0)
    peak = dominant_peaks(run.trajectory.normal_reaction, 1000.0, count=1)[0]
    assert peak.frequency == pytest.approx(expected_hz, abs=0.1)


def test_amplitude_spectrum_reads_a_sinusoid() -> None:
    t = np.arange(10000) / 1000.0
    freq, amp = amplitude_spectrum(13751.0 + 1440.0 * np.sin(2 * np.pi * 0.8 * t), 1000.0)
    assert amp[0] == pytest.approx(13751.0)
    i = int(np.argmax(amp[1:])) + 1
    assert freq[i] == pytest.approx(0.8)
    assert amp[i] == pytest.approx(1440.0, rel=1e-6)
