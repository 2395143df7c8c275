"""The simulator's samples, one at a time: the same drive as the block simulation, windows and states at their rates."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.parameters.params import SuspensionMode
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.stream import CornerStream
from sim_publisher.corner_samples import BLOCK, CornerSamples

pytestmark = pytest.mark.offline


def _samples(state_every: int = 10, friction_every: int = 10) -> CornerSamples:
    scenario = Scenario()  # the default drive; a noiseless sensor reads the true travel
    sensor = TravelSensor(SensorParams(noise_std=0.0, resolution=0.0), scenario.rate_hz)
    stream = CornerStream(scenario, terrain_for(scenario))
    return CornerSamples(stream, sensor, None, scenario.suspension.mode is not SuspensionMode.PASSIVE, state_every,
                         friction_every)


def test_samples_one_by_one_are_the_block_simulation_across_blocks() -> None:
    scenario = Scenario()
    stream = CornerStream(scenario, terrain_for(scenario))
    blocks = [stream.next_block(BLOCK).trajectory for _ in range(3)]  # the simulator's own block size
    truth = np.concatenate([t.normal_reaction for t in blocks])[:2 * BLOCK + 7]
    travel = np.concatenate([t.travel for t in blocks])[:2 * BLOCK + 7]
    samples = _samples()
    got = [samples.next(k) for k in range(2 * BLOCK + 7)]
    assert np.array_equal([s.truth for s in got], truth)
    assert np.array_equal([s.reading for s in got], travel)
    assert all(s.accel is None for s in got)


def test_windows_and_states_come_at_their_rates_and_the_window_is_min_mean_max() -> None:
    scenario = Scenario()
    friction = CornerStream(scenario, terrain_for(scenario)).next_block(40).peak_friction
    samples = _samples(state_every=4, friction_every=10)
    got = [samples.next(k) for k in range(40)]
    assert [k for k, s in enumerate(got) if s.friction is not None] == [9, 19, 29, 39]
    assert [k for k, s in enumerate(got) if s.state is not None] == list(range(0, 40, 4))
    window = friction[10:20]
    assert got[19].friction == pytest.approx((window.min(), window.mean(), window.max()))


def test_a_sample_out_of_order_is_refused() -> None:
    samples = _samples()
    samples.next(0)
    with pytest.raises(ValueError, match="sample 5 asked for, sample 1 is next"):
        samples.next(5)


def test_a_block_simulated_ahead_gives_the_same_samples() -> None:
    """prefetch() (the simulator's, one corner per wake-up) simulates the same blocks, only earlier."""
    plain, ahead = _samples(), _samples()
    expected = [plain.next(k) for k in range(3 * BLOCK + 11)]
    got, ahead_at = [], []
    for k in range(3 * BLOCK + 11):
        got.append(ahead.next(k))
        if ahead.remaining in (BLOCK // 2, 1) and not ahead.prefetched:  # mid-block, or just before the end
            ahead.prefetch()
            ahead.prefetch()  # a second call simulates nothing more
            ahead_at.append(ahead.remaining)
    assert got == expected
    assert ahead_at == [BLOCK // 2] * 3  # the next block was simulated ahead in every block
