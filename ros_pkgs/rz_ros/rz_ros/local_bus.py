"""In-process delivery between the nodes of one process, for ``--layout composed``.

rclcpp hands a message from a publisher to the subscriptions of its own process without the
middleware (its intra-process communication); rclpy has no such path. Through Fast DDS a sample
costs about the same tens of microseconds per publish and per take whether its reader lives in
this process or in another, and at 1 kHz those ends were most of a composed graph's CPU
(docs/topics.md "Message budget"). With a bus installed in the process (:func:`install`; only
``rz_bringup.composed`` does):

* a **data publisher** (one passed through :func:`wrap`: the simulator's sample and window
  topics, every managed node's :meth:`~rz_ros.lifecycle.ManagedNode.create_data_publisher`) writes
  each message to DDS only while a reader there is matched (``get_subscription_count()``: the
  middleware's matched readers, which the in-process subscriptions are not), so another process,
  a bag recorder, a bridge or a probe, gets every message as before; and then hands it to the
  in-process subscriptions of its topic, inside its ``publish`` call, in subscription order;
* a **raw subscription** (:func:`subscription`) on a topic whose every publisher the graph shows is
  such a data publisher of this process is served by them and creates no DDS reader. On any other
  topic (a vehicle's own ``/joint_states``, ``/diagnostics``, ``/clock``, lockstep progress) it is
  an ordinary rclpy subscription.

What a node sees does not change: the same bytes, in the same order per topic, while it is
active. What changes: a subscriber's callback runs inside the publisher's call (the publisher's
node waits for it, as a single-threaded executor would have run it next anyway), delivery is
lossless whatever the QoS depth, and a publisher in another process that appears on such a
topic after the subscription was made is not heard by it (a composed process is meant to own its
data topics); in lockstep such a subscription is then never matched to every publisher the graph
shows, so the drive does not start and stops at ``lockstep.start_timeout``, naming the node. An
exception in a subscriber's callback unwinds through the publisher's call (the process ends, as it
would have in the executor). A lifecycle publisher stays silent while its node is inactive, in process as on DDS.

Without a bus (one process per role) :func:`wrap` returns the publisher itself and
:func:`subscription` returns None: nothing changes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.lifecycle import LifecyclePublisher
from rclpy.node import Node
from rclpy.serialization import serialize_message

__all__ = ["LocalBus", "LocalPublisher", "LocalSubscription", "count_subscribers", "install", "subscription",
           "uninstall", "wrap"]


class LocalSubscription:
    """An in-process subscription: the topic's data publishers of this process call ``callback(bytes)``."""

    def __init__(self, bus: LocalBus, topic_name: str, callback: Callable[[bytes], None]) -> None:
        self.bus = bus
        self.topic_name = topic_name
        self.callback = callback

    def get_publisher_count(self) -> int:
        """The in-process publishers that serve it (as a DDS subscription's matched writers)."""
        return len(self.bus.publishers.get(self.topic_name, ()))

    def destroy(self) -> None:
        """Stop taking messages."""
        subs = self.bus.subscriptions.get(self.topic_name, [])
        if self in subs:
            subs.remove(self)


class LocalPublisher:
    """A data publisher that serves this process's subscriptions directly and DDS readers only when matched.

    Args:
        bus: The process's bus.
        publisher: The rclpy publisher (plain or lifecycle) it publishes through on DDS.
    """

    def __init__(self, bus: LocalBus, publisher: Any) -> None:
        self.bus = bus
        self.inner = publisher
        self.topic_name: str = publisher.topic_name
        self._lifecycle = publisher if isinstance(publisher, LifecyclePublisher) else None
        self._subs = bus.subscriptions.setdefault(self.topic_name, [])  # the live list: new subscriptions join it

    def publish(self, msg: Any) -> None:
        """On DDS if a reader there is matched, then in process; silent while a lifecycle node is inactive.

        DDS first: what the in-process callbacks publish in turn (an estimate from this travel) then
        reaches a reader elsewhere after the message it came from, as across processes.
        """
        if self._lifecycle is not None and not self._lifecycle.is_activated:
            return
        if self.inner.get_subscription_count() > 0:
            self.inner.publish(msg)
        if self._subs:
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            for sub in tuple(self._subs):
                if sub in self._subs:  # not one an earlier callback has just unsubscribed (deactivated)
                    sub.callback(data)

    def get_subscription_count(self) -> int:
        """Matched readers: the in-process subscriptions and the DDS ones."""
        return len(self._subs) + int(self.inner.get_subscription_count())

    def release(self) -> None:
        """Leave the bus (before the rclpy publisher is destroyed)."""
        pubs = self.bus.publishers.get(self.topic_name, [])
        if self in pubs:
            pubs.remove(self)


class LocalBus:
    """The in-process publishers and subscriptions of one process, by fully qualified topic name."""

    def __init__(self) -> None:
        self.publishers: dict[str, list[LocalPublisher]] = {}
        self.subscriptions: dict[str, list[LocalSubscription]] = {}

    def wrap(self, publisher: Any) -> LocalPublisher:
        """Register an rclpy publisher as a data publisher of this process."""
        local = LocalPublisher(self, publisher)
        self.publishers.setdefault(local.topic_name, []).append(local)
        return local

    def subscription(self, node: Node, topic: str, callback: Callable[[bytes], None]) -> LocalSubscription | None:
        """An in-process subscription, if every publisher of ``topic`` in the graph is one of ours; else None."""
        name = node.resolve_topic_name(topic)
        ours = self.publishers.get(name, [])
        if not ours or len(node.get_publishers_info_by_topic(name)) > len(ours):
            return None
        local = LocalSubscription(self, name, callback)
        self.subscriptions.setdefault(name, []).append(local)
        return local


_BUS: LocalBus | None = None


def install() -> LocalBus:
    """Install the process's bus (before any node is built); returns it."""
    global _BUS
    _BUS = LocalBus()
    return _BUS


def uninstall() -> None:
    """Remove the process's bus (tests)."""
    global _BUS
    _BUS = None


def wrap(publisher: Any) -> Any:
    """``publisher`` as a data publisher of the process's bus, or itself without one."""
    return publisher if _BUS is None else _BUS.wrap(publisher)


def subscription(node: Node, topic: str, callback: Callable[[bytes], None]) -> LocalSubscription | None:
    """A raw subscription served in process (:meth:`LocalBus.subscription`), or None: then subscribe on DDS."""
    return None if _BUS is None else _BUS.subscription(node, topic, callback)


def count_subscribers(node: Node, topic_name: str) -> int:
    """The graph's subscribers of a fully qualified topic and this process's in-process ones."""
    local = 0 if _BUS is None else len(_BUS.subscriptions.get(topic_name, ()))
    return local + int(node.count_subscribers(topic_name))
