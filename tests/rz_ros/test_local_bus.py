"""rz_ros.local_bus: in-process delivery between the nodes of one process, and DDS only for readers elsewhere.

* In one process (real rclpy nodes on a domain of the test's own): a wrapped publisher hands each
  message to the in-process subscription inside ``publish``, the same bytes; a reader in another
  context (another participant, as another process is) gets it over DDS only once matched, and the
  in-process one still once; a topic with a publisher the bus does not own is left to DDS; a lifecycle
  publisher stays silent while inactive; a destroyed subscription hears nothing more.

A composed graph on the bus: ``tests/rz_bringup/test_composed_bus.py``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest
from graph_helpers import Peer, ros_env
from rclpy.lifecycle import LifecycleNode, LifecycleState
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from rz_ros.local_bus import LocalBus, LocalSubscription
from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.node


def _joint_state(k: int) -> bytes:
    msg = JointState(name=["fl_suspension"], position=[1e-3 * k])
    msg.header.stamp.sec = k
    return bytes(serialize_message(msg))


@pytest.fixture
def process() -> Iterator[tuple[Peer, Peer]]:
    """This process's nodes (one context: one participant, as a composed process has) and another participant."""
    env = ros_env()
    ours, other = Peer(env, "bus_ours"), Peer(env, "bus_other")
    try:
        yield ours, other
    finally:
        ours.close()
        other.close()


def _spin_until(peers: tuple[Peer, ...], done: object, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if callable(done) and done():
            return True
        for p in peers:
            p.executor.spin_once(timeout_sec=0.02)
    return bool(callable(done) and done())


def test_in_process_first_and_dds_only_for_a_matched_reader(process: tuple[Peer, Peer]) -> None:
    ours, other = process
    bus = LocalBus()
    publisher = bus.wrap(ours.node.create_publisher(JointState, "/bus/travel", SAMPLE_QOS))
    consumer = Node("bus_consumer", context=ours.context)
    got: list[bytes] = []
    local = bus.subscription(consumer, "/bus/travel", got.append)
    assert isinstance(local, LocalSubscription) and local.get_publisher_count() == 1
    assert publisher.get_subscription_count() == 1  # the in-process one; no DDS reader yet

    sent = [_joint_state(k) for k in range(7)]  # (rclpy leaves CDR padding uninitialised: keep the bytes made)
    publisher.publish(sent[1])
    assert got == [sent[1]]  # the same bytes, inside publish(): no spin needed

    other.keep("/bus/travel", JointState, SAMPLE_QOS)
    assert _spin_until((ours, other), lambda: publisher.inner.get_subscription_count() == 1)
    for k in range(2, 6):
        publisher.publish(sent[k])
    assert _spin_until((ours, other), lambda: other.count("/bus/travel") == 4)
    assert [m.header.stamp.sec for m in other.messages("/bus/travel")] == [2, 3, 4, 5]
    assert got == sent[1:6]  # each once: the in-process reader is not on DDS

    local.destroy()
    publisher.publish(sent[6])
    assert len(got) == 5
    publisher.release()
    assert local.get_publisher_count() == 0
    consumer.destroy_node()


def test_a_topic_with_a_publisher_the_bus_does_not_own_is_left_to_dds(process: tuple[Peer, Peer]) -> None:
    ours, other = process
    bus = LocalBus()
    bus.wrap(ours.node.create_publisher(JointState, "/bus/shared", SAMPLE_QOS))
    other.node.create_publisher(JointState, "/bus/shared", SAMPLE_QOS)  # another process's writer on the topic
    consumer = Node("bus_consumer", context=ours.context)
    assert _spin_until((ours, other), lambda: len(consumer.get_publishers_info_by_topic("/bus/shared")) == 2)
    assert bus.subscription(consumer, "/bus/shared", lambda _data: None) is None
    assert bus.subscription(consumer, "/bus/nobody", lambda _data: None) is None  # no publisher of ours at all
    consumer.destroy_node()


def test_a_lifecycle_publisher_is_silent_in_process_while_inactive(process: tuple[Peer, Peer]) -> None:
    ours, _ = process
    bus = LocalBus()
    managed = LifecycleNode("bus_managed", context=ours.context)
    inner = managed.create_lifecycle_publisher(JointState, "/bus/estimate", SAMPLE_QOS)  # type: ignore[no-untyped-call]
    publisher = bus.wrap(inner)
    got: list[bytes] = []
    assert bus.subscription(ours.node, "/bus/estimate", got.append) is not None
    publisher.publish(_joint_state(1))
    assert got == []
    inner.on_activate(LifecycleState(state_id=3, label="active"))
    publisher.publish(_joint_state(2))
    inner.on_deactivate(LifecycleState(state_id=2, label="inactive"))
    publisher.publish(_joint_state(3))
    assert [deserialize_message(d, JointState).header.stamp.sec for d in got] == [2]
    managed.destroy_node()
