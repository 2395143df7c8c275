"""Feeding the recorder in lockstep: the test plays the simulator (tests/graph_helpers.py, ``Lockstep``)."""

from __future__ import annotations

from collections.abc import Iterable

from graph_helpers import Lockstep, Peer


def feed_joint_states(peer: Peer, topics: list[str], count: int, consumer: str = "/recorder") -> None:
    """Publish ``count`` JointStates on each topic (message ``i``: name ``[topic]``, position ``[i]``) in lockstep
    with ``consumer``, which has taken every one of them when this returns."""
    from sensor_msgs.msg import JointState

    from rz_ros.qos import SAMPLE_QOS

    publishers = [peer.node.create_publisher(JointState, topic, SAMPLE_QOS) for topic in topics]
    step = Lockstep(peer, "/clock", consumer)
    assert peer.spin_until(lambda: all(p.get_subscription_count() for p in publishers), 30.0), "no subscription"
    step.ready(0)

    def messages() -> Iterable[tuple[int, None]]:
        for i in range(count):
            for topic, publisher in zip(topics, publishers, strict=True):
                publisher.publish(JointState(name=[topic], position=[float(i)]))
            yield (i + 1) * 1_000_000, None

    step.feed(lambda _message: None, messages())
