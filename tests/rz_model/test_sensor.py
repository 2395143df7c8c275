"""The travel sensor's bias, drift and slower sample rate (plant imperfections the observer does not know)."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.errors import ParameterError
from rz_model.physics.sensor import SensorParams, TravelSensor

pytestmark = pytest.mark.offline


def test_defaults_read_as_before() -> None:
    travel = np.linspace(-0.01, 0.01, 1000)
    reading = TravelSensor(SensorParams(seed=4)).measure(travel)
    noise = np.random.default_rng(4).normal(0.0, 5e-5, travel.size)
    assert np.array_equal(reading, travel + noise)


def test_bias_is_a_constant_offset_and_keeps_the_noise() -> None:
    travel = np.sin(np.arange(2000) / 50.0) * 0.02
    plain = TravelSensor(SensorParams(seed=2)).measure(travel)
    biased = TravelSensor(SensorParams(seed=2, bias=0.002)).measure(travel)
    assert np.allclose(biased - plain, 0.002, rtol=0, atol=1e-15)


def test_drift_is_a_random_walk_of_the_stated_density_and_continues_across_blocks() -> None:
    rate, seconds, drift = 1000.0, 20.0, 1e-4
    n = int(rate * seconds)
    runs = np.zeros((200, n))
    ends = []
    for seed in range(200):
        sensor = TravelSensor(SensorParams(noise_std=0.0, drift=drift, seed=seed), rate)
        runs[seed] = sensor.measure(np.zeros(n))
        ends.append(runs[seed, -1])
    # the walk's variance after t seconds is drift^2 t
    assert np.std(ends) == pytest.approx(drift * np.sqrt(seconds), rel=0.15)
    whole = TravelSensor(SensorParams(noise_std=1e-5, drift=drift, seed=9), rate).measure(np.zeros(3000))
    blocks = TravelSensor(SensorParams(noise_std=1e-5, drift=drift, seed=9), rate)
    joined = np.concatenate([blocks.measure(np.zeros(1000)), blocks.measure(np.zeros(2000))])
    assert np.allclose(joined, whole, rtol=0, atol=1e-15)  # the cumulative sum restarts: rounding only
    noise_only = TravelSensor(SensorParams(noise_std=1e-5, seed=9), rate).measure(np.zeros(3000))
    assert np.std(whole - noise_only) > 0 and np.all(np.abs(np.diff(whole - noise_only)) < 2e-5)


@pytest.mark.parametrize(("sensor_hz", "step"), [(1000.0, 1), (500.0, 2), (200.0, 5), (0.0, 1)])
def test_a_slower_sensor_reads_every_step_th_plant_sample(sensor_hz: float, step: int) -> None:
    sensor = TravelSensor(SensorParams(noise_std=0.0, rate_hz=sensor_hz), 1000.0)
    assert sensor.decimation == step
    travel = np.arange(250, dtype=float)
    first = 250 * 3 + 1  # a block that does not start on the sensor's grid
    at, reading = sensor.run(travel, first)
    assert np.all((first + at) % step == 0)
    assert np.array_equal(reading, travel[at])
    assert at.size in (250 // step, 250 // step + 1)


def test_sensor_parameters_are_validated() -> None:
    with pytest.raises(ParameterError, match=r"sensor.bias must be in \[-0.1, 0.1\], got 0.5"):
        SensorParams(bias=0.5)
    with pytest.raises(ParameterError, match=r"sensor.drift must be in \[0, 0.01\], got -1"):
        SensorParams(drift=-1.0)
    with pytest.raises(ParameterError, match=r"sensor.rate_hz must be 0 or rate_hz / n .*got 300"):
        TravelSensor(SensorParams(rate_hz=300.0), 1000.0)
    with pytest.raises(ParameterError, match=r"sensor.rate_hz must be 0 or rate_hz / n .*got 2000"):
        TravelSensor(SensorParams(rate_hz=2000.0), 1000.0)
