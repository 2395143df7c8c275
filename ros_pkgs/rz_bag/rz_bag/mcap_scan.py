"""One MCAP storage file read on its own: its types of message and cut, its probe, its sequential scan, its metadata.

:mod:`rz_bag.reader` chooses, per file, between the chunk index and this module's sequential scan,
which reads record by record and stops (never raises) at the first damaged record, so a
recording cut short gives back every complete chunk. Without ``metadata.yaml``, the metadata
comes from here too: the summary's records, or what the scan counted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Chunk, Footer, Message, Schema, Statistics
from mcap.stream_reader import StreamReader

from rz_bag.errors import BagError, BagReadError
from rz_bag.metadata import BagInfo, FileInfo, TopicInfo, qos_from_yaml_string
from rz_bag.rosbags_reader import file_info, is_sqlite
from rz_bag.storage import DAMAGE, MAGIC, WRITER_LIBRARY, BoundedFile, checked_summary, chunk_records, read_header

if TYPE_CHECKING:
    from mcap.summary import Summary

__all__ = ["Part", "Probe", "RawMessage", "Scan", "Truncation", "info_from_records", "inspect", "merge_infos", "probe",
           "scan"]


class RawMessage(NamedTuple):
    """One serialized message as stored (CDR with its encapsulation header)."""

    topic: str
    type: str
    log_time_ns: int
    data: bytes


class Truncation(NamedTuple):
    """A storage file that ends before its footer (or is damaged), and what was recovered.

    Attributes:
        file: The MCAP file.
        offset: Byte offset where reading stopped: the end of the last complete record.
        messages_recovered: Messages read from the complete chunks before ``offset``.
        bytes_unread: File bytes from ``offset`` to the end (a partial chunk, at most).
        reason: What was found at ``offset``.
    """

    file: Path
    offset: int
    messages_recovered: int
    bytes_unread: int
    reason: str


class Probe(NamedTuple):
    """What the end of one MCAP file says: finished or not, its summary, the library that wrote it."""

    finished: bool  # the file ends with a valid footer and magic
    summary: Summary | None  # its summary, if usable
    library: str | None  # the first word of the header's library; None without a readable header


def probe(file: Path) -> Probe:
    """Read the header and, if the file ends with its magic, the checked summary."""
    with BoundedFile(file) as stream:
        header = read_header(stream)
        library = header.library.split(" ", 1)[0] if header is not None else None
        if stream.size < 2 * len(MAGIC):
            return Probe(False, None, library)
        stream.seek(stream.size - len(MAGIC))
        if stream.read(len(MAGIC)) != MAGIC:
            return Probe(False, None, library)
        try:
            return Probe(True, checked_summary(stream), library)
        except DAMAGE:
            return Probe(False, None, library)


# --------------------------------------------------------------------------- sequential scan


@dataclass
class Scan:
    """What a sequential read of one file found."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[RawMessage] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    first_ns: int = -1
    last_ns: int = -1
    truncation: Truncation | None = None


def scan(file: Path, topics: frozenset[str] | None, *, keep: bool = True) -> Scan:
    """Read ``file`` record by record, stopping (not raising) at the first damaged record.

    Messages of a chunk are taken only once the whole chunk is read, decompressed and its
    CRC checked. Kept messages are sorted by log time (stable: file order breaks ties).
    """
    scan = Scan()
    offset, footer, error = 0, False, None
    with BoundedFile(file) as stream:
        head = stream.read(len(MAGIC))
        if len(head) == len(MAGIC) and head != MAGIC:
            raise BagReadError(f"{file} is not an MCAP file (magic {head!r}) nor a sqlite3 database")
        stream.seek(0)
        try:
            # mcap annotates concrete IO classes but only calls read, seek and tell, which
            # BoundedFile has (it is deliberately no io.RawIOBase; see rz_bag.storage).
            for record in StreamReader(stream, emit_chunks=True).records:  # type: ignore[arg-type]
                for inner in chunk_records(record) if isinstance(record, Chunk) else [record]:
                    _take(scan, inner, topics, keep=keep)
                offset = stream.tell()
                footer = footer or isinstance(record, Footer)
            offset = stream.tell()  # after the closing magic
        except DAMAGE as err:
            error = err
        size = stream.size
        at_end = stream.tell() >= size
    if error is not None or offset != size:
        reason = _reason(error, footer=footer, at_end=at_end, clean_cut=offset == size)
        scan.truncation = Truncation(file, offset, sum(scan.counts.values()), size - offset, reason)
    scan.messages.sort(key=lambda m: m.log_time_ns)
    return scan


def _reason(error: BaseException | None, *, footer: bool, at_end: bool, clean_cut: bool) -> str:
    if error is None:
        return "data after the closing magic"
    if isinstance(error, EndOfFile) or at_end:
        if footer:
            return "the file ends inside the closing magic"
        return "the file ends after a complete record (no footer)" if clean_cut else "the file ends inside a record"
    return f"damaged record: {type(error).__name__}: {str(error)[:200]}"


