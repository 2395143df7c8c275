"""Write a rosbag2 bag: one chunked MCAP file plus ``metadata.yaml`` (v9), as Jazzy does.

Layout of a bag directory ``<dir>``: ``<dir>/<dirname>_0.mcap`` and ``<dir>/metadata.yaml``.
The MCAP file has profile ``ros2``, one ``ros2msg`` schema per message type, one ``cdr``
channel per topic (metadata ``offered_qos_profiles`` and ``topic_type_hash``) and the
metadata record ``rosbag2`` (``serialized_metadata``), written at open with zero counts and
again at close, as rosbag2 does; the last one is the valid one.

Durability: messages are collected in memory into chunks of ``chunk_size`` bytes (default
256 KiB) and each finished chunk is handed to the operating system whole, with its message
index, straight away (the file is unbuffered on the Python side). If the process is killed,
at most the chunk in progress, i.e. at most ``chunk_size`` bytes of messages, is lost;
:func:`rz_bag.reader.open_bag` recovers every complete chunk of such a file. The summary
(statistics, chunk index) and ``metadata.yaml`` exist only after :meth:`BagWriter.close`.
``metadata.yaml`` is written to a temporary file and renamed, so it is either whole or absent.

Chunk compression (zstd) is MCAP-internal: ``compression_format`` and ``compression_mode``
stay ``""`` in the metadata, as rosbag2's MCAP plugin leaves them (a non-empty value would
make rosbag2 try to decompress the whole file).
"""

from __future__ import annotations

import dataclasses
import io
import os
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Self

from mcap.writer import CompressionType, Writer

from rz_bag._version import __version__
from rz_bag.errors import BagError, BagWriteError
from rz_bag.metadata import (
    METADATA_FILENAME,
    BagInfo,
    FileInfo,
    TopicInfo,
    dump_metadata_yaml,
    qos_yaml_string,
    serialized_metadata,
)
from rz_bag.schemas import message_definition

if TYPE_CHECKING:
    from types import TracebackType

__all__ = ["COMPRESSIONS", "DEFAULT_CHUNK_SIZE", "BagWriter"]

DEFAULT_CHUNK_SIZE = 262_144
_NO_TIME = 2**64
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}


def _library() -> str:
    try:
        mcap_version = version("mcap")
    except PackageNotFoundError:
        mcap_version = "unknown"
    return f"rz_bag {__version__}; mcap {mcap_version}"


class _UnbufferedFile:
    """A write-only file that hands every write to the OS at once (no Python-side buffer).

    The mcap writer writes whole records (a finished chunk, its message index, ...), so
    each reaches the file in one or two system calls and nothing waits in a buffer.
    """

    def __init__(self, path: Path) -> None:
        self._raw = io.FileIO(path, "xb")

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        while view:
            written = self._raw.write(view)
            view = view[written or 0 :]
        return len(data)

    def tell(self) -> int:
        return self._raw.tell()

    def flush(self) -> None:
        """Nothing is buffered here."""

    def sync(self) -> None:
        os.fsync(self._raw.fileno())

    def close(self) -> None:
        self._raw.close()


