"""CPU per sample of each stage of the live graph, without ROS: what a node's callback costs itself.

For one corner at 1 kHz (active, the default configuration), on this machine:

* ``sim_block``: ``corner_sim`` simulating and serializing its next 250-sample block, per sample;
* ``observer``: decode one travel message, ``ObserverPipeline.step``, encode R_z and its sigma
  (the node's ``_on_travel`` less the publish calls);
* ``monitor``: decode one R_z message and ``MonitorPipeline.step``, encoding its 50 Hz windows;
* ``recorder``: ``BagWriter.write`` of one message (zstd chunks), per message.

Compare with ``bench_latency.py``'s per-message cost of the raw rclpy nodes (send, relay,
receive), measured on the same machine: what is left of a node's CPU beyond these is rclpy and
the DDS transport. Usage: ``python -m bench.bench_stages [samples]``.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from rz_bag.metadata import TopicInfo
from rz_bag.writer import BagWriter
from rz_cdr.codec import (
    JointStateDecoder,
    decode_wrench_z,
    encode_vector3_stamped,
    joint_state_encoder,
    wrench_stamped_encoder,
)
from rz_model.config import load_parameters
from rz_model.physics.scenario import terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.stream import CornerStream
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.observer_pipeline import ObserverPipeline

BLOCK = 250


def _values() -> dict[str, Any]:
    config = Path(__file__).resolve().parents[1] / "ros_pkgs" / "rz_bringup" / "config" / "default.yaml"
    values = dict(load_parameters(config))
    values["suspension.mode"] = "active"
    values.setdefault("estimator.noise_std", 5e-5)
    return values


def _per_call_us(seconds: float, count: int) -> float:
    return 1e6 * seconds / max(count, 1)


def run(samples: int = 20000) -> dict[str, float]:
    """Microseconds of CPU per sample (per message for the recorder) of each stage."""
    from rz_model.config import scenario_from_parameters

    values = _values()
    scenario = scenario_from_parameters(values)
    stream = CornerStream(scenario, terrain_for(scenario))
    sensor = TravelSensor(SensorParams())
    # The simulator's block: simulate, then serialize the two sample-rate messages per sample.
    encode_travel, encode_truth = joint_state_encoder(b"", b"fl_suspension"), wrench_stamped_encoder(b"fl_contact")
    t0 = time.process_time()
    travel, truth = [], []
    for _ in range(samples // BLOCK):
        block = stream.next_block(BLOCK)
        measured = sensor.measure(block.trajectory.travel).tolist()
        force = block.trajectory.damper_force.tolist()
        reaction = block.trajectory.normal_reaction.tolist()
        for i in range(len(measured)):
            k = block.first_index + i
            sec, nanosec = divmod(k * 1_000_000, 1_000_000_000)
            travel.append(encode_travel(sec, nanosec, measured[i], force[i]))
            truth.append(encode_truth(sec, nanosec, reaction[i]))
    n = len(travel)
    result = {"sim_block_us": _per_call_us(time.process_time() - t0, n)}

    observer = ObserverPipeline.from_parameters(values, "fl_suspension")
    decode, encode_estimate = JointStateDecoder(), wrench_stamped_encoder(b"fl_contact")
    estimates: list[bytes] = []
    t0 = time.process_time()
    for k, data in enumerate(travel):
        sec, nanosec, names, position, _, effort = decode(data)
        r_z = observer.step(sec, nanosec, names, position, effort, k * 1e-3)
        if r_z is not None:
            if observer.last_sigma is not None:
                encode_estimate(sec, nanosec, observer.last_sigma)
            estimates.append(encode_estimate(sec, nanosec, r_z))
        observer.status_due(k * 1e-3)
    result["observer_us"] = _per_call_us(time.process_time() - t0, n)

    monitor = MonitorPipeline.from_parameters(values, 0.0)
    t0 = time.process_time()
    for k, data in enumerate(estimates):
        sec, nanosec, r_z = decode_wrench_z(data)
        window, _ = monitor.step(sec, nanosec, r_z, k * 1e-3)
        if window is not None:
            encode_vector3_stamped(sec, nanosec, b"fl_contact", *window.margins)
            encode_vector3_stamped(sec, nanosec, b"fl_contact", *window.limits)
    result["monitor_us"] = _per_call_us(time.process_time() - t0, len(estimates))

    with tempfile.TemporaryDirectory() as tmp:
        writer = BagWriter(str(Path(tmp) / "bag"))
        channel = writer.add_topic(TopicInfo("/fl/suspension/travel", "sensor_msgs/msg/JointState"))
        t0 = time.process_time()
        for k, data in enumerate(travel):
            writer.write(channel, k * 1_000_000, data)
        result["recorder_us"] = _per_call_us(time.process_time() - t0, n)
        writer.close()
    return result


if __name__ == "__main__":
    for name, value in run(int(sys.argv[1]) if len(sys.argv) > 1 else 20000).items():
        print(f"{name:<14}{value:8.1f} us")
