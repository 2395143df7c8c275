"""The replay schedule of a bag: which message goes out on which topic, and when (pure, no rclpy).

A :class:`Schedule` maps the bag's log times to wall-clock offsets from the start of
playback::

    wall_offset_s = (log_time_ns - bag_start_ns - start_offset * 1e9) / 1e9 / rate

where ``bag_start_ns`` is the bag's first log time (over every topic, not only the
played ones). Messages before ``bag_start + start_offset`` are skipped. With ``loop``, the
window ``[bag_start + start_offset, bag_end]`` repeats without a pause: iteration ``k``
adds ``k * period_s`` with ``period_s = (bag_end - bag_start - start_offset) / rate``,
at least :data:`MIN_LOOP_PERIOD_S` (so a one-message bag loops at 1 kHz, not infinitely fast).

The player node (:mod:`rz_bag.player_node`) paces this schedule to the wall clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

from rz_bag.errors import BagError

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator, Mapping

    from rz_bag.metadata import QosProfile
    from rz_bag.reader import BagContents

__all__ = ["MIN_LOOP_PERIOD_S", "OutputTopic", "PlaybackOptions", "Schedule", "ScheduledMessage", "parse_remap"]

MIN_LOOP_PERIOD_S = 1e-3


class ScheduledMessage(NamedTuple):
    """One message to publish: when (seconds after playback starts), where, and its raw CDR bytes."""

    wall_offset_s: float
    topic: str
    type: str
    data: bytes
    log_time_ns: int


class OutputTopic(NamedTuple):
    """A topic the replay publishes: its (remapped) name, type and the recorded offered QoS."""

    name: str
    type: str
    offered_qos_profiles: tuple[QosProfile, ...]


@dataclass(frozen=True)
class PlaybackOptions:
    """What to play and how fast.

    Attributes:
        rate: Playback speed, bag seconds per wall second; > 0.
        start_offset: Bag seconds to skip from the bag start; >= 0.
        topics: Input topics to play; empty plays every topic.
        remaps: Input topic name -> output topic name.
        loop: Repeat the window forever.
    """

    rate: float = 1.0
    start_offset: float = 0.0
    topics: tuple[str, ...] = ()
    remaps: Mapping[str, str] = field(default_factory=dict)
    loop: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise BagError(f"rate must be a finite number > 0, got {self.rate}")
        if not (math.isfinite(self.start_offset) and self.start_offset >= 0.0):
            raise BagError(f"start offset must be a finite number of seconds >= 0, got {self.start_offset}")


def parse_remap(rule: str) -> tuple[str, str]:
    """Parse a ``from:=to`` remap rule.

    Raises:
        BagError: The rule has no ``:=`` or an empty side.
    """
    source, sep, target = rule.partition(":=")
    if not sep or not source.strip() or not target.strip():
        raise BagError(f"remap must be 'from:=to' with both names given, got {rule!r}")
    return source.strip(), target.strip()


class Schedule:
    """The replay of one bag with :class:`PlaybackOptions`; iterate it for the messages in order."""

    def __init__(self, bag: BagContents, options: PlaybackOptions) -> None:
        """Check the options against the bag.

        Raises:
            BagError: A requested topic is not in the bag, or two topics with different
                types are remapped onto one name.
        """
        self.bag = bag
        self.options = options
        known = {t.name: t for t in bag.info.topics}
        missing = sorted(set(options.topics) - set(known))
        if missing:
            raise BagError(f"topics not in bag {bag.directory}: {', '.join(missing)}; "
                           f"it has {', '.join(sorted(known)) or 'none'}")
        self.input_topics: tuple[str, ...] = tuple(sorted(set(options.topics) if options.topics else known))
        outputs: dict[str, OutputTopic] = {}
        for name in self.input_topics:
            topic = known[name]
            out = options.remaps.get(name, name)
            seen = outputs.get(out)
            if seen is not None and seen.type != topic.type:
                raise BagError(f"remap puts {name} [{topic.type}] onto {out}, which already carries {seen.type}")
            profiles = tuple(topic.offered_qos_profiles) + (seen.offered_qos_profiles if seen else ())
            outputs[out] = OutputTopic(out, topic.type, profiles)
        self.outputs: tuple[OutputTopic, ...] = tuple(outputs[k] for k in sorted(outputs))
        info = bag.info
        self.start_ns: int = info.starting_time_ns + round(options.start_offset * 1e9)
        self.end_ns: int = info.starting_time_ns + info.duration_ns
        self.period_s: float = max((self.end_ns - self.start_ns) / 1e9 / options.rate, MIN_LOOP_PERIOD_S)

    def __iter__(self) -> Iterator[ScheduledMessage]:
        """Yield the messages in log-time order (forever with ``loop``, unless nothing is played)."""
        iteration = 0
        while True:
            played = False
            for message in self._window(iteration * self.period_s):
                played = True
                yield message
            iteration += 1
            if not (self.options.loop and played):
                return

    def bag_time_ns(self, wall_offset_s: float) -> int:
        """The bag time being played ``wall_offset_s`` after the start (for ``/clock``)."""
        offset = max(wall_offset_s, 0.0)
        if self.options.loop:
            offset = math.fmod(offset, self.period_s)
        return min(self.start_ns + round(offset * self.options.rate * 1e9), max(self.end_ns, self.start_ns))

    def _window(self, base_s: float) -> Iterable[ScheduledMessage]:
        remaps, rate, start = self.options.remaps, self.options.rate, self.start_ns
        for m in self.bag.messages(self.input_topics):
            if m.log_time_ns < start:
                continue
            offset = base_s + (m.log_time_ns - start) / 1e9 / rate
            yield ScheduledMessage(offset, remaps.get(m.topic, m.topic), m.type, m.data, m.log_time_ns)
