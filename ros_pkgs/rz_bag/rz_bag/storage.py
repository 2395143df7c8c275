"""Byte-level access to MCAP storage files that may be damaged or hostile.

Everything that touches the bytes of a ``.mcap`` file for reading goes through here, with
two guarantees whatever the file holds:

* **Bounded memory.** A declared length is never trusted: :class:`BoundedFile` never asks
  the OS for more bytes than remain in the file, so a record claiming 2**60 bytes reads what
  is there and then fails as a short record. A chunk is decompressed only if its declared
  uncompressed size is at most :data:`MAX_CHUNK_BYTES` and the compressed frame does not
  claim more than that, so no allocation exceeds the file size or that cap.
* **Clear failure.** Whatever the parsers raise on malformed bytes is one of
  :data:`DAMAGE`; callers turn it into a truncation report or a
  :class:`~rz_bag.errors.BagReadError`.

:func:`checked_summary` returns a finished file's summary only once its chunk index points
inside the file (inside :func:`summaries_read_once`, it reads each file's summary once: an analysis
opens one bag many times); :func:`verified` decompresses one chunk and checks its CRC, :func:`chunk_records`
also splits it into records. :func:`read_header` says which library wrote a file: the reader
takes the fast path only for :data:`WRITER_LIBRARY`'s own files (see :mod:`rz_bag.reader`).
:func:`top_level_records` finds the attachments and metadata records of a file, finished or cut short.
"""

from __future__ import annotations

import contextlib
import io
import os
import struct
import zlib
from collections.abc import Iterator
from contextvars import ContextVar
from typing import IO, TYPE_CHECKING, Self, cast

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Attachment, Channel, Chunk, ChunkIndex, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, breakup_chunk

if TYPE_CHECKING:
    from pathlib import Path

    from mcap.records import McapRecord
    from mcap.summary import Summary

__all__ = ["DAMAGE", "MAGIC", "MAX_CHUNK_BYTES", "WRITER_LIBRARY", "BoundedFile", "checked_summary", "chunk_records",
           "decompressed", "read_chunk", "read_header", "summaries_read_once", "top_level_records", "verified"]

MAGIC = b"\x89MCAP0\r\n"
#: Largest uncompressed chunk accepted (the recorder writes at most 64 MiB plus one message).
MAX_CHUNK_BYTES = 256 * 1024 * 1024
#: First word of the MCAP header's ``library`` in files written by :class:`rz_bag.writer.BagWriter`.
WRITER_LIBRARY = "rz_bag"
#: Largest header record read (profile and library strings; ours is under 40 bytes).
MAX_HEADER_BYTES = 4096
_HEADER_OPCODE = 0x01
_CHUNK_OPCODE = 0x06
# What malformed bytes make the mcap parsers, the decompressors and struct raise
# (CRCValidationError and UnicodeDecodeError are ValueErrors; lz4 raises RuntimeError).
DAMAGE = (McapError, zstandard.ZstdError, struct.error, ValueError, RuntimeError, EOFError, KeyError, IndexError,
          OverflowError)
_ZSTD = zstandard.ZstdDecompressor()


class BoundedFile:
    """A read-only, seekable view of a file whose reads stop at the end of the file.

    ``read(n)`` asks the OS for at most the bytes left, so no length read from the file
    can make it allocate more than the file's size. (Not an ``io.RawIOBase``: mcap would
    wrap that in a ``BufferedReader``, whose ``read(n)`` allocates ``n`` bytes up front.)
    """

    def __init__(self, path: Path) -> None:
        self._raw = io.FileIO(path, "rb")
        st = os.fstat(self._raw.fileno())
        self.size = st.st_size
        #: The file's identity as opened: device, inode, size, and modification and change times.
        self.identity = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        return self._raw.seek(offset, whence)

    def tell(self) -> int:
        return self._raw.tell()

    def read(self, size: int | None = -1) -> bytes:
        left = max(self.size - self._raw.tell(), 0)
        wanted = left if size is None or size < 0 else min(size, left)
        return self._raw.read(wanted) or b""

    def close(self) -> None:
        self._raw.close()


