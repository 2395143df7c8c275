"""The simulator's pace and lockstep gate, in-process: what is due when, and how far ahead of its consumers."""

from __future__ import annotations

import pytest

from sim_publisher.schedule import LockstepGate, Pace, sample_index, window_samples

pytestmark = pytest.mark.offline


def test_the_pace_follows_the_real_time_factor_up_to_the_burst_and_the_end() -> None:
    pace = Pace(rate_hz=1000.0, real_time_factor=1.0, total=5000, max_burst=200)
    assert pace.due(0.0, 0) == 1  # the first sample at once
    assert pace.due(0.05, 1) == 50  # 51 due after 50 ms, one already out
    assert pace.due(2.0, 100) == 200  # late: a burst, capped
    assert pace.due(10.0, 4950) == 50  # never past the drive
    assert pace.due(10.0, 5000) == 0
    assert Pace(1000.0, 2.0, None, 200).due(0.05, 0) == 101  # twice as fast; no end
    assert Pace(1000.0, 0.0, 300, 200).due(0.0, 150) == 150  # no pace: as many as allowed, to the end


def test_the_gate_lets_the_simulator_run_a_window_ahead_of_the_slowest_consumer() -> None:
    gate = LockstepGate(["/fl/observer", "/fl/monitor", "/recorder"], window=50, timeout=10.0, now=0.0)
    assert not gate.ready() and gate.limit() == 0 and gate.waiting_on() == ("/fl/observer", None)
    for name in ("/fl/observer", "/fl/monitor"):
        gate.report(name, -1, 1.0)
    assert not gate.ready() and gate.waiting_on() == ("/recorder", None)
    assert gate.report("/recorder", -1, 1.5)  # every consumer ready for sample 0: the slowest moved on
    assert gate.ready() and gate.limit() == 50  # samples 0..49 may go out
    assert gate.report("/fl/observer", 24, 2.0) is False  # the slowest has not moved yet
    assert gate.report("/fl/monitor", 24, 2.0) is False
    assert gate.waiting_on() == ("/recorder", -1)
    assert gate.report("/recorder", 24, 2.1) and gate.limit() == 75
    assert not gate.report("/recorder", 20, 2.2)  # progress never goes back
    assert not gate.report("/someone/else", 1000, 2.3)  # not a consumer: ignored
    assert gate.caught_up(24) and not gate.caught_up(25)


def test_the_gate_says_when_a_consumer_has_stalled_and_which() -> None:
    gate = LockstepGate(["/fl/observer", "/fl/monitor"], window=50, timeout=2.0, now=0.0)
    gate.report("/fl/observer", 99, 10.0)
    gate.report("/fl/monitor", 99, 10.0)
    gate.report("/fl/observer", 149, 10.5)  # the monitor, downstream, makes no progress
    assert not gate.stalled(12.0) and gate.stalled(12.01)  # 2 s after the slowest last moved
    assert gate.waited(12.5) == pytest.approx(2.5)
    assert gate.waiting_on() == ("/fl/monitor", 99)
    assert gate.waiting_on(149) == ("/fl/monitor", 99)  # the observer is done with the last sample published


def test_a_stalled_upstream_consumer_is_named_before_the_ones_that_follow_it() -> None:
    """The observer stops at 120; the recorder, which follows it, was still writing 99 and stops there too."""
    gate = LockstepGate(["/fl/observer", "/fl/monitor", "/recorder"], window=50, timeout=2.0, now=0.0)
    for name, index in (("/fl/observer", 120), ("/fl/monitor", 120), ("/recorder", 99)):
        gate.report(name, index, 1.0)
    assert gate.stalled(3.5) and gate.limit() == 150
    assert gate.waiting_on() == ("/recorder", 99)  # the slowest
    assert gate.waiting_on(149) == ("/fl/observer", 120)  # the cause: upstream, and not done with what went out
    for name in ("/fl/observer", "/fl/monitor"):
        gate.report(name, 149, 4.0)  # now the recorder alone has stopped
    assert gate.waiting_on(149) == ("/recorder", 99)


def test_the_window_and_the_sample_index() -> None:
    assert window_samples(0.05, 1000.0, 1000) == 50
    assert window_samples(0.05, 20.0, 1000) == 2  # at least 2 samples
    assert window_samples(1.0, 10_000.0, 1000) == 500  # at most half the reader history
    start, step = 1_000_000_000, 1_000_000
    assert sample_index(start - step, start, step) == -1  # the clock just before the first sample
    assert sample_index(start + 41 * step + step // 3, start, step) == 41
    assert sample_index(start + 41 * step + 2 * step // 3, start, step) == 42
    with pytest.raises(ValueError, match="at least one consumer"):
        LockstepGate([], 50, 1.0, 0.0)
