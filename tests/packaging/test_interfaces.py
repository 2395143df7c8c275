"""rz_interfaces: built into the venv by make, published and taken by rclpy, recorded with its schema,
and read back by Foxglove's own MCAP reader and decoders (tests/js/read_mcap.js) and by rosbags.

The colcon build of the package is in test_colcon.py.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

import pytest
from graph_helpers import Lockstep, Peer

from rz_bag.metadata import load_metadata

pytestmark = pytest.mark.node

ROOT = Path(__file__).parents[2]
READ_MCAP = ROOT / "tests" / "js" / "read_mcap.js"
CORNERS = ["fl", "fr", "rl", "rr"]
COUNT = 300
TOPIC = "/vehicle/normal_reaction"


def _loads(i: int) -> tuple[list[float], list[float], list[int]]:
    from rz_interfaces.msg import WheelLoads

    r_z = [1000.0 * i + 250.0 * c + 0.125 for c in range(len(CORNERS))]
    sigma = [10.0 + c + i / 1024 for c in range(len(CORNERS))]
    ok = WheelLoads.VALID | WheelLoads.IN_CONTACT | WheelLoads.HAS_SIGMA
    state = [ok, ok, WheelLoads.REFUSED if i % 7 == 0 else ok, WheelLoads.SETTLING if i < 5 else ok]
    return r_z, sigma, state


def test_the_state_bits_are_distinct_and_the_fields_typed() -> None:
    from rz_interfaces.msg import WheelLoads, WheelMargins

    bits = [WheelLoads.VALID, WheelLoads.IN_CONTACT, WheelLoads.FUSED, WheelLoads.SETTLING, WheelLoads.REFUSED,
            WheelLoads.HAS_SIGMA]
    assert sorted(bits) == [1 << k for k in range(len(bits))]
    assert WheelLoads.get_fields_and_field_types() == {
        "header": "std_msgs/Header", "corner": "sequence<string>", "normal_reaction": "sequence<double>",
        "sigma": "sequence<double>", "state": "sequence<uint8>"}
    margins = WheelMargins.get_fields_and_field_types()
    assert list(margins) == ["header", "corner", "valid", "bearing_margin", "traction_margin", "steering_margin",
                             "bearing_capacity", "traction_limit", "steering_limit"]
    assert all(margins[f] == "sequence<double>" for f in list(margins)[3:])


def test_a_recorded_bag_reads_in_foxglove_and_rosbags_as_published(tmp_path: Path, peer: Peer) -> None:
    from rz_interfaces.msg import WheelLoads

    from rz_ros.qos import SAMPLE_QOS

    output = tmp_path / "bag"
    rec = subprocess.Popen([sys.executable, "-m", "rz_bag.recorder_node", "--ros-args", "-p", f"output:={output}",
                            "-p", f"topics:=[{TOPIC}]", "-p", "lockstep.enabled:=true"],
                           env=peer.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        publisher = peer.node.create_publisher(WheelLoads, TOPIC, SAMPLE_QOS)
        step = Lockstep(peer, "/clock", "/recorder")
        assert peer.spin_until(lambda: publisher.get_subscription_count() > 0, 30.0), "the recorder did not subscribe"
        step.ready(0)

        def messages() -> Iterable[tuple[int, None]]:
            for i in range(COUNT):
                msg = WheelLoads(corner=CORNERS)
                msg.header.stamp.sec, msg.header.stamp.nanosec = 1, i * 1_000_000
                msg.header.frame_id = "base_link"
                msg.normal_reaction, msg.sigma, msg.state = _loads(i)
                publisher.publish(msg)
                yield (i + 1) * 1_000_000, None

        step.feed(lambda _message: None, messages())
        rec.send_signal(2)
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert rec.returncode == 0, log

    info = load_metadata(output)
    [topic] = info.topics
    assert (topic.name, topic.type, topic.message_count) == (TOPIC, "rz_interfaces/msg/WheelLoads", COUNT)
    rosidl = json.loads((Path(sys.prefix) / "share" / "rz_interfaces" / "msg" / "WheelLoads.json").read_text())
    assert topic.type_description_hash == rosidl["type_hashes"][0]["hash_string"]

    # Foxglove's reader, with nothing but the schema the bag carries.
    [mcap] = sorted(output.glob("*.mcap"))
    done = subprocess.run(["node", str(READ_MCAP), str(mcap)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = [json.loads(line) for line in done.stdout.splitlines()]
    assert lines[-1] == {"event": "end", "messages": COUNT}
    for i, line in enumerate(lines[:-1]):
        assert line["schemaName"] == "rz_interfaces/msg/WheelLoads"
        value = line["value"]
        assert value["header"]["stamp"] == {"sec": 1, "nanosec": i * 1_000_000}
        assert value["corner"] == CORNERS
        assert (value["normal_reaction"], value["sigma"], value["state"]) == tuple(_loads(i))

    # rosbags, with the type registered from the bag's own definition.
    from rosbags.highlevel import AnyReader

    with AnyReader([output]) as reader:
        got = [reader.deserialize(raw, conn.msgtype) for conn, _t, raw in reader.messages()]
    assert len(got) == COUNT
    for i, msg in enumerate(got):
        r_z, sigma, state = _loads(i)
        assert list(msg.corner) == CORNERS and msg.header.frame_id == "base_link"
        assert msg.normal_reaction.tolist() == r_z and msg.sigma.tolist() == sigma and msg.state.tolist() == state
