"""Lockstep: the simulator publishes a sample only once every consumer has finished with the ones before it.

The protocol (docs/commands.md "Lockstep"), with ``lockstep.enabled`` true on every node of the graph:

* The simulator publishes ``/clock`` (reliable) after each stretch of samples, with the stamp of
  the last one: how far the simulated world has got. Before the first sample it repeats the
  stamp just before it, ``t0 - 1 / rate_hz``, until every consumer has answered.
* Every consumer follows one or more *upstream* progress topics (the observer ``/clock``, a
  monitor its observer's, the recorder every node's) and publishes its own progress on
  ``~/progress`` (``rosgraph_msgs/Clock``): the simulated time up to which it has finished
  everything. It answers an upstream message once it has taken every message that came before
  it, which the executor's first-come, first-served order gives: when the progress callback
  runs, the data that arrived earlier has been handled. With several upstreams it follows the
  slowest. It answers the first message only once its data subscriptions are matched.
* The simulator never runs more than ``lockstep.window`` ahead of the slowest consumer
  (:class:`sim_publisher.schedule.LockstepGate`), so no reader's history (1000 samples deep)
  can overflow, whatever the CPU: no sample is lost.
* While lockstep is on, a consumer judges everything that depends on time (staleness, fault
  holds, the alarms' silence) on the simulated clock it follows, :meth:`Follower.now`, and
  checks staleness whenever that clock moves on. A slow machine only slows the drive down.

:class:`Follower` is a consumer's part; :class:`LockstepParams` the parameters every node of a
lockstep graph declares (``lockstep.*``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from rz_model.config import build_group
from rz_model.parameters.params import ValidatedParams, ranged
from rz_ros.local_bus import LocalSubscription
from rz_ros.parameters import declare_dataclass, declare_value, read_parameters
from rz_ros.stamps import set_stamp

if TYPE_CHECKING:
    from rclpy.publisher import Publisher
    from rclpy.subscription import Subscription

__all__ = ["PROGRESS", "PROGRESS_QOS", "Follower", "LockstepParams", "declare_lockstep", "inputs_matched",
           "upstream_of"]

#: A consumer's progress topic, in its own namespace (``/fl/observer/progress``).
PROGRESS = "~/progress"
#: Progress and the lockstep ``/clock``: reliable, and deep enough that no progress message is
#: overwritten before it is taken (the order of the messages is what the protocol rests on).
PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
_NS = 1_000_000_000


@dataclass(frozen=True)
class LockstepParams(ValidatedParams):
    """Lockstep of a simulated graph (``rz graph --lockstep``): docs/commands.md "Lockstep"."""

    PREFIX: ClassVar[str] = "lockstep"

    enabled: bool = field(default=False, metadata={"doc": "run in lockstep with the simulator (rz graph --lockstep)"})
    window: float = ranged(0.05, 0.0, 1.0, low_open=True, unit="s", doc="simulated time the simulator may run "
                           "ahead of its slowest consumer (at least 2 samples, at most 500)")
    timeout: float = ranged(10.0, 0.1, 3600.0, unit="s", doc="wall time the simulator waits for a consumer that "
                            "makes no progress, before it stops the drive naming it")
    start_timeout: float = ranged(60.0, 0.1, 3600.0, unit="s", doc="wall time the simulator waits for every "
                                  "consumer to be ready for the first sample")
    tail: float = ranged(2.0, 0.0, 600.0, unit="s", doc="simulated time the clock runs on after the last sample, "
                         "so that the nodes judge the silence at the end of the drive as in real time")


def declare_lockstep(node: Node, upstream: Sequence[str] | None = None) -> LockstepParams:
    """Declare ``lockstep.*`` on ``node`` (read-only), and ``lockstep.upstream`` with this default if given.

    Returns:
        The values the node was started with.
    """
    declare_dataclass(node, LockstepParams(), "lockstep", read_only=True)
    if upstream is not None:
        declare_value(node, "lockstep.upstream", list(upstream),
                      "progress topics this node follows in lockstep (the slowest counts)")
    # lockstep.upstream (a consumer's) and lockstep.consumers (the simulator's) are read by their nodes
    params: LockstepParams = build_group(LockstepParams, "lockstep", read_parameters(node),
                                         others=("upstream", "consumers"))
    return params


def upstream_of(node: Node) -> list[str]:
    """The node's ``lockstep.upstream``."""
    return [str(t) for t in node.get_parameter("lockstep.upstream").value]


def inputs_matched(node: Node, subscriptions: Sequence[Subscription | LocalSubscription],
                   required: Sequence[Subscription | LocalSubscription] = ()) -> bool:
    """Every subscription is matched to every publisher the graph shows on its topic; a required one to one at least.

    An in-process subscription (:mod:`rz_ros.local_bus`) is matched to its topic's in-process publishers, which
    the graph shows too."""
    for sub in subscriptions:
        matched = sub.get_publisher_count()
        if matched < (1 if sub in required else 0) or matched < node.count_publishers(sub.topic_name):
            return False
    return True


class Follower:
    """A consumer's part in lockstep: the simulated time it has caught up to, from its upstream, and its progress.

    Args:
        node: The consumer.
        upstream: The progress topics it follows (``/clock``, ``observer/progress``, ...).
        ready: Whether the consumer can take the first sample (its data subscriptions are matched);
            asked only until it has answered once.
        advance: Called with the new simulated time [s] when it moves on, before the progress is
            published (the consumer's staleness checks).
    """

    def __init__(self, node: Node, upstream: Sequence[str], ready: Callable[[], bool],
                 advance: Callable[[float], None]) -> None:
        if not upstream:
            raise ValueError("lockstep: a consumer needs at least one upstream progress topic")
        self._node = node
        self._ready = ready
        self._advance = advance
        self._latest: list[int | None] = [None] * len(upstream)
        self.time_ns: int | None = None
        self._message = Clock()
        self.publisher: Publisher = node.create_publisher(Clock, PROGRESS, PROGRESS_QOS)
        self.subscriptions: list[Subscription] = [
            node.create_subscription(Clock, topic, functools.partial(self._on_upstream, i), PROGRESS_QOS)
            for i, topic in enumerate(upstream)]

    def now(self) -> float:
        """The simulated time [s] this consumer has caught up to (0 before the first upstream message)."""
        return 0.0 if self.time_ns is None else self.time_ns / _NS

    def _on_upstream(self, index: int, msg: Clock) -> None:
        stamp = msg.clock.sec * _NS + msg.clock.nanosec
        latest = self._latest[index]
        repeat = latest is not None and stamp <= latest  # the simulator asking again: answer again
        self._latest[index] = stamp if latest is None else max(stamp, latest)
        if any(t is None for t in self._latest):
            return
        if self.time_ns is None and not self._ready():
            return
        slowest = min(t for t in self._latest if t is not None)
        if self.time_ns is None or slowest > self.time_ns:
            self.time_ns = slowest
            self._advance(self.now())
        elif not repeat:
            return
        set_stamp(self._message.clock, self.time_ns)
        self.publisher.publish(self._message)

    def destroy(self) -> None:
        """Stop following (a managed node leaving the active state)."""
        for sub in self.subscriptions:
            self._node.destroy_subscription(sub)
        self._node.destroy_publisher(self.publisher)
        self.subscriptions = []
