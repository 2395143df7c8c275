"""Read rosbag2 bags (MCAP and sqlite3), including recordings that were cut short.

:func:`open_bag` takes a bag directory (or one storage file). The metadata comes from
``metadata.yaml`` if present (version 9; for older versions only the file list is used),
else from the storage files: the MCAP summary (Statistics, Channel and Schema records, as
rosbag2's MCAP plugin does), a scan of the file, or rosbags.

Two paths, chosen per storage file:

* **The fast path** (this module, :mod:`rz_bag.storage`, :mod:`rz_bag.columns`) reads what it
  can prove it handles: MCAP files whose header names :data:`~rz_bag.storage.WRITER_LIBRARY`
  (written by :class:`~rz_bag.writer.BagWriter`: profile ``ros2``, every message in a chunk
  with a message index, zstd or no compression, CDR), and any MCAP file without a usable
  footer and summary (only its sequential scan can recover a cut recording; it reads every
  record in file order, whatever the layout). A file whose header cannot be read at all is
  damaged, and stays here too, so that the damage is reported with bounded reads.
* **The general path** (:mod:`rz_bag.rosbags_reader`) reads everything else with rosbags:
  sqlite3 files and finished MCAP files from other writers (rosbag2, rosbags, Foxglove).

A finished file is read through its chunk index, in log-time order. A file without a valid
footer, as left by a killed recorder, is read sequentially instead: every message of every
complete chunk is recovered, and the bag carries a :class:`Truncation` per damaged file
(where reading stopped, what was recovered) instead of raising. A bag split into several
files (``<name>_0.mcap``, ``<name>_1.mcap``, ...) is read as one, in file order.

A bag is untrusted data: storage files are opened only inside the bag directory (no
absolute or ``..`` paths, no symbolic link leading out), and every byte-level read goes
through :mod:`rz_bag.storage`, which bounds memory by the file size. Malformed content
ends in a :class:`~rz_bag.errors.BagReadError` naming the file and what was wrong, or in a
:class:`Truncation` where complete chunks could still be recovered.
"""

from __future__ import annotations

import heapq
import itertools
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from mcap.records import ChunkIndex, Message
from rosbags.serde import SerdeError

from rz_bag.errors import BagError, BagReadError
from rz_bag.mcap_scan import RawMessage, Truncation, inspect, merge_infos, scan
from rz_bag.metadata import METADATA_FILENAME, BagInfo, load_storage_layout
from rz_bag.rosbags_reader import file_messages
from rz_bag.schemas import ensure_type, typestore
from rz_bag.storage import (
    DAMAGE,
    BoundedFile,
    checked_summary,
    chunk_records,
    read_chunk,
    verified,
)

if TYPE_CHECKING:
    import os
    from collections.abc import Iterable, Iterator, Mapping


__all__ = ["STORAGES", "BagContents", "DamagedChunk", "RawMessage", "Truncation", "damaged_chunk", "decode", "open_bag",
           "topic_counts"]

#: Storage identifiers in ``metadata.yaml`` that can be read.
STORAGES = ("mcap", "sqlite3")
_ENCAPSULATION = 4  # CDR header: representation id (2 bytes), options (2 bytes)
_INDEX = re.compile(r"_(\d+)\.(mcap|db3)$")
_MESSAGE_INDEX = struct.Struct("<BQHI")  # MessageIndex: opcode 0x07, record length, channel id, length of its pairs
_MESSAGE = struct.Struct("<BQHIQ")  # Message: opcode 0x05, record length, channel id, sequence, log time
_MESSAGE_DATA = 31  # the data's offset in a Message record (the publish time after the log time)


class DamagedChunk(NamedTuple):
    """A chunk of a finished file that failed its CRC or did not decompress, and was skipped.

    Attributes:
        file: The MCAP file.
        offset: Byte offset of the chunk record.
        length: Length of the chunk record [bytes].
        message_start_ns: First log time the chunk index gives for it.
        message_end_ns: Last log time the chunk index gives for it.
        reason: What was wrong.
    """

    file: Path
    offset: int
    length: int
    message_start_ns: int
    message_end_ns: int
    reason: str