class BagWriter:
    """Writes one rosbag2 (v9, MCAP) bag directory.

    Example:
        >>> with BagWriter("bags/run1") as bag:  # doctest: +SKIP
        ...     ch = bag.add_topic(TopicInfo("/joint_states", "sensor_msgs/msg/JointState"))
        ...     bag.write(ch, time.time_ns(), cdr_bytes)

    Args:
        directory: Bag directory to create; it must not exist or be empty.
        chunk_size: Uncompressed chunk size in bytes; a chunk is written once it exceeds this.
        compression: ``"zstd"`` or ``"none"`` (per chunk).

    Raises:
        BagWriteError: Bad option, the directory exists and is not empty, or it cannot be
            created or written.
    """

    def __init__(
        self,
        directory: str | os.PathLike[str],
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
    ) -> None:
        if not isinstance(chunk_size, int) or isinstance(chunk_size, bool) or chunk_size <= 0:
            raise BagWriteError(f"chunk_size must be a positive number of bytes, got {chunk_size!r}")
        if compression not in COMPRESSIONS:
            raise BagWriteError(f"compression must be one of {', '.join(COMPRESSIONS)}, got {compression!r}")
        self.directory = Path(directory)
        self.file_name = f"{self.directory.resolve().name}_0.mcap"
        self.file_path = self.directory / self.file_name
        self._file = self._create()
        mode = COMPRESSIONS[compression]
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=mode)  # type: ignore[arg-type]
        self._topics: dict[int, TopicInfo] = {}
        self._names: set[str] = set()
        self._schemas: dict[str, int] = {}
        self._sequences: dict[int, int] = {}  # channel id -> messages written = next MCAP sequence
        self._first_ns = _NO_TIME  # min and max log time written
        self._last_ns = -1
        self._final: BagInfo | None = None  # set by close()
        self._add_message = self._mcap.add_message
        try:
            self._mcap.start(profile="ros2", library=_library())
            self._write_rosbag2_record()
        except OSError as err:
            self._file.close()
            raise BagWriteError(f"cannot write bag file {self.file_path}: {err.strerror}") from err

    def _create(self) -> _UnbufferedFile:
        directory = self.directory
        try:
            if directory.exists() and (not directory.is_dir() or any(directory.iterdir())):
                what = "is not empty" if directory.is_dir() else "exists and is not a directory"
                raise BagWriteError(f"bag directory {directory} {what}; choose a new output directory")
            directory.mkdir(parents=True, exist_ok=True)
            return _UnbufferedFile(self.file_path)
        except OSError as err:
            raise BagWriteError(f"cannot create bag {self.file_path}: {err.strerror or err}") from err

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(self._counts().values())

    def add_topic(self, topic: TopicInfo) -> int:
        """Register a topic; returns the channel id to pass to :meth:`write`.

        The schema of its type is written once per type. An empty ``type_description_hash``
        is filled in from :func:`rz_bag.schemas.message_definition`.

        Raises:
            BagWriteError: The bag is closed, the topic is already registered, its
                serialization format is not ``cdr``, or its type is unknown.
        """
        self._check_open()
        if topic.name in self._names:
            raise BagWriteError(f"topic {topic.name} is already registered in {self.file_path}")
        if topic.serialization_format != "cdr":
            raise BagWriteError(f"serialization_format must be 'cdr', got {topic.serialization_format!r}")
        try:
            definition, known_hash = message_definition(topic.type)
        except BagError as err:
            raise BagWriteError(f"cannot register topic {topic.name}: {err}") from err
        type_hash = topic.type_description_hash or known_hash
        if topic.type not in self._schemas:
            self._schemas[topic.type] = self._mcap.register_schema(topic.type, "ros2msg", definition.encode())
        channel_id = self._mcap.register_channel(
            topic.name,
            "cdr",
            self._schemas[topic.type],
            {"offered_qos_profiles": qos_yaml_string(topic.offered_qos_profiles), "topic_type_hash": type_hash},
        )
        self._topics[channel_id] = dataclasses.replace(topic, type_description_hash=type_hash, message_count=0)
        self._names.add(topic.name)
        self._sequences[channel_id] = 0
        return channel_id

    def write(self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Append one serialized message (CDR with its 4-byte encapsulation header).

        Args:
            channel_id: As returned by :meth:`add_topic`.
            log_time_ns: Reception time (MCAP ``log_time``).
            data: The serialized message.
            publish_time_ns: Send time; the log time if unknown.

        Raises:
            BagWriteError: Unknown channel, or the bag is closed.
        """
        sequences = self._sequences
        try:
            sequence = sequences[channel_id]
        except KeyError:
            self._check_open()
            raise BagWriteError(f"channel {channel_id!r} is not registered in {self.file_path}") from None
        sequences[channel_id] = sequence + 1
        # Plain comparisons: this is the hot path, and min()/max() calls cost more.
        if log_time_ns > self._last_ns:  # noqa: PLR1730
            self._last_ns = log_time_ns
        if log_time_ns < self._first_ns:  # noqa: PLR1730
            self._first_ns = log_time_ns
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        self._add_message(channel_id, log_time_ns, data, publish, sequence & 0xFFFFFFFF)  # MCAP sequence is u32

    def info(self) -> BagInfo:
        """Return the bag metadata as of now (counts of the messages written so far)."""
        counts = self._counts()
        total = sum(counts.values())
        start = self._first_ns if total else 0
        duration = self._last_ns - self._first_ns if total else 0
        topics = [dataclasses.replace(t, message_count=counts[ch]) for ch, t in self._topics.items()]
        return BagInfo(
            duration_ns=duration,
            starting_time_ns=start,
            message_count=total,
            topics=topics,
            relative_file_paths=[self.file_name],
            files=[FileInfo(self.file_name, start, duration, total)],
        )

    def close(self) -> BagInfo:
        """Finish the MCAP file (summary, statistics, chunk index) and write ``metadata.yaml``.

        Safe to call twice; the second call only returns the metadata.

        Raises:
            BagWriteError: The file or the metadata cannot be written.
        """
        if self._final is not None:
            return self._final
        info = self.info()
        self._final = info
        self._sequences = {}  # write() now fails with "closed"
        try:
            self._write_rosbag2_record(info)
            self._mcap.finish()
            self._file.sync()
        except OSError as err:
            raise BagWriteError(f"cannot finish bag file {self.file_path}: {err.strerror}") from err
        finally:
            self._file.close()
        self._write_metadata_yaml(info)
        return info

    def _counts(self) -> dict[int, int]:
        if self._final is not None:
            return {ch: t.message_count for ch, t in zip(self._topics, self._final.topics, strict=True)}
        return dict(self._sequences)

    def _write_rosbag2_record(self, info: BagInfo | None = None) -> None:
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(info or self.info())})

    def _write_metadata_yaml(self, info: BagInfo) -> None:
        final = self.directory / METADATA_FILENAME
        temporary = final.with_name(METADATA_FILENAME + ".tmp")
        try:
            with temporary.open("w", encoding="utf-8") as out:
                out.write(dump_metadata_yaml(info))
                out.flush()
                os.fsync(out.fileno())
            temporary.replace(final)
        except OSError as err:
            raise BagWriteError(f"cannot write bag metadata {final}: {err.strerror}") from err

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._final is not None

    def _check_open(self) -> None:
        if self._final is not None:
            raise BagWriteError(f"bag {self.file_path} is closed")