_SUMMARIES: ContextVar[dict[tuple[int, ...], Summary | None] | None] = ContextVar("summaries", default=None)


@contextlib.contextmanager
def summaries_read_once() -> Iterator[None]:
    """Within this context, :func:`checked_summary` reads each file's summary once (by the file's
    identity: a file written to since is read again). A malformed summary is not kept: it raises each time.
    A context inside another keeps the outer one's summaries."""
    token = _SUMMARIES.set(_SUMMARIES.get() if _SUMMARIES.get() is not None else {})
    try:
        yield
    finally:
        _SUMMARIES.reset(token)


def checked_summary(stream: BoundedFile) -> Summary | None:
    """The summary of a finished file, or None if it has none or it points outside the file.

    Raises:
        One of :data:`DAMAGE` if the footer or summary records are malformed.
    """
    kept = _SUMMARIES.get()
    if kept is None:
        return _checked_summary(stream)
    if stream.identity not in kept:
        kept[stream.identity] = _checked_summary(stream)
    return kept[stream.identity]


def _checked_summary(stream: BoundedFile) -> Summary | None:
    stream.seek(0)
    summary = make_reader(cast("IO[bytes]", stream)).get_summary()  # it only reads, seeks and tells
    if summary is None:
        return None
    for index in summary.chunk_indexes:
        end = index.chunk_start_offset + index.chunk_length
        if end > stream.size or index.uncompressed_size > MAX_CHUNK_BYTES:
            return None
        if any(not index.chunk_start_offset < at < stream.size for at in index.message_index_offsets.values()):
            return None
    if any(ch.schema_id not in summary.schemas for ch in summary.channels.values() if ch.schema_id):
        return None
    return summary


def read_header(stream: BoundedFile) -> Header | None:
    """The file's Header record (profile, library), or None if the file does not start with a readable one."""
    stream.seek(0)
    if stream.read(len(MAGIC)) != MAGIC:
        return None
    head = stream.read(9)
    if len(head) != 9 or head[0] != _HEADER_OPCODE:
        return None
    (length,) = struct.unpack_from("<Q", head, 1)
    if length > MAX_HEADER_BYTES:
        return None
    body = stream.read(length)
    if len(body) != length:
        return None
    try:
        header: Header = Header.read(ReadDataStream(io.BytesIO(body)))
        return header
    except DAMAGE:
        return None


def read_chunk(stream: BoundedFile, index: ChunkIndex) -> Chunk:
    """The chunk record an index entry points to.

    Raises:
        McapError: No chunk record at that offset; or another of :data:`DAMAGE`.
    """
    stream.seek(index.chunk_start_offset)
    data = ReadDataStream(cast("IO[bytes]", stream))  # it only reads
    opcode = data.read1()
    if opcode != _CHUNK_OPCODE:
        raise McapError(f"no chunk record at offset {index.chunk_start_offset} (opcode {opcode:#04x})")
    data.read8()
    chunk: Chunk = Chunk.read(data)
    return chunk


def decompressed(chunk: Chunk) -> bytes:
    """A chunk's records, decompressed within :data:`MAX_CHUNK_BYTES`.

    Raises:
        McapError: The declared sizes are out of bounds or the compression is unknown.
        ValueError: The data does not decompress.
    """
    size = chunk.uncompressed_size
    if size > MAX_CHUNK_BYTES:
        raise McapError(f"chunk declares {size} uncompressed bytes; at most {MAX_CHUNK_BYTES} are accepted")
    if chunk.compression == "":
        if len(chunk.data) != size:
            raise McapError(f"uncompressed chunk holds {len(chunk.data)} bytes but declares {size}")
        return chunk.data
    if chunk.compression == "zstd":
        claimed = zstandard.frame_content_size(chunk.data)
        if claimed > size:  # -1 when the frame does not say; then max_output_size bounds it
            raise McapError(f"zstd frame claims {claimed} bytes, the chunk declares {size}")
        raw = _ZSTD.decompress(chunk.data, max_output_size=size)
    elif chunk.compression == "lz4":
        import lz4.frame

        claimed = lz4.frame.get_frame_info(chunk.data).get("content_size", 0)
        if claimed > size:
            raise McapError(f"lz4 frame claims {claimed} bytes, the chunk declares {size}")
        raw = lz4.frame.decompress(chunk.data)
    else:
        raise McapError(f"unknown chunk compression {chunk.compression[:40]!r}")
    if len(raw) != size:
        raise McapError(f"chunk decompresses to {len(raw)} bytes but declares {size}")
    return raw


