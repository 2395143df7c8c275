"""The ``bridge`` node: the live graph over the Foxglove WebSocket protocol (as foxglove_bridge).

Every topic with a publisher (or those of ``topics``) is advertised, polled every 0.5 s, as a
``cdr`` channel whose schema is the type's ``ros2msg`` text with its dependencies
(:func:`rz_bag.schemas.message_definition`, the same the recorder puts in the bag). A topic is
subscribed in ROS only while a client subscribes to it (:mod:`rz_bridge.demand`), ``raw=True``
with the recorder's QoS, and its serialized CDR bytes are forwarded unchanged: no decode and
re-encode. The log time is the receive time on the system clock.

The server listens on ``host``:``port`` (127.0.0.1:8765 by default; the protocol has no
authentication). A port in use is refused with one line on stderr and exit status 1. Each client
gets up to ``message_backlog`` messages buffered before the oldest is dropped.

In lockstep (``lockstep.enabled``) the bridge follows the progress of every node whose topics it
may serve (``lockstep.upstream``, :mod:`rz_ros.lockstep`), so the simulator never runs further
ahead of it than the lockstep window.
"""

from __future__ import annotations

import sys
import time
from functools import partial
from typing import Any

import foxglove
from rclpy.exceptions import ParameterException
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.subscription import Subscription

from rz_bag.endpoints import message_class, offered_profile, subscription_qos
from rz_bag.errors import BagError
from rz_bag.schemas import message_definition
from rz_bridge.address import DEFAULT_HOST, DEFAULT_PORT, Address, is_loopback
from rz_bridge.demand import Demand
from rz_bridge.errors import BridgeError
from rz_ros.lockstep import Follower, declare_lockstep, upstream_of
from rz_ros.parameters import declare_value
from rz_ros.spin import run_node
from rz_ros.timers import steady_timer

__all__ = ["Bridge", "main"]

_TICK = 0.05  # s between applying client (un)subscriptions
_DISCOVER_EVERY = 10  # ticks between graph polls


class _Listener(foxglove.websocket.ServerListener):
    """The server's callbacks (its own thread): only count, the node applies."""

    def __init__(self, demand: Demand) -> None:
        self._demand = demand

    def on_subscribe(self, client: foxglove.websocket.Client, channel: foxglove.websocket.ChannelView) -> None:
        self._demand.subscribe(channel.topic)

    def on_unsubscribe(self, client: foxglove.websocket.Client, channel: foxglove.websocket.ChannelView) -> None:
        self._demand.unsubscribe(channel.topic)


class Bridge(Node):
    """Serves the graph's topics to Foxglove clients."""

    def __init__(self) -> None:
        super().__init__("foxglove_bridge")
        host = str(declare_value(self, "host", DEFAULT_HOST,
                                 "address to listen on; the protocol has no authentication"))
        port = int(declare_value(self, "port", DEFAULT_PORT, "TCP port; 0 = any free port", (0, 65535)))
        backlog = int(declare_value(self, "message_backlog", 100_000, "messages buffered per client before the oldest "
                                    "is dropped (about 10 MB of the graph's messages, foxglove_bridge's default "
                                    "buffer)", (16, 10_000_000)))
        topics = declare_value(self, "topics", Parameter.Type.STRING_ARRAY,
                               "absolute names of the topics to serve; unset = every topic")
        self._only: set[str] | None = set(topics) if topics else None
        self._log: RcutilsLogger = Node.get_logger(self)
        self._demand = Demand()
        self._foxglove = foxglove.Context()
        self._channels: dict[str, foxglove.Channel] = {}
        self._types: dict[str, str] = {}
        self._ros_subs: dict[str, Subscription] = {}
        address = Address(host, port)
        try:
            self._server = foxglove.start_server(
                name="rz", host=host, port=port, context=self._foxglove, server_listener=_Listener(self._demand),
                supported_encodings=["cdr"], message_backlog_size=backlog)
        except RuntimeError as err:
            reason = str(err).removeprefix("FoxgloveError: ")
            raise BridgeError(f"foxglove bridge: cannot listen on {address}: {reason}") from None
        self.port = self._server.port
        if not is_loopback(host):
            self._log.warning(f"listening on {host}, reachable from other machines: the Foxglove protocol has no "
                              f"authentication")
        self._log.info(f"foxglove bridge on ws://{Address(host, self.port)}")
        self._ticks = 0
        self._discover()
        self._timer = steady_timer(self, _TICK, self._tick)
        # lockstep.upstream: the progress topics of the nodes whose topics are served
        lockstep = declare_lockstep(self, ["/clock"])
        self._follower = (Follower(self, upstream_of(self), lambda: True, lambda _now: None)
                          if lockstep.enabled else None)

    def _tick(self) -> None:
        self._ticks += 1
        if self._ticks % _DISCOVER_EVERY == 0:
            self._discover()
        for topic, wanted in self._demand.changes().items():
            if wanted and topic not in self._ros_subs:
                self._subscribe(topic)
            elif not wanted and topic in self._ros_subs:
                self.destroy_subscription(self._ros_subs.pop(topic))
                self._log.debug(f"unsubscribed from {topic}")

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._channels or (self._only is not None and topic not in self._only) or len(types) != 1:
                continue
            if not self.get_publishers_info_by_topic(topic):
                continue
            type_name = types[0]
            try:
                definition, _ = message_definition(type_name)
            except BagError as err:
                self._log.error(f"not serving {topic}: {err}")
                self._channels[topic] = None  # type: ignore[assignment]  # tried once; a None is never logged to
                continue
            schema = foxglove.Schema(name=type_name, encoding="ros2msg", data=definition.encode())
            self._channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                                     context=self._foxglove)
            self._types[topic] = type_name

    def _subscribe(self, topic: str) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            return
        try:
            cls = message_class(self._types[topic])
        except BagError as err:
            self._log.error(f"not serving {topic}: {err}")
            return
        offered = [offered_profile(p.qos_profile) for p in self.get_publishers_info_by_topic(topic)]
        log = channel.base.log
        self._ros_subs[topic] = self.create_subscription(
            cls, topic, partial(_forward, log), subscription_qos(offered), raw=True)
        self._log.debug(f"subscribed to {topic}")

    def close(self) -> None:
        """Stop the server (idempotent)."""
        self._server.stop()


def _forward(log: Any, data: bytes) -> None:
    log(data, time.time_ns())  # the CDR bytes as received, stamped with the receive time


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_bridge bridge``; exit status 1 if the server cannot listen."""
    return run_node(lambda _corner: Bridge(), args, startup_errors=(BridgeError, ParameterException),
                    startup_status=1)


if __name__ == "__main__":
    sys.exit(main())
