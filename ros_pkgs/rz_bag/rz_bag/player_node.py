"""The ``player`` node: republishes a bag's raw CDR messages with their recorded timing and QoS.

The schedule comes from :mod:`rz_bag.playback`; a 2 ms timer publishes every message that is
due (a few per wake-up at 1 kHz), as raw bytes, so nothing is deserialized.

QoS per output topic, from the bag's offered profiles: :func:`rz_bag.endpoints.playback_qos`.

Start: with ``wait_for_subscribers`` N > 0, the first message goes out once every reliable
output topic has at least N matched subscriptions, plus ``start_delay`` for the other side of
the match to settle, or after ``wait_timeout`` seconds with a warning naming the topics that
were short. End: once the last message is out, the node waits up to 5 s for reliable
subscribers to acknowledge everything, then finishes (exit status 0); with ``loop`` it never
ends. A bag that turns out unreadable part-way (a damaged chunk) ends the replay there, with
the error logged and exit status 1. With ``clock``, ``/clock`` (best effort, keep last 1)
carries the bag time being played, every 5 ms while playing.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING

from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from rz_bag.endpoints import message_class, playback_qos
from rz_bag.errors import BagError
from rz_bag.playback import PlaybackOptions, Schedule, ScheduledMessage, parse_remap
from rz_bag.reader import open_bag
from rz_ros.parameters import declare_value
from rz_ros.qos import CLOCK_QOS
from rz_ros.spin import run_node

if TYPE_CHECKING:
    from collections.abc import Sequence

    from rclpy.impl.rcutils_logger import RcutilsLogger
    from rclpy.publisher import Publisher


__all__ = ["Player", "main"]

_TICK_S = 0.002
_CLOCK_PERIOD_S = 0.005
_ACK_TIMEOUT_S = 5.0


class Player(Node):
    """Plays the bag ``bag`` (parameters below; ``overrides`` sets them in-process)."""

    def __init__(self, overrides: Sequence[Parameter] = ()) -> None:
        super().__init__("player", parameter_overrides=list(overrides))
        # Through Node: mypy names an inherited method after the subclass, which rclpy's
        # untyped_calls_exclude does not cover; this is the same logger object.
        self._log: RcutilsLogger = Node.get_logger(self)
        path = declare_value(self, "bag", Parameter.Type.STRING, "bag directory or .mcap file to play")
        rate = declare_value(self, "rate", 1.0, "bag seconds per wall second", (1e-6, 1e6))
        offset = declare_value(self, "start_offset", 0.0, "bag seconds to skip from the start", (0.0, 1e9))
        topics = declare_value(self, "topics", Parameter.Type.STRING_ARRAY, "topics to play; unset plays all")
        remaps = declare_value(self, "remaps", Parameter.Type.STRING_ARRAY, "'from:=to' output topic renames")
        loop = declare_value(self, "loop", False, "repeat the bag forever")
        clock = declare_value(self, "clock", False, "publish the bag time on /clock")
        self._wait_count = int(declare_value(self, "wait_for_subscribers", 0, "subscriptions each reliable output "
                                             "topic needs before the first message", (0, 1000)))
        self._wait_timeout = float(declare_value(self, "wait_timeout", 10.0, "seconds to wait for them at most",
                                                 (0.0, 3600.0)))
        self._start_delay = float(declare_value(self, "start_delay", 0.3, "seconds after the wait is met (only when "
                                                "wait_for_subscribers > 0)", (0.0, 60.0)))
        if not path:
            raise BagError("parameter 'bag' is required: the bag directory or .mcap file to play")
        options = PlaybackOptions(rate=float(rate), start_offset=float(offset), topics=tuple(topics or ()),
                                  remaps=dict(parse_remap(r) for r in remaps or ()), loop=bool(loop))
        self.schedule = Schedule(open_bag(str(path)), options)
        self._outputs: dict[str, Publisher] = {}
        self._reliable: list[Publisher] = []
        for out in self.schedule.outputs:
            qos = playback_qos(out.offered_qos_profiles)
            self._outputs[out.name] = self.create_publisher(message_class(out.type), out.name, qos)
            if qos.reliability == ReliabilityPolicy.RELIABLE:
                self._reliable.append(self._outputs[out.name])
        self._clock_pub = self.create_publisher(Clock, "/clock", CLOCK_QOS) if clock else None
        self._messages = iter(self.schedule)
        self._next: ScheduledMessage | None = next(self._messages, None)
        self._deadline = time.monotonic() + self._wait_timeout
        self._t0: float | None = None
        self._last_clock = -1.0
        self.published = 0
        self.finished = False
        self.exit_code = 0
        self._log.info(f"playing {path}: {', '.join(self._outputs) or 'nothing'} at rate {rate:g}")
        self._tick_timer = self.create_timer(_TICK_S, self._tick)

    def _tick(self) -> None:
        now = time.monotonic()
        if self._t0 is None and not self._start(now):
            return
        assert self._t0 is not None
        elapsed = now - self._t0
        if elapsed < 0.0:
            return
        while self._next is not None and self._next.wall_offset_s <= elapsed:
            self._outputs[self._next.topic].publish(self._next.data)  # raw CDR, header included
            self.published += 1
            self._next = self._following()
        if self._clock_pub is not None and now - self._last_clock >= _CLOCK_PERIOD_S:
            sec, nanosec = divmod(self.schedule.bag_time_ns(elapsed), 1_000_000_000)
            self._clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=nanosec)))
            self._last_clock = now
        if self._next is None:
            self._finish()

    def _following(self) -> ScheduledMessage | None:
        """The next message; None at the end, or where the bag turns out unreadable (then exit status 1)."""
        try:
            return next(self._messages, None)
        except BagError as err:  # a damaged chunk, or rosbags failing, in the middle of the bag
            self._log.error(f"stopped after {self.published} messages: {err}")
            self.exit_code = 1
            return None

    def _start(self, now: float) -> bool:
        """Whether playback may start; sets the start time once the subscribers are there or the wait ran out."""
        short = [p.topic_name for p in self._reliable if p.get_subscription_count() < self._wait_count]
        if short and now < self._deadline:
            return False
        if short:
            self._log.warning(f"starting after {self._wait_timeout:g} s without {self._wait_count} "
                                      f"subscriber(s) on {', '.join(short)}")
        self._t0 = now + (self._start_delay if self._wait_count > 0 and not short else 0.0)
        return True

    def _finish(self) -> None:
        self._tick_timer.cancel()
        for publisher in self._reliable:
            if not publisher.wait_for_all_acked(Duration(seconds=_ACK_TIMEOUT_S)):
                self._log.warning(f"{publisher.topic_name}: not every message was acknowledged")
        self._log.info(f"played {self.published} messages")
        self.finished = True


def main(args: list[str] | None = None, overrides: Sequence[Parameter] = ()) -> int:
    """Entry point of ``ros2 run rz_bag player --ros-args -p bag:=DIR``; exit status 1 if it cannot play."""
    return run_node(lambda _corner: Player(overrides), args, startup_errors=(BagError, ParameterException),
                    startup_status=1)


if __name__ == "__main__":
    sys.exit(main())