@dataclass(frozen=True)
class BagContents:
    """An opened bag: its metadata, storage files and any truncations found.

    Attributes:
        directory: The bag directory.
        info: Its metadata (from metadata.yaml, else from the files).
        files: Storage files, in order.
        truncations: One per file that ends early or is damaged.
        sequential: Files to read record by record (damaged, or without a usable index).
        general: Files read with rosbags (sqlite3, or another writer's MCAP; see the module doc).
    """

    directory: Path
    info: BagInfo
    files: tuple[Path, ...]
    truncations: tuple[Truncation, ...] = field(default=())
    sequential: frozenset[Path] = field(default=frozenset())
    general: frozenset[Path] = field(default=frozenset())

    def messages(self, topics: Iterable[str] | None = None, *,
                 damaged: list[DamagedChunk] | None = None) -> Iterator[RawMessage]:
        """Yield the messages in log-time order, optionally only those of ``topics``.

        Args:
            topics: Topics to read; None reads all.
            damaged: If given, a damaged chunk of a finished file is appended here and skipped
                (the fast path only: rosbags raises).

        Raises:
            BagReadError: A chunk of a finished file is damaged (its CRC, compression or
                records do not check out) and ``damaged`` is None; or rosbags cannot read a file.
        """
        wanted = None if topics is None else frozenset(topics)
        sequential = self.sequential | {t.file for t in self.truncations}
        streams = [(RawMessage(*m) for m in file_messages(f, wanted)) if f in self.general
                   else scan(f, wanted).messages if f in sequential else _indexed(f, wanted, damaged)
                   for f in self.files]
        if len(streams) == 1:
            yield from streams[0]
        else:
            yield from heapq.merge(*streams, key=lambda m: m.log_time_ns)

    def topic_counts(self) -> dict[str, int]:
        """Messages per topic (recovered ones, for a truncated file without metadata.yaml)."""
        return {t.name: t.message_count for t in self.info.topics}


def open_bag(path: str | os.PathLike[str]) -> BagContents:
    """Open a bag directory (or a single ``.mcap`` or ``.db3`` file).

    Raises:
        BagReadError: No metadata.yaml and no storage file, a listed file is missing, the
            storage is neither MCAP nor sqlite3 or is compressed per file or message, a file
            is neither, or rosbags cannot open a file of the general path.
    """
    path = Path(path)
    files: tuple[Path, ...]
    if path.is_file():
        directory, files, info = path.parent, (path,), None
    elif (path / METADATA_FILENAME).is_file():
        layout = load_storage_layout(path)
        if layout.storage_identifier not in STORAGES:
            raise BagReadError(f"bag {path} uses storage {layout.storage_identifier[:40]!r}; "
                               f"{' and '.join(repr(s) for s in STORAGES)} can be read")
        if layout.compression_mode.lower() not in ("", "none"):
            raise BagReadError(f"bag {path} is compressed per {layout.compression_mode[:40]!r}; decompress it "
                               f"first, e.g. `rosbags-convert --src {path} --dst NEW_BAG`")
        directory, info = path, layout.info
        files = tuple(_inside(path, p) for p in layout.relative_file_paths)
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise BagReadError(f"bag {path} lists storage files that do not exist: {', '.join(missing[:5])}")
    elif path.is_dir():
        found = sorted(path.glob("*.mcap"), key=_file_order) or sorted(path.glob("*.db3"), key=_file_order)
        directory, info, files = path, None, tuple(_inside(path, f.name) for f in found)
        if not files:
            raise BagReadError(f"bag directory {path} has neither {METADATA_FILENAME} nor any .mcap or .db3 file")
    else:
        raise BagReadError(f"bag {path} does not exist")
    parts = [inspect(f) for f in files]
    truncations = tuple(p.truncation for p in parts if p.truncation is not None)
    sequential = frozenset(f for f, p in zip(files, parts, strict=True) if not p.indexed and not p.general)
    general = frozenset(f for f, p in zip(files, parts, strict=True) if p.general)
    return BagContents(directory, info or merge_infos(parts), files, truncations, sequential, general)


def _file_order(file: Path) -> tuple[str, int, str]:
    """``b_2.mcap`` before ``b_10.mcap`` (``.db3`` alike): the split index as a number, as rosbag2 numbers them."""
    match = _INDEX.search(file.name)
    return (file.name[: match.start()], int(match.group(1)), "") if match else (file.name, -1, file.name)


def _inside(directory: Path, relative: str) -> Path:
    """``directory / relative``, refused if it resolves (through symbolic links) outside the directory."""
    file = directory / relative
    root = directory.resolve()
    if not file.resolve().is_relative_to(root):
        raise BagReadError(f"bag {directory}: storage file {relative[:200]!r} leads outside the bag directory")
    return file


def topic_counts(path: str | os.PathLike[str]) -> dict[str, int]:
    """Messages per topic of a bag (see :meth:`BagContents.topic_counts`)."""
    return open_bag(path).topic_counts()


def decode(type_name: str, data: bytes) -> object:
    """Deserialize CDR bytes (with the 4-byte encapsulation header) into a rosbags message.

    Bytes after the end of the message are ignored, as rclpy's ``deserialize_message`` does:
    rclpy's ``serialize_message`` (Fast DDS) can append up to 8 bytes past the message, so
    bags written through rosbag2_py with it carry them. Raw subscription bytes are exact.

    Raises:
        BagReadError: The type is unknown, or the bytes are not a valid message of it.
    """
    if len(data) < _ENCAPSULATION or bytes(data[:2]) not in (b"\x00\x00", b"\x00\x01"):
        raise BagReadError(f"cannot decode {type_name}: {bytes(data[:4])!r} is not a plain CDR encapsulation header")
    try:
        ensure_type(type_name)
        store = typestore()
        msgdef = store.get_msgdef(type_name)
        deserialize = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
        message, _ = deserialize(memoryview(data)[_ENCAPSULATION:], 0, msgdef.cls, store)
    except (BagError, SerdeError, struct.error, IndexError, UnicodeDecodeError, ValueError) as err:
        raise BagReadError(f"cannot decode {len(data)} bytes as {type_name}: {err}") from err
    return message


