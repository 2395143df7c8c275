"""Excursion counting and alarm detection quality."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.reference.metrics import detection_quality, excursions, runs

pytestmark = pytest.mark.offline


def test_runs_and_excursions() -> None:
    margin = np.array([1, -1, -1, 2, -3, 4, -1, -1, -1], dtype=float)
    assert runs(margin < 0).tolist() == [[1, 3], [4, 5], [6, 9]]
    ex = excursions(margin, 0.001)
    assert ex.count == 3 and ex.time == pytest.approx(0.006) and ex.durations == pytest.approx([0.002, 0.001, 0.003])


def test_detection_quality_counts_hits_misses_false_alarms_and_delay() -> None:
    dt = 0.001
    margin = np.ones(1000)
    margin[100:150] = -1  # 50 ms crossing, alarmed 4 ms late
    margin[300:330] = -1  # 30 ms crossing, missed
    margin[500:505] = -1  # 5 ms crossing: too short to require
    alarm = np.zeros(1000, dtype=bool)
    alarm[104:160] = True
    alarm[800:820] = True  # nothing there: a false alarm
    q = detection_quality(margin, alarm, dt, min_duration=0.02)
    assert (q.true_crossings, q.detected, q.alarms, q.false_alarms) == (2, 1, 2, 1)
    assert q.recall == 0.5 and q.precision == 0.5
    assert q.delays == pytest.approx([0.004])