def _take(scan: Scan, record: object, topics: frozenset[str] | None, *, keep: bool) -> None:
    if isinstance(record, Schema):
        scan.schemas[record.id] = record
    elif isinstance(record, Channel):
        scan.channels[record.id] = record
    elif isinstance(record, Message):
        channel = scan.channels.get(record.channel_id)
        if channel is None:
            raise McapError(f"message on unknown channel {record.channel_id}")
        scan.counts[channel.id] = scan.counts.get(channel.id, 0) + 1
        scan.last_ns = max(scan.last_ns, record.log_time)
        if record.log_time < scan.first_ns or scan.first_ns < 0:
            scan.first_ns = record.log_time
        if keep and (topics is None or channel.topic in topics):
            schema = scan.schemas.get(channel.schema_id)
            scan.messages.append(RawMessage(channel.topic, schema.name if schema else "", record.log_time, record.data))


# --------------------------------------------------------------------------- metadata without yaml


class Part(NamedTuple):
    """One storage file: its metadata, how it ended, and which path reads it."""

    info: BagInfo
    truncation: Truncation | None
    indexed: bool
    general: bool = False  # read with rosbags


def inspect(file: Path) -> Part:
    """How to read one storage file (the module doc's two paths), and its metadata."""
    try:
        if is_sqlite(file):
            return Part(file_info(file), None, indexed=False, general=True)
        finished, summary, library = probe(file)
        if library is not None and library != WRITER_LIBRARY and finished and summary is not None:
            return Part(file_info(file), None, indexed=False, general=True)
        if finished and summary is not None and summary.statistics is not None:
            return Part(info_from_records(file, summary.schemas, summary.channels, summary.statistics), None, True)
        found = scan(file, None, keep=False)
    except OSError as err:
        raise BagReadError(f"cannot read bag file {file}: {err.strerror or err}") from err
    stats = Statistics(
        attachment_count=0,
        channel_count=len(found.channels),
        channel_message_counts=dict(found.counts),
        chunk_count=0,
        message_count=sum(found.counts.values()),
        message_end_time=max(found.last_ns, 0),
        message_start_time=max(found.first_ns, 0),
        metadata_count=0,
        schema_count=len(found.schemas),
    )
    return Part(info_from_records(file, found.schemas, found.channels, stats), found.truncation, False)


def info_from_records(
    file: Path, schemas: dict[int, Schema], channels: dict[int, Channel], stats: Statistics
) -> BagInfo:
    """The metadata of one MCAP file from its schemas, channels and statistics (no metadata.yaml)."""
    topics = []
    for channel in channels.values():
        schema = schemas.get(channel.schema_id)
        try:
            profiles = qos_from_yaml_string(channel.metadata.get("offered_qos_profiles", ""))
        except BagError:
            profiles = []
        topics.append(
            TopicInfo(
                name=channel.topic,
                type=schema.name if schema else "",
                serialization_format=channel.message_encoding,
                offered_qos_profiles=profiles,
                type_description_hash=channel.metadata.get("topic_type_hash", ""),
                message_count=stats.channel_message_counts.get(channel.id, 0),
            )
        )
    start = stats.message_start_time if stats.message_count else 0
    duration = stats.message_end_time - start if stats.message_count else 0
    name = file.name
    return BagInfo(
        duration_ns=duration,
        starting_time_ns=start,
        message_count=stats.message_count,
        topics=topics,
        relative_file_paths=[name],
        files=[FileInfo(name, start, duration, stats.message_count)],
    )


def merge_infos(parts: list[Part]) -> BagInfo:
    """One BagInfo for several files: topics merged by name, counts and times combined."""
    if len(parts) == 1:
        return parts[0].info
    topics: dict[str, TopicInfo] = {}
    for part in parts:
        for topic in part.info.topics:
            seen = topics.get(topic.name)
            count = topic.message_count + (seen.message_count if seen else 0)
            topics[topic.name] = TopicInfo(
                topic.name,
                topic.type,
                topic.serialization_format,
                topic.offered_qos_profiles,
                topic.type_description_hash,
                count,
            )
    files = [f for part in parts for f in part.info.files]
    counted = [f for f in files if f.message_count]
    start = min((f.starting_time_ns for f in counted), default=0)
    end = max((f.starting_time_ns + f.duration_ns for f in counted), default=0)
    return BagInfo(
        duration_ns=end - start,
        starting_time_ns=start,
        message_count=sum(f.message_count for f in files),
        topics=list(topics.values()),
        relative_file_paths=[f.path for f in files],
        files=files,
        storage_identifier=parts[0].info.storage_identifier,
    )
