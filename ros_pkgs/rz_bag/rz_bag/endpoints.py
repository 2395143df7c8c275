"""rclpy-side conversions for recording and playback: offered QoS, subscription and playback QoS, message classes.

The subscription QoS is chosen from what the publishers offer:

* reliability: reliable if every offering publisher is reliable, else best effort. A
  best-effort reader matches both kinds of writer; a reliable one would not match a
  best-effort writer.
* durability: volatile. A recording starts when it starts; transient-local history from
  before it is not replayed into the bag.
* history: keep_last, depth :data:`RECORD_DEPTH` = 1000. At 1 kHz that is one second of
  messages, which absorbs the ~0.3 s delivery stalls DDS shows on this kind of host
  without dropping any.

A replay publishes each topic with :func:`playback_qos` of its recorded offers: reliable if every
recorded publisher was reliable (or nothing was recorded), else best effort; transient local if
every one was, else volatile; keep last :data:`RELIABLE_DEPTH` = 1000 when reliable, so a
subscriber that falls behind for up to a second at 1 kHz loses nothing, else the recorded depth
(10 when the bag has none).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from rz_bag import metadata
from rz_bag.errors import BagError

if TYPE_CHECKING:
    from collections.abc import Sequence

    from rclpy.duration import Duration

__all__ = ["RECORD_DEPTH", "RELIABLE_DEPTH", "message_class", "offered_profile", "playback_qos", "subscription_qos"]

RECORD_DEPTH = 1000
RELIABLE_DEPTH = 1000  # keep-last depth of a reliable replayed topic


def offered_profile(qos: QoSProfile) -> metadata.QosProfile:
    """Convert a publisher's QoS (from ``get_publishers_info_by_topic``) to the bag's form."""
    return metadata.QosProfile(
        history=HistoryPolicy(qos.history).name.lower(),
        depth=qos.depth,
        reliability=ReliabilityPolicy(qos.reliability).name.lower(),
        durability=DurabilityPolicy(qos.durability).name.lower(),
        deadline_ns=_ns(qos.deadline),
        lifespan_ns=_ns(qos.lifespan),
        liveliness=LivelinessPolicy(qos.liveliness).name.lower(),
        liveliness_lease_duration_ns=_ns(qos.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),
    )


def subscription_qos(offered: Sequence[metadata.QosProfile]) -> QoSProfile:
    """Return the recording subscription's QoS for these offered profiles (see the module doc)."""
    reliable = bool(offered) and all(p.reliability == "reliable" for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=RECORD_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.VOLATILE,
    )


def message_class(type_name: str) -> type:
    """Import the Python message class of ``pkg/msg/Type`` (needed for type support).

    Raises:
        BagError: The name is malformed or the class cannot be imported.
    """
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise BagError(f"message type must be 'pkg/msg/Type', got {type_name!r}")
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)  # type: ignore[no-any-return]
    except (ImportError, AttributeError) as err:
        raise BagError(f"cannot import the message class of {type_name}: {err}") from err


def _ns(duration: Duration) -> int:
    return min(max(int(duration.nanoseconds), 0), metadata.INFINITE_NS)


def playback_qos(offered: Sequence[metadata.QosProfile]) -> QoSProfile:
    """The publisher QoS that replays a topic recorded with these offered profiles (the module doc says how)."""
    reliable = not offered or all(p.reliability == "reliable" for p in offered)
    transient = bool(offered) and all(p.durability == "transient_local" for p in offered)
    depth = RELIABLE_DEPTH if reliable else max((p.depth for p in offered), default=0) or 10
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)
