"""The general path: storage files that :mod:`rz_bag.reader` does not read itself, read with rosbags.

:mod:`rz_bag.reader` reads the MCAP files written by :class:`rz_bag.writer.BagWriter` itself
(bounded, truncation-safe, in bulk). Every other storage file of a bag comes here, to
``rosbags.rosbag2.Reader``, one file at a time:

* sqlite3 files (``.db3``, rosbag2's default storage before Iron), recognised by their
  ``SQLite format 3`` magic;
* finished MCAP files written by any other library (rosbag2's MCAP plugin, rosbags, the
  Foxglove writers): rosbags reads them through their own chunk index, whatever their
  layout (messages outside chunks, lz4, no message indexes).

Topics, counts and offered QoS come from the file itself (its tables or records), converted to
:class:`~rz_bag.metadata.TopicInfo`; messages come out in log-time order as the stored CDR
bytes, exactly as the fast path gives them.

Errors: rosbags raises ``ReaderError`` for what it recognises as malformed, but its parsers
can also fail with struct, index, key, Unicode, SQLite (apsw) or decompression errors, and
which ones is not documented. Every exception raised while rosbags opens or reads a file is
therefore turned, here at the one boundary with rosbags, into a
:class:`~rz_bag.errors.BagReadError` naming the file and the cause.

Bounds: an MCAP file reaches rosbags only once :func:`rz_bag.storage.checked_summary` has read
its summary with bounded reads and found every chunk inside the file and at most
:data:`~rz_bag.storage.MAX_CHUNK_BYTES` uncompressed (rosbags reads chunks through that
index); a sqlite3 file is read by SQLite, which checks its own page structure. Truncated MCAP
files never come here: rosbags needs their footer, the fast path's sequential scan does not.
"""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

from rosbags.interfaces import ConnectionExtRosbag2
from rosbags.rosbag2 import Reader

from rz_bag.errors import BagError, BagReadError
from rz_bag.metadata import (
    DURABILITY,
    HISTORY,
    INFINITE_NS,
    LIVELINESS,
    RELIABILITY,
    BagInfo,
    FileInfo,
    QosProfile,
    TopicInfo,
)

if TYPE_CHECKING:
    from collections.abc import Iterator
    from enum import Enum
    from pathlib import Path

    from rosbags.interfaces import Qos, QosTime

__all__ = ["SQLITE_MAGIC", "file_info", "file_messages", "is_sqlite"]

#: The first 16 bytes of every SQLite 3 database file.
SQLITE_MAGIC = b"SQLite format 3\x00"
_NS = 1_000_000_000
_MAX_DEPTH = 2**32 - 1


def is_sqlite(file: Path) -> bool:
    """Whether ``file`` starts with the SQLite 3 magic.

    Raises:
        OSError: The file cannot be read.
    """
    with file.open("rb") as stream:
        return stream.read(len(SQLITE_MAGIC)) == SQLITE_MAGIC


@contextlib.contextmanager
def _rosbags_errors(file: Path, doing: str) -> Iterator[None]:
    """Turn whatever rosbags raises into a BagReadError (see the module doc)."""
    try:
        yield
    except BagError:
        raise
    except Exception as err:
        text = str(err) or repr(err)
        raise BagReadError(f"cannot {doing} {file} with rosbags: {type(err).__name__}: {text[:300]}") from err


def file_info(file: Path) -> BagInfo:
    """The metadata of one storage file, as rosbags reads it (topics, counts, QoS, times).

    Raises:
        BagReadError: rosbags cannot open the file.
    """
    with _rosbags_errors(file, "open"), Reader(file) as reader:
        storage = "sqlite3" if is_sqlite(file) else "mcap"
        topics: dict[str, TopicInfo] = {}
        for conn in reader.connections:
            ext = conn.ext
            fmt, offered = (ext.serialization_format, ext.offered_qos_profiles) \
                if isinstance(ext, ConnectionExtRosbag2) else ("cdr", [])
            seen = topics.get(conn.topic)
            profiles = [*(seen.offered_qos_profiles if seen else []), *(_qos(q) for q in offered)]
            topics[conn.topic] = TopicInfo(conn.topic, conn.msgtype, fmt, profiles, conn.digest or "",
                                           conn.msgcount + (seen.message_count if seen else 0))
        count = int(reader.message_count)
        start = int(reader.start_time) if count else 0
        duration = int(reader.duration) - 1 if count else 0  # rosbags' duration includes the last nanosecond
    return BagInfo(duration_ns=duration, starting_time_ns=start, message_count=count, topics=list(topics.values()),
                   relative_file_paths=[file.name], files=[FileInfo(file.name, start, duration, count)],
                   storage_identifier=storage)


def file_messages(file: Path, topics: frozenset[str] | None) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, type, log time [ns], CDR bytes) of the file's messages on ``topics`` (None: all), in log-time order.

    Raises:
        BagReadError: rosbags cannot open the file or read a message (a damaged chunk or page).
    """
    with _rosbags_errors(file, "read"), Reader(file) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        if not connections:  # rosbags reads every connection when given none
            return
        for connection, timestamp, data in reader.messages(connections=connections):
            yield connection.topic, connection.msgtype, int(timestamp), bytes(data)


def _qos(profile: Qos) -> QosProfile:
    """rosbags' parsed QoS as the v9 profile (policies rosbag2 v9 cannot name become ``unknown``)."""
    return QosProfile(
        history=_policy(profile.history, HISTORY),
        depth=min(max(int(profile.depth), 0), _MAX_DEPTH),
        reliability=_policy(profile.reliability, RELIABILITY),
        durability=_policy(profile.durability, DURABILITY),
        deadline_ns=_ns(profile.deadline),
        lifespan_ns=_ns(profile.lifespan),
        liveliness=_policy(profile.liveliness, LIVELINESS),
        liveliness_lease_duration_ns=_ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def _policy(value: Enum, allowed: tuple[str, ...]) -> str:
    name = value.name.lower()
    return name if name in allowed else "unknown"


def _ns(time: QosTime) -> int:
    return min(max(int(time.sec) * _NS + int(time.nsec), 0), INFINITE_NS)
