"""load_series against rosbags: the same stamps, log times and values for every per-corner topic of the sample bags.

Oracle: rosbags' AnyReader and its own deserializer, message by message (not our reader or rz_cdr's decoders,
which load_series uses for the per-corner types).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from rz_bag.series import load_series

pytestmark = pytest.mark.offline

SAMPLES = Path(__file__).parents[2] / "bags" / "samples"


def _row(msg: Any) -> list[float]:
    if hasattr(msg, "position"):
        return [*msg.position, *msg.velocity, *msg.effort]
    if hasattr(msg, "wrench"):
        return [msg.wrench.force.z]
    return [msg.vector.x, msg.vector.y, msg.vector.z]


@pytest.mark.parametrize("name", ["passive", "active"])
def test_every_per_corner_topic_reads_as_rosbags_reads_it(name: str) -> None:
    series, events = load_series(SAMPLES / name)
    seen = set()
    with AnyReader([SAMPLES / name]) as reader:
        for conn in reader.connections:
            if conn.topic == "/diagnostics":
                continue
            seen.add(conn.topic)
            stamps, logs, rows = [], [], []
            for _, log_time, raw in reader.messages([conn]):
                msg = reader.deserialize(raw, conn.msgtype)
                stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
                logs.append(log_time)
                rows.append(_row(msg))
            got = series[conn.topic]
            assert got.type == conn.msgtype
            assert got.stamps_ns.tolist() == stamps, conn.topic
            assert got.log_times_ns.tolist() == logs, conn.topic
            assert got.values.tolist() == rows, conn.topic  # to the bit
            assert np.isfinite(got.values).all()
    assert seen == set(series) and len(seen) >= 7  # travel, truth, state, R_z, friction, margins, limits
    assert events  # the diagnostics, read by rosbags as before
