"""rz_ros.local_bus: in-process delivery between the nodes of one process, and DDS only for readers elsewhere.

* A managed node in a process with the bus (rz_ros.lifecycle.ManagedNode, driven through its transitions
  as a lifecycle manager would): its data publisher and its raw subscription go on the bus, it hears
  and speaks only while active, and after cleanup and configure its new publisher serves the same
  subscribers; lockstep's readiness sees its input matched.

* In one process (real rclpy nodes on a domain of the test's own): a wrapped publisher hands each
  message to the in-process subscription inside ``publish``, the same bytes; a reader in another
  context (another participant, as another process is) gets it over DDS only once matched, and the
  in-process one still once; a topic with a publisher the bus does not own is left to DDS; a lifecycle
  publisher stays silent while inactive; a destroyed subscription hears nothing more.

A composed graph on the bus: ``tests/rz_bringup/test_composed_bus.py``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from typing import Any

import pytest
import rclpy
from graph_helpers import Peer, ros_env
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from rz_ros import local_bus
from rz_ros.lifecycle import ManagedNode
from rz_ros.local_bus import LocalBus, LocalPublisher, LocalSubscription
from rz_ros.lockstep import inputs_matched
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


class _Pipeline:
    def continue_from(self, previous: _Pipeline) -> None:
        pass


class _Relay(ManagedNode[_Pipeline]):
    """Takes /bus/in, publishes it again on /bus/out: a managed node as the observer is one."""

    def __init__(self) -> None:
        super().__init__("bus_relay", None)
        self.seen: list[bytes] = []
        self.watch()

    def build(self, values: Mapping[str, Any]) -> _Pipeline:
        return _Pipeline()

    def report(self) -> dict[str, tuple[int, str, dict[str, float]]]:
        return {}

    def on_configured(self) -> None:
        self.out = self.create_data_publisher(JointState, "/bus/out", SAMPLE_QOS)

    def on_activated(self) -> None:
        self.while_active(self.create_subscription(JointState, "/bus/in", self._on, SAMPLE_QOS, raw=True),
                          required=True)

    def _on(self, data: bytes) -> None:
        self.seen.append(data)
        self.out.publish(data)


def test_a_managed_node_on_the_bus_through_its_transitions() -> None:
    env = ros_env()
    rclpy.init(domain_id=int(env["ROS_DOMAIN_ID"]))  # ManagedNode lives in the default context
    bus = local_bus.install()
    try:
        source = Node("bus_source")
        feed = local_bus.wrap(source.create_publisher(JointState, "/bus/in", SAMPLE_QOS))
        relay = _Relay()
        assert relay.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert isinstance(relay.out, LocalPublisher)
        got: list[bytes] = []
        listener = Node("bus_listener")
        assert local_bus.subscription(listener, "/bus/out", got.append) is not None
        sent = [_joint_state(k) for k in range(8)]

        feed.publish(sent[0])  # configured, not active: nothing subscribed, nothing said
        assert relay.trigger_activate() == TransitionCallbackReturn.SUCCESS
        assert isinstance(relay._inputs[0], LocalSubscription)
        assert inputs_matched(relay, relay._inputs, relay._required)
        feed.publish(sent[1])
        assert relay.seen == [sent[1]] and got == [sent[1]]

        assert relay.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
        feed.publish(sent[2])
        relay.out.publish(sent[3])  # a lifecycle publisher of an inactive node: silent
        assert relay.seen == [sent[1]] and got == [sent[1]]
        assert bus.subscriptions["/bus/in"] == []

        assert relay.trigger_cleanup() == TransitionCallbackReturn.SUCCESS
        assert bus.publishers["/bus/out"] == []
        assert relay.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert relay.trigger_activate() == TransitionCallbackReturn.SUCCESS
        feed.publish(sent[4])  # the new publisher serves the listener that was there before it
        assert relay.seen == [sent[1], sent[4]] and got == [sent[1], sent[4]]
        for node in (relay, listener, source):
            node.destroy_node()
    finally:
        local_bus.uninstall()
        rclpy.shutdown()
