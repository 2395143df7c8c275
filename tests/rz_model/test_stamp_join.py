"""StampJoin: the monitor's three inputs, arriving in any cross-topic order, give the block path's margins."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.monitoring.alarms import AlarmParams
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.stamp_join import Released, StampJoin

pytestmark = pytest.mark.offline

MS = 1_000_000
N = 600


def _streams(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """R_z at 1 kHz (stamps, values, sigma) and friction windows at 100 Hz, stamped at each window's end."""
    rng = np.random.default_rng(seed)
    stamps = 10_000 * MS + np.arange(N) * MS
    r_z = 13751.0 + np.cumsum(rng.normal(0.0, 300.0, N))  # wanders across the boundaries
    sigma = np.abs(rng.normal(200.0, 30.0, N))
    f_stamps = stamps[9::10]
    friction = rng.uniform(0.05, 0.6, f_stamps.size)  # low ones move the traction limit a lot
    return stamps, r_z, sigma, f_stamps, friction


def _arrivals(seed: int, lag: int) -> list[tuple[str, int]]:
    """Every message once, each topic in order, the topics interleaved at random: any one may run ``lag`` behind."""
    rng = np.random.default_rng(seed + 1000)
    stamps, _, _, f_stamps, _ = _streams(seed)
    queues = {"r_z": list(range(N)), "sigma": list(range(N)), "friction": list(range(f_stamps.size))}
    due = {"r_z": stamps, "sigma": stamps, "friction": f_stamps}
    delay = {topic: int(rng.integers(0, lag + 1)) * MS for topic in queues}
    out = []
    while any(queues.values()):
        # the next message of each topic, at its stamp plus a random delay of its own topic
        ready = [(due[t][q[0]] + delay[t] + int(rng.integers(0, 3 * MS)), t) for t, q in queues.items() if q]
        _, topic = min(ready)
        out.append((topic, queues[topic].pop(0)))
        if rng.random() < 0.05:
            delay = {t: int(rng.integers(0, lag + 1)) * MS for t in queues}
    return out


def _live(seed: int, arrivals: list[tuple[str, int]], join: bool) -> list[tuple[int, tuple[float, ...]]]:
    stamps, r_z, sigma, f_stamps, friction = _streams(seed)
    pipeline = MonitorPipeline(Scenario(), AlarmParams(), 1000.0)
    stamp_join = StampJoin()
    windows = []

    def take(samples: list[Released]) -> None:
        for stamp, value in samples:
            window, _ = pipeline.step(stamp // 10**9, stamp % 10**9, value, stamp * 1e-9)
            assert window is not None
            windows.append((stamp, tuple(window.margins)))

    for topic, i in arrivals:
        if topic == "friction":
            pipeline.friction(int(f_stamps[i]) // 10**9, int(f_stamps[i]) % 10**9, float(friction[i]))
            if join:
                take(stamp_join.friction(int(f_stamps[i]), True, True))
        elif topic == "sigma":
            pipeline.sigma_sample(int(stamps[i]) // 10**9, int(stamps[i]) % 10**9, float(sigma[i]))
            if join:
                take(stamp_join.sigma(int(stamps[i]), True, True))
        else:
            take(stamp_join.step(int(stamps[i]), float(r_z[i]), True, True) if join
                 else [Released(int(stamps[i]), float(r_z[i]))])
    take(stamp_join.clock(int(stamps[-1]) + 2 * 10**9, True, True))  # the drive's end: the last samples go on
    return windows


def _in_stamp_order(seed: int) -> list[tuple[str, int]]:
    """The order of a perfect wire: each sample's sigma, and each friction window, before the R_z of its stamp."""
    stamps, _, _, f_stamps, _ = _streams(seed)
    keyed = [(int(s), 0, "friction", i) for i, s in enumerate(f_stamps)]
    keyed += [(int(s), 1, "sigma", i) for i, s in enumerate(stamps)]
    keyed += [(int(s), 2, "r_z", i) for i, s in enumerate(stamps)]
    return [(topic, i) for _, _, topic, i in sorted(keyed)]


@pytest.mark.parametrize("seed", range(5))
def test_any_cross_topic_order_gives_the_margins_of_stamp_order(seed: int) -> None:
    stamps, r_z, sigma, f_stamps, friction = _streams(seed)
    ideal = _live(seed, _in_stamp_order(seed), join=False)
    block = MonitorPipeline(Scenario(), AlarmParams(), 1000.0).run(stamps, r_z, f_stamps, friction, sigma)
    expected = np.column_stack([block["bearing_margin"], block["traction_margin"], block["steering_margin"]])
    assert np.allclose(np.array([m for _, m in ideal]), expected, rtol=0.0, atol=1e-9)  # and rz analyze's
    for lag in (0, 5, 40):
        joined = _live(seed, _arrivals(seed, lag), join=True)
        assert [s for s, _ in joined] == stamps.tolist()  # every sample once, in stamp order
        assert joined == ideal, lag  # to the bit


def test_without_the_join_a_late_friction_window_changes_the_margins() -> None:
    """The oracle can fail: taken on arrival, late friction and sigma give other margins than stamp order."""
    assert _live(0, _arrivals(0, 40), join=False) != _live(0, _in_stamp_order(0), join=False)


def test_a_sample_whose_inputs_never_come_goes_on_after_the_flush_time() -> None:
    join = StampJoin(flush_after_s=1.0)
    assert join.step(5 * MS, 1.0, True, True) == [] and join.held == 1
    assert join.clock(1004 * MS, True, True) == [] and join.held == 1
    assert join.clock(1005 * MS, True, True) == [(5 * MS, 1.0)] and join.flushed == 1
    assert join.step(6 * MS, 2.0, False, False) == [(6 * MS, 2.0)]  # nothing to wait for: at once
