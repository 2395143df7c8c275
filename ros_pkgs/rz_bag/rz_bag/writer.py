"""Write a rosbag2 bag: chunked MCAP files plus ``metadata.yaml`` (v9), as Jazzy does.

Layout of a bag directory ``<dir>``: ``<dir>/<dirname>_0.mcap`` and ``<dir>/metadata.yaml``;
a split bag continues in ``<dirname>_1.mcap``, ``<dirname>_2.mcap``, ... Each MCAP file has
profile ``ros2``, one ``ros2msg`` schema per message type, one ``cdr`` channel per topic
(metadata ``offered_qos_profiles`` and ``topic_type_hash``) and the metadata record
``rosbag2`` (``serialized_metadata``), written at open with zero counts and again at close,
as rosbag2 does; the last one is the valid one.

Durability: messages are collected in memory into chunks of ``chunk_size`` bytes (default
256 KiB) and each finished chunk is handed to the operating system whole, with its message
index, straight away (the file is unbuffered on the Python side). If the process is killed,
at most the chunk in progress, i.e. at most ``chunk_size`` bytes of messages, is lost;
:func:`rz_bag.reader.open_bag` recovers every complete chunk of such a file. The summary
(statistics, chunk index) and ``metadata.yaml`` exist only after :meth:`BagWriter.close`.
``metadata.yaml`` is written to a temporary file and renamed, so it is either whole or absent.

Splitting, as ``ros2 bag record --max-bag-size/--max-bag-duration`` does: before a message is
written, the current file is finished and the next one opened if the file has reached
``max_bag_size`` bytes on disk (completed chunks; so a file exceeds it by at most one chunk
and its summary) or if the message's log time is more than ``max_bag_duration`` after the
file's first message. Every file is a complete MCAP file with every schema and channel;
``relative_file_paths`` and ``files`` (start, duration and count per file) list them in
order; topic counts are totals. MCAP sequence numbers count each channel's messages across
the whole bag, so consecutive numbers across files show that nothing was lost at a split.

A failed write (disk full, file size limit: ``OSError``) raises :class:`BagWriteError` and the
writer stops: what was written before stays readable and :mod:`rz_bag.repair` can rewrite it.

The scenario (``scenario``: the ``ros__parameters`` file the nodes run with) is written before
any message: ``<dir>/params.yaml`` first (temporary file, fsync, rename), then in every MCAP
file an attachment and a metadata record right after the header (:mod:`rz_bag.scenario`), so
a bag cut short at any point still carries it.

Chunk compression (zstd) is MCAP-internal: ``compression_format`` and ``compression_mode``
stay ``""`` in the metadata, as rosbag2's MCAP plugin leaves them (a non-empty value would
make rosbag2 try to decompress the whole file).
"""

from __future__ import annotations

import dataclasses
import errno
import io
import os
import time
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
from rz_bag.scenario import (
    MAX_SCENARIO_BYTES,
    SCENARIO_FILENAME,
    SCENARIO_MEDIA_TYPE,
    SCENARIO_METADATA,
    scenario_metadata,
)
from rz_bag.schemas import message_definition
from rz_bag.storage import WRITER_LIBRARY

if TYPE_CHECKING:
    from types import TracebackType

__all__ = ["COMPRESSIONS", "DEFAULT_CHUNK_SIZE", "MAX_BAG_SIZE", "MIN_BAG_SIZE", "BagWriter", "UnbufferedFile"]

DEFAULT_CHUNK_SIZE = 262_144
#: Smallest ``max_bag_size`` accepted (other than 0, no splitting), and the largest.
MIN_BAG_SIZE = 65_536
MAX_BAG_SIZE = 2**53
_NO_TIME = 2**64
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}


def _library() -> str:
    try:
        mcap_version = version("mcap")
    except PackageNotFoundError:
        mcap_version = "unknown"
    return f"{WRITER_LIBRARY} {__version__}; mcap {mcap_version}"


