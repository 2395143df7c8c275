"""Throughput of ``rz analyze`` on 1 kHz data, beside raw reads of the same bag: one corner, and four corners
on the vehicle streams.

Each bag is written with the graph's own encoders and writer from library simulations (travel and
ground truth at 1 kHz, peak friction at 100 Hz), so it has the layout of a recorded drive without
its wall time: the per-corner topics of one corner (``/fl/suspension/travel``, ...), or the vehicle
streams of four (``/joint_states`` with every corner's joint, ``/vehicle/ground_truth/normal_reaction``,
``/vehicle/peak_friction``), as ``rz graph --streams vehicle`` records them. Usage:
``python -m bench.bench_analyze [seconds] [--corners 4]``.

``python -m bench.bench_analyze --bag BAG`` times the same paths on a recorded bag instead (any
layout: a 4-corner drive of ``rz graph --streams vehicle`` or of per-corner streams), its samples
counted over every corner.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from bench.common import fastest
from rz_bag.metadata import TopicInfo
from rz_bag.writer import BagWriter
from rz_bringup.analyze import analyze_bag
from rz_cdr.codec import encode_joint_state, encode_vector3_stamped, encode_wrench_stamped
from rz_cdr.vehicle import joint_states_encoder, wheel_friction_encoder, wheel_loads_encoder
from rz_model.parameters.params import SuspensionParams
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.vehicle_observer import CornerState


def write_bag(bag: Path, seconds: float) -> int:
    scenario = Scenario(suspension=SuspensionParams(mode="active"),
                        terrain=TerrainParams(length=seconds * 40 / 3.6 + 100.0))
    run = drive(scenario, seconds)
    travel = TravelSensor(SensorParams()).measure(run.trajectory.travel).tolist()
    force = run.trajectory.damper_force.tolist()
    truth = run.trajectory.normal_reaction.tolist()
    mu = run.peak_friction
    t0 = 1_800_000_000_000_000_000
    with BagWriter(bag) as writer:
        ch_travel = writer.add_topic(TopicInfo("/fl/suspension/travel", "sensor_msgs/msg/JointState"))
        ch_truth = writer.add_topic(TopicInfo("/fl/ground_truth/normal_reaction", "geometry_msgs/msg/WrenchStamped"))
        ch_mu = writer.add_topic(TopicInfo("/fl/peak_friction", "geometry_msgs/msg/Vector3Stamped"))
        for k in range(len(truth)):
            ns = t0 + k * 1_000_000
            sec, nanosec = divmod(ns, 1_000_000_000)
            writer.write(ch_travel, ns, encode_joint_state(sec, nanosec, b"", b"fl_suspension", travel[k], force[k]))
            writer.write(ch_truth, ns, encode_wrench_stamped(sec, nanosec, b"fl_contact", truth[k]))
            if (k + 1) % 10 == 0:
                w = mu[k - 9:k + 1]
                writer.write(ch_mu, ns, encode_vector3_stamped(sec, nanosec, b"fl_contact", w.min(), w.mean(), w.max()))
        count = writer.message_count
    params = {"/**": {"ros__parameters": {"suspension": {"mode": "active"}}}}
    (bag / "params.yaml").write_text(yaml.safe_dump(params))
    return count


VEHICLE_CORNERS = ("fl", "fr", "rl", "rr")
TOUCHING, FLYING = int(CornerState.VALID | CornerState.IN_CONTACT), int(CornerState.VALID)  # the truth's state


def write_vehicle_bag(bag: Path, seconds: float, corners: tuple[str, ...] = VEHICLE_CORNERS) -> int:
    """``seconds`` of ``corners`` (each its own road, seeds 0, 1, ...) on the vehicle streams, as
    ``rz graph --streams vehicle`` records them: one message per stream and sample for every corner."""
    runs = [drive(Scenario(suspension=SuspensionParams(mode="active"),
                           terrain=TerrainParams(length=seconds * 40 / 3.6 + 100.0, seed=i)), seconds)
            for i in range(len(corners))]
    travel = np.array([TravelSensor(SensorParams()).measure(r.trajectory.travel) for r in runs]).T
    force = np.array([r.trajectory.damper_force for r in runs]).T
    truth = np.array([r.trajectory.normal_reaction for r in runs]).T
    mu = np.array([r.peak_friction for r in runs]).T
    encode_travel = joint_states_encoder("", [f"{c}_suspension" for c in corners], True)
    encode_truth = wheel_loads_encoder("base_link", corners)
    encode_friction = wheel_friction_encoder("base_link", corners)
    zeros = np.zeros(len(corners))
    t0 = 1_800_000_000_000_000_000
    with BagWriter(bag) as writer:
        ch_travel = writer.add_topic(TopicInfo("/joint_states", "sensor_msgs/msg/JointState"))
        ch_truth = writer.add_topic(TopicInfo("/vehicle/ground_truth/normal_reaction", "rz_interfaces/msg/WheelLoads"))
        ch_mu = writer.add_topic(TopicInfo("/vehicle/peak_friction", "rz_interfaces/msg/WheelFriction"))
        for k in range(truth.shape[0]):
            ns = t0 + k * 1_000_000
            sec, nanosec = divmod(ns, 1_000_000_000)
            if (k + 1) % 10 == 0:  # published first among its sample's messages, as the simulator does
                w = mu[k - 9:k + 1]
                writer.write(ch_mu, ns, encode_friction(sec, nanosec, w.min(axis=0), w.mean(axis=0), w.max(axis=0)))
            writer.write(ch_travel, ns, encode_travel(sec, nanosec, travel[k].tolist(), force[k].tolist()))
            writer.write(ch_truth, ns, encode_truth(sec, nanosec, truth[k], zeros,
                                                    np.where(truth[k] > 0.0, TOUCHING, FLYING).astype(np.uint8)))
        count = writer.message_count
    params = {"/**": {"ros__parameters": {"suspension": {"mode": "active"}}}}
    (bag / "params.yaml").write_text(yaml.safe_dump(params))
    return count


def run(seconds: float = 3600.0, corners: int = 1) -> dict[str, Any]:
    """Write a bag of ``seconds`` of one corner (or of ``corners`` on the vehicle streams), then time the raw
    reads and ``rz analyze`` on it, in one run."""
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "drive"
        start = time.perf_counter()
        count = write_bag(bag, seconds) if corners == 1 else write_vehicle_bag(bag, seconds, VEHICLE_CORNERS[:corners])
        write_s = time.perf_counter() - start
        result = run_bag(bag)
        assert result["messages"] == count and result["samples"] == int(seconds * 1000) * corners
        assert result["corners"] == corners
    return {**result, "write_s": write_s}


REPEATS = 2  # each path timed this often, the fastest kept: the first pass also pays imports and the page cache


def run_bag(bag: Path) -> dict[str, Any]:
    """Time the mcap library's and rosbags' raw reads of ``bag`` and ``rz analyze`` of it, the same way each.

    Each is the fastest of :data:`REPEATS` passes, so that no path is charged for a cold start (the
    analysis section alone, or first in a run, used to include scipy.signal's import, ~1 s).
    """
    mcap_files = sorted(bag.glob("*.mcap"))

    def mcap_read() -> int:
        count = 0
        for mcap_file in mcap_files:
            with mcap_file.open("rb") as f:
                count += sum(1 for _ in make_reader(f).iter_messages())
        return count

    def rosbags_read() -> int:
        with Reader(bag) as reader:
            return sum(1 for _ in reader.messages())

    n, mcap_s = fastest(mcap_read, REPEATS)
    m, rosbags_s = fastest(rosbags_read, REPEATS)
    result, analyze_s = fastest(lambda: analyze_bag(bag), REPEATS)
    corners = result["corners"]
    samples = sum(c["samples"] for c in corners.values())  # corner-samples
    seconds = max(c["samples"] for c in corners.values()) / float(result["scenario"]["rate_hz"])
    assert n == m
    paths = {}
    for name, wall in (("mcap_raw_read", mcap_s), ("rosbags_raw_read", rosbags_s), ("rz_analyze", analyze_s)):
        paths[name] = {"wall_s": wall, "msg_per_s": n / wall, "samples_per_s": samples / wall,
                       "x_real_time": seconds / wall, "vs_mcap_raw_read": mcap_s / wall}
    return {"simulated_s": seconds, "messages": n, "samples": samples, "corners": len(corners), "paths": paths}


def main() -> None:
    if sys.argv[1:2] == ["--bag"] and len(sys.argv) == 3:
        result = run_bag(Path(sys.argv[2]))
        print(f"{sys.argv[2]}: {result['messages']} messages, {result['corners']} corner(s), "
              f"{result['samples']} corner-samples ({result['simulated_s']:g} s)")
    else:
        args = sys.argv[1:]
        corners = 1
        if "--corners" in args:
            i = args.index("--corners")
            corners = int(args[i + 1])
            del args[i:i + 2]
        seconds = float(args[0]) if args else 3600.0
        result = run(seconds, corners)
        print(f"wrote {result['messages']} messages ({seconds:g} s of {corners} corner(s)) "
              f"in {result['write_s']:.1f} s")
    print(f"{'path':<28}{'wall s':>8}{'msg/s':>12}{'x real time':>13}{'vs mcap read':>14}")
    for name, r in result["paths"].items():
        print(f"{name.replace('_', ' '):<28}{r['wall_s']:>8.1f}{r['msg_per_s']:>12.0f}{r['x_real_time']:>13.0f}"
              f"{r['vs_mcap_raw_read']:>14.2f}")


if __name__ == "__main__":
    main()