# --------------------------------------------------------------------------- finished files


def _indexed(file: Path, topics: frozenset[str] | None,
             damaged: list[DamagedChunk] | None = None) -> Iterator[RawMessage]:
    """A finished file's messages in log-time order, chunk by chunk through its chunk index.

    Chunks are visited by start time; a message is yielded once no later chunk can hold an
    earlier one, so overlapping chunks still come out in order (ties in file order). A
    damaged chunk raises, or with ``damaged`` is listed there and skipped.
    """
    with BoundedFile(file) as stream:
        try:
            summary = checked_summary(stream)
        except DAMAGE as err:
            raise BagReadError(f"cannot read the index of {file}: {type(err).__name__}: {err}") from err
        if summary is None:
            raise BagReadError(f"{file} has no usable chunk index")
        channels = {cid: ch for cid, ch in summary.channels.items() if topics is None or ch.topic in topics}
        types = {cid: summary.schemas[ch.schema_id].name if ch.schema_id else "" for cid, ch in channels.items()}
        pending: list[tuple[int, int, RawMessage]] = []
        order = itertools.count()
        for index in sorted(summary.chunk_indexes, key=lambda i: (i.message_start_time, i.chunk_start_offset)):
            if index.message_index_offsets and not set(index.message_index_offsets) & set(channels):
                continue
            while pending and pending[0][0] < index.message_start_time:
                yield heapq.heappop(pending)[2]
            try:
                chunk = read_chunk(stream, index)
                found = _by_index(stream, index, verified(chunk), channels)
                records = chunk_records(chunk) if found is None else []
            except DAMAGE as err:
                if damaged is None:
                    raise BagReadError(f"damaged chunk at byte {index.chunk_start_offset} of {file}: "
                                       f"{type(err).__name__}: {err}; `rz bag repair` keeps the intact chunks, "
                                       "`rz analyze` skips it") from err
                damaged.append(damaged_chunk(file, index, err))
                continue
            if found is None:
                found = [(r.channel_id, r.log_time, r.data) for r in records
                         if isinstance(r, Message) and r.channel_id in channels]
            for cid, log_time, data in found:
                heapq.heappush(pending, (log_time, next(order), RawMessage(channels[cid].topic, types[cid], log_time,
                                                                           data)))
        while pending:
            yield heapq.heappop(pending)[2]


def _by_index(stream: BoundedFile, index: ChunkIndex, records: bytes, channels: Mapping[int, object]
              ) -> list[tuple[int, int, bytes]] | None:
    """(channel id, log time, data) of the ``channels``' messages in one chunk's ``records``, in record order, found
    through the chunk's MessageIndex records instead of parsing every record (several times faster when other topics
    share the chunk); None when the chunk has no index for them or the index does not check out (the caller then
    parses the records, which says what is wrong)."""
    wanted = [(cid, offset) for cid, offset in index.message_index_offsets.items() if cid in channels]
    if not wanted:
        return None
    starts: list[tuple[int, int]] = []
    for cid, offset in wanted:
        stream.seek(offset)
        head = stream.read(_MESSAGE_INDEX.size)
        if len(head) != _MESSAGE_INDEX.size:
            return None
        opcode, _, channel, length = _MESSAGE_INDEX.unpack(head)
        # 16 bytes per message; no more messages than the chunk's bytes can hold (a bounded read)
        if opcode != 0x07 or channel != cid or length % 16 or length > 16 * (len(records) // _MESSAGE_DATA):
            return None
        pairs = stream.read(length)
        if len(pairs) != length:
            return None
        starts += [(at, cid) for _, at in struct.iter_unpack("<QQ", pairs)]
    starts.sort()
    found = []
    end = 0
    for at, indexed in starts:
        if at < end or at + _MESSAGE_DATA > len(records):
            return None  # overlapping or outside the chunk
        opcode, length, cid, _, log_time = _MESSAGE.unpack_from(records, at)
        end = at + 9 + length
        if opcode != 0x05 or cid != indexed or length < _MESSAGE_DATA - 9 or end > len(records):
            return None
        found.append((cid, log_time, records[at + _MESSAGE_DATA:end]))
    return found


def damaged_chunk(file: Path, index: ChunkIndex, err: BaseException) -> DamagedChunk:
    """The report of a chunk that failed to read, decompress or match its CRC."""
    return DamagedChunk(file, index.chunk_start_offset, index.chunk_length, index.message_start_time,
                        index.message_end_time, f"{type(err).__name__}: {str(err)[:200]}")
