"""A recorded drive whose travel has every kind of fault, written with the project's BagWriter.

The travel comes from a library simulation (active suspension, class D, sigma_L 0.05 mm) and is
encoded as the simulated corner encodes it; into it go, far enough apart for the estimate to
settle in between: NaN travel, a NaN damper force, a travel out of range, a message without
effort, one for another joint, a malformed message, a duplicate, a stamp from the past, a
nanosec of 1e9, a jittered stamp, a 0.3 s dropout and 0.5 s at 500 Hz.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from pathlib import Path

from rz_bag.metadata import TopicInfo
from rz_bag.writer import BagWriter
from rz_cdr.codec import encode_joint_state, encode_wrench_stamped
from rz_model.parameters.params import SuspensionMode
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams

T0_NS = 1_700_000_000 * 1_000_000_000
MS = 1_000_000
JOINT = b"fl_suspension"
TRAVEL = "/fl/suspension/travel"
GARBAGE = b"\x00\x01\x00\x00garbage"

#: What the bag's faults must show in the observer's counts (at least this many of each).
EXPECTED_FAULTS = Counter({
    "refused: non-finite value": 2, "refused: travel out of range": 1, "refused: missing damper force": 1,
    "refused: wrong joint name": 1, "refused: malformed message": 2, "refused: duplicate stamp": 1,
    "refused: stamp went backwards": 1, "dropout": 2, "sample-rate mismatch": 1, "off-grid stamps": 1,
})


def _joint_state(stamp_ns: int, travel: float, force: float | None, joint: bytes = JOINT) -> bytes:
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return encode_joint_state(sec, nanosec, b"", joint, travel, force)


def write_faulty_drive(bag: Path, seconds: float = 4.0) -> int:
    """Write the bag (travel and ground truth of /fl, active mode) and its params.yaml; return the travel count."""
    scenario = Scenario(terrain=TerrainParams(terrain_class="D", length=seconds * 40 / 3.6 + 100.0),
                        suspension=dataclasses.replace(Scenario().suspension, mode=SuspensionMode.ACTIVE))
    trajectory = drive(scenario, seconds).trajectory
    travel = TravelSensor(SensorParams(noise_std=5e-5, seed=7)).measure(trajectory.travel).tolist()
    force = trajectory.damper_force.tolist()
    truth = trajectory.normal_reaction.tolist()
    stamp = lambda k: T0_NS + k * MS  # noqa: E731
    inserted = {  # sample index -> the faulty message that goes out just before it
        300: _joint_state(stamp(300), math.nan, 0.0),
        450: _joint_state(stamp(450), 0.01, math.nan),
        600: _joint_state(stamp(600), 4.0, 0.0),
        750: _joint_state(stamp(750), 0.01, None),
        900: _joint_state(stamp(900), 0.01, 0.0, b"fr_suspension"),
        1050: GARBAGE,
        1200: _joint_state(stamp(1199), 0.01, 0.0),  # the previous stamp again
        1350: _joint_state(stamp(1310), 0.01, 0.0),  # 40 ms in the past
        1500: encode_joint_state(stamp(1500) // 1_000_000_000, 1_000_000_000, b"", JOINT, 0.01, 0.0),
        1650: GARBAGE[:6],
    }
    replaced = {1800: stamp(1800) + 300_000}  # a stamp 0.3 ms late; the next one makes up for it
    skipped = range(2000, 2300)  # a 0.3 s dropout
    slow = range(2600, 3100)  # 0.5 s at 500 Hz: every other sample
    messages: list[tuple[int, bytes]] = []
    for k in range(len(travel)):
        if k in skipped or (k in slow and k % 2):
            continue
        if k in inserted:
            messages.append((stamp(k) - MS // 2, inserted[k]))
        messages.append((stamp(k), _joint_state(replaced.get(k, stamp(k)), travel[k], force[k])))
    with BagWriter(bag) as writer:
        channel = writer.add_topic(TopicInfo(TRAVEL, "sensor_msgs/msg/JointState"))
        truth_channel = writer.add_topic(TopicInfo("/fl/ground_truth/normal_reaction",
                                                   "geometry_msgs/msg/WrenchStamped"))
        for log_ns, data in messages:
            writer.write(channel, log_ns, data)
        for k, value in enumerate(truth):
            sec, nanosec = divmod(stamp(k), 1_000_000_000)
            writer.write(truth_channel, stamp(k) + 1000, encode_wrench_stamped(sec, nanosec, b"fl_contact", value))
    (bag / "params.yaml").write_text("/**:\n  ros__parameters:\n    suspension:\n      mode: active\n")
    return len(messages)