def verified(chunk: Chunk) -> bytes:
    """A chunk's records, decompressed (as :func:`decompressed`) and checked against its CRC.

    A chunk whose ``uncompressed_crc`` is 0 carries no CRC (the MCAP specification) and is
    returned unchecked.

    Raises:
        CRCValidationError: The records do not match the CRC (a ValueError, in :data:`DAMAGE`).
        McapError, ValueError: As :func:`decompressed`.
    """
    raw = decompressed(chunk)
    if chunk.uncompressed_crc:
        actual = zlib.crc32(raw)
        if actual != chunk.uncompressed_crc:
            raise CRCValidationError(expected=chunk.uncompressed_crc, actual=actual, record=chunk)
    return raw


def chunk_records(chunk: Chunk, *, validate_crc: bool = True) -> list[McapRecord]:
    """The Schema, Channel and Message records of one chunk, CRC checked.

    Raises:
        One of :data:`DAMAGE`.
    """
    plain = Chunk(compression="", data=decompressed(chunk), message_end_time=chunk.message_end_time,
                  message_start_time=chunk.message_start_time, uncompressed_crc=chunk.uncompressed_crc,
                  uncompressed_size=chunk.uncompressed_size)
    records = breakup_chunk(plain, validate_crc=validate_crc)
    return [r for r in records if isinstance(r, (Schema, Channel, Message))]


def top_level_records(stream: BoundedFile, max_bytes: int) -> list[Attachment | Metadata]:
    """The Attachment and Metadata records of a file, in file order.

    A finished file's summary indexes them, and only the indexed records are read. Without a
    usable summary (a file cut short) the record framing (opcode, length) is walked from the
    start, seeking past every other record, up to the end of the data section, the end of
    the file or the first frame that runs past it: what was written before a cut is found.
    Records longer than ``max_bytes`` are skipped, and so is an attachment whose CRC does not
    match its bytes.
    """
    stream.seek(0)
    if stream.read(len(MAGIC)) != MAGIC:
        return []
    try:
        summary = checked_summary(stream) if stream.size >= 2 * len(MAGIC) else None
    except DAMAGE:
        summary = None
    if summary is not None:
        offsets = sorted([i.offset for i in summary.attachment_indexes] + [i.offset for i in summary.metadata_indexes])
        records = (_frame(stream, at, max_bytes)[1] for at in offsets)
        return [r for r in records if r is not None]
    found: list[Attachment | Metadata] = []
    at: int | None = len(MAGIC)
    while at is not None:
        at, record = _frame(stream, at, max_bytes)
        if record is not None:
            found.append(record)
    return found


def _frame(stream: BoundedFile, at: int, max_bytes: int) -> tuple[int | None, Attachment | Metadata | None]:
    """The record framed at ``at``: (where the next one starts, or None at the end; the record if wanted)."""
    if at + 9 > stream.size:
        return None, None
    stream.seek(at)
    opcode, length = struct.unpack("<BQ", stream.read(9))
    end = at + 9 + length
    if opcode in (Opcode.FOOTER, Opcode.DATA_END) or end > stream.size:
        return None, None
    if opcode not in (Opcode.ATTACHMENT, Opcode.METADATA) or length > max_bytes:
        return end, None
    body = stream.read(length)
    try:
        if opcode == Opcode.METADATA:
            return end, Metadata.read(ReadDataStream(io.BytesIO(body)))
        attachment = Attachment.read(ReadDataStream(io.BytesIO(body)))
    except DAMAGE:
        return end, None
    crc = struct.unpack("<I", body[-4:])[0]
    return end, attachment if crc in (0, zlib.crc32(body[:-4])) else None  # 0: the writer computed none
