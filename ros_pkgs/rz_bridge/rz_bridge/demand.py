"""Which topics the bridge's clients want, counted across clients and handed to the node's thread.

The WebSocket server calls ``subscribe``/``unsubscribe`` from its own thread; the node applies
the changes on its executor thread (``changes``), creating a ROS subscription for a topic when
its first client subscribes and destroying it when the last one leaves, as foxglove_bridge
does. Without a client the bridge therefore costs the graph nothing per message.
"""

from __future__ import annotations

import threading
from collections import Counter

__all__ = ["Demand"]


class Demand:
    """Client subscriptions per topic (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._counts: Counter[str] = Counter()
        self._dirty: set[str] = set()

    def subscribe(self, topic: str) -> None:
        """One more client subscription to ``topic``."""
        with self._lock:
            self._counts[topic] += 1
            self._dirty.add(topic)

    def unsubscribe(self, topic: str) -> None:
        """One fewer (a count never goes below zero)."""
        with self._lock:
            if self._counts[topic] > 0:
                self._counts[topic] -= 1
            self._dirty.add(topic)

    def wanted(self, topic: str) -> bool:
        """Whether any client subscribes to ``topic`` now."""
        with self._lock:
            return self._counts[topic] > 0

    def changes(self) -> dict[str, bool]:
        """Topics whose demand may have changed since the last call -> wanted now."""
        with self._lock:
            dirty, self._dirty = self._dirty, set()
            return {topic: self._counts[topic] > 0 for topic in sorted(dirty)}