class UnbufferedFile:
    """A write-only file that hands every write to the OS at once (no Python-side buffer).

    The mcap writer writes whole records (a finished chunk, its message index, ...), so
    each reaches the file in one or two system calls and nothing waits in a buffer.
    """

    def __init__(self, path: Path) -> None:
        self._raw = io.FileIO(path, "xb")
        self.written = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        while view:
            written = self._raw.write(view) or 0
            self.written += written
            view = view[written:]
        return len(data)

    def tell(self) -> int:
        return self.written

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
        max_bag_size: Split when a file reaches this many bytes; 0 = never, else at least
            :data:`MIN_BAG_SIZE`.
        max_bag_duration_ns: Split when a message is more than this after the file's first; 0 = never.
        scenario: Text of the parameter file the drive runs with, kept as ``params.yaml`` in
            the directory and in every MCAP file; None = none.
        code_version: What recorded it (:func:`rz_bag.scenario.code_version`), kept with the scenario.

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
        max_bag_size: int = 0,
        max_bag_duration_ns: int = 0,
        scenario: str | None = None,
        code_version: str = "",
    ) -> None:
        if not _is_int(chunk_size) or chunk_size <= 0:
            raise BagWriteError(f"chunk_size must be a positive number of bytes, got {chunk_size!r}")
        if compression not in COMPRESSIONS:
            raise BagWriteError(f"compression must be one of {', '.join(COMPRESSIONS)}, got {compression!r}")
        if not _is_int(max_bag_size) or not (max_bag_size == 0 or MIN_BAG_SIZE <= max_bag_size <= MAX_BAG_SIZE):
            raise BagWriteError(f"max_bag_size must be 0 (no splitting) or in [{MIN_BAG_SIZE}, {MAX_BAG_SIZE}] bytes, "
                                f"got {max_bag_size!r}")
        if not _is_int(max_bag_duration_ns) or max_bag_duration_ns < 0:
            raise BagWriteError(f"max_bag_duration must be 0 (no splitting) or > 0 s, got {max_bag_duration_ns!r} ns")
        scenario_bytes = None if scenario is None else scenario.encode("utf-8")
        if scenario_bytes is not None and len(scenario_bytes) > MAX_SCENARIO_BYTES:
            raise BagWriteError(f"scenario must be at most {MAX_SCENARIO_BYTES} bytes, got {len(scenario_bytes)}")
        self._scenario = scenario_bytes
        self._scenario_record = None if scenario_bytes is None else scenario_metadata(scenario_bytes, code_version)
        self.directory = Path(directory)
        self._stem = self.directory.resolve().name
        self._chunk_size, self._compression = chunk_size, COMPRESSIONS[compression]
        self._split_size = max_bag_size or _NO_TIME
        self._max_duration_ns = max_bag_duration_ns
        self._topics: dict[int, TopicInfo] = {}
        self._names: set[str] = set()
        self._sequences: dict[int, int] = {}  # channel id -> messages written = next MCAP sequence
        self._first_ns = _NO_TIME  # min and max log time written
        self._last_ns = -1
        self._closed_files: list[FileInfo] = []
        self._final: BagInfo | None = None  # set by close()
        self._failed: BagWriteError | None = None  # set when a write fails
        self._check_directory()
        self._write_scenario_file()
        self._open_file()

    def _check_directory(self) -> None:
        directory = self.directory
        try:
            if directory.exists() and (not directory.is_dir() or any(directory.iterdir())):
                what = "is not empty" if directory.is_dir() else "exists and is not a directory"
                raise BagWriteError(f"bag directory {directory} {what}; choose a new output directory")
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise BagWriteError(f"cannot create bag {directory / f'{self._stem}_0.mcap'}: "
                                f"{err.strerror or err}") from err

    def _open_file(self) -> None:
        """Start the next storage file, with every schema and channel registered so far."""
        self.file_name = f"{self._stem}_{len(self._closed_files)}.mcap"
        self.file_path = self.directory / self.file_name
        try:
            self._file = UnbufferedFile(self.file_path)
        except OSError as err:
            raise BagWriteError(f"cannot create bag {self.file_path}: {err.strerror or err}") from err
        self._mcap = Writer(self._file, chunk_size=self._chunk_size, compression=self._compression)  # type: ignore[arg-type]
        self._add_message = self._mcap.add_message
        self._schemas: dict[str, int] = {}
        self._ids: dict[int, int] = {}  # channel id -> this file's MCAP channel id
        self._file_count, self._file_first_ns, self._file_last_ns = 0, _NO_TIME, -1
        self._split_after_ns = _NO_TIME
        try:
            self._mcap.start(profile="ros2", library=_library())
            self._write_rosbag2_record()
            if self._scenario is not None and self._scenario_record is not None:
                now = time.time_ns()
                self._mcap.add_attachment(now, now, SCENARIO_FILENAME, SCENARIO_MEDIA_TYPE, self._scenario)
                self._mcap.add_metadata(SCENARIO_METADATA, self._scenario_record)
            for channel_id, topic in self._topics.items():
                self._register(channel_id, topic)
        except OSError as err:
            self._file.close()
            raise self._fail(err) from err

    def _register(self, channel_id: int, topic: TopicInfo) -> None:
        definition, _ = message_definition(topic.type)
        if topic.type not in self._schemas:
            self._schemas[topic.type] = self._mcap.register_schema(topic.type, "ros2msg", definition.encode())
        self._ids[channel_id] = self._mcap.register_channel(
            topic.name,
            "cdr",
            self._schemas[topic.type],
            {"offered_qos_profiles": qos_yaml_string(topic.offered_qos_profiles),
             "topic_type_hash": topic.type_description_hash},
        )

    def _fail(self, err: OSError) -> BagWriteError:
        """Stop writing after an OS error; every later write and close raises the same error."""
        code = errno.errorcode.get(err.errno or 0, "")
        self._failed = BagWriteError(f"cannot write bag file {self.file_path}: {err.strerror or err}"
                                     f"{f' ({code})' if code else ''}; writing stopped")
        self._counts_at_failure = dict(self._sequences)
        self._sequences = {}
        return self._failed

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
        del definition
        registered = dataclasses.replace(topic, type_description_hash=topic.type_description_hash or known_hash,
                                         message_count=0)
        channel_id = len(self._topics) + 1
        try:
            self._register(channel_id, registered)
        except OSError as err:
            raise self._fail(err) from err
        self._topics[channel_id] = registered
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
            BagWriteError: Unknown channel, the bag is closed, or the file cannot be written
                (then writing stops; see the module doc).
        """
        sequences = self._sequences
        try:
            sequence = sequences[channel_id]
        except KeyError:
            self._check_open()
            raise BagWriteError(f"channel {channel_id!r} is not registered in {self.file_path}") from None
        if self._file.written >= self._split_size or log_time_ns > self._split_after_ns:
            self._split()
        sequences[channel_id] = sequence + 1
        # Plain comparisons: this is the hot path, and min()/max() calls cost more.
        if log_time_ns > self._last_ns:
            self._last_ns = log_time_ns
        if log_time_ns < self._first_ns:
            self._first_ns = log_time_ns
        if log_time_ns > self._file_last_ns:
            self._file_last_ns = log_time_ns
        if log_time_ns < self._file_first_ns:
            self._file_first_ns = log_time_ns
            if self._max_duration_ns:
                self._split_after_ns = log_time_ns + self._max_duration_ns
        self._file_count += 1
        publish = log_time_ns if publish_time_ns is None else publish_time_ns
        try:
            self._add_message(self._ids[channel_id], log_time_ns, data, publish, sequence & 0xFFFFFFFF)  # u32
        except OSError as err:
            raise self._fail(err) from err

    def _split(self) -> None:
        """Finish the current file and continue in the next one."""
        self._finish_file(self.info())
        self._closed_files.append(self._current_file())
        self._open_file()

    def _finish_file(self, info: BagInfo) -> None:
        try:
            self._write_rosbag2_record(info)
            self._mcap.finish()
            self._file.sync()
        except OSError as err:
            raise self._fail(err) from err
        finally:
            self._file.close()

    def _current_file(self) -> FileInfo:
        if not self._file_count:
            return FileInfo(self.file_name, 0, 0, 0)
        return FileInfo(self.file_name, self._file_first_ns, self._file_last_ns - self._file_first_ns, self._file_count)

    def info(self) -> BagInfo:
        """Return the bag metadata as of now (counts of the messages written so far)."""
        counts = self._counts()
        total = sum(counts.values())
        start = self._first_ns if total else 0
        duration = self._last_ns - self._first_ns if total else 0
        topics = [dataclasses.replace(t, message_count=counts[ch]) for ch, t in self._topics.items()]
        files = [*self._closed_files, self._current_file()]
        return BagInfo(
            duration_ns=duration,
            starting_time_ns=start,
            message_count=total,
            topics=topics,
            relative_file_paths=[f.path for f in files],
            files=files,
        )

    def close(self) -> BagInfo:
        """Finish the MCAP file (summary, statistics, chunk index) and write ``metadata.yaml``.

        Safe to call twice; the second call only returns the metadata.

        Raises:
            BagWriteError: The file or the metadata cannot be written, or an earlier write
                failed: then the files are left as written, without metadata.yaml, for
                :func:`rz_bag.repair.repair_bag`.
        """
        if self._final is not None:
            return self._final
        info = self.info()
        self._final = info
        if self._failed is not None:
            self._file.close()
            raise BagWriteError(f"{self._failed}; bag {self.directory} is not finalized: "
                                f"`rz bag repair {self.directory}` rewrites what was written")
        self._sequences = {}  # write() now fails with "closed"
        self._finish_file(info)
        self._write_metadata_yaml(info)
        return info

    def _counts(self) -> dict[int, int]:
        if self._final is not None:
            return {ch: t.message_count for ch, t in zip(self._topics, self._final.topics, strict=True)}
        if self._failed is not None:
            return dict(self._counts_at_failure)
        return dict(self._sequences)

    def _write_rosbag2_record(self, info: BagInfo | None = None) -> None:
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(info or self.info())})

    def _write_scenario_file(self) -> None:
        if self._scenario is None:
            return
        final = self.directory / SCENARIO_FILENAME
        temporary = final.with_name(SCENARIO_FILENAME + ".tmp")
        try:
            with temporary.open("wb") as out:
                out.write(self._scenario)
                out.flush()
                os.fsync(out.fileno())
            temporary.replace(final)
        except OSError as err:
            raise BagWriteError(f"cannot write the scenario {final}: {err.strerror or err}") from err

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
        if self._failed is not None:
            raise self._failed
        if self._final is not None:
            raise BagWriteError(f"bag {self.file_path} is closed")


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
