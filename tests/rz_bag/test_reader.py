"""Reader: finished bags, bags without metadata.yaml, truncated files, and a killed writer."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from rz_bag.errors import BagReadError
from rz_bag.metadata import QosProfile, TopicInfo
from rz_bag.reader import RawMessage, decode, open_bag, topic_counts
from rz_bag.repair import repair_bag
from rz_bag.writer import BagWriter

pytestmark = pytest.mark.offline

HERE = Path(__file__).parent
TOPICS = {"/a/x": "sensor_msgs/msg/JointState", "/a/y": "sensor_msgs/msg/JointState", "/s": "std_msgs/msg/String"}


def string_cdr(text: str) -> bytes:
    raw = text.encode() + b"\x00"
    return b"\x00\x01\x00\x00" + len(raw).to_bytes(4, "little") + raw


def write_bag(directory: Path, n: int, *, compression: str = "zstd", chunk_size: int = 4096) -> list[RawMessage]:
    """Write n rounds over TOPICS (strictly increasing times); return what was written, in order."""
    written = []
    with BagWriter(directory, chunk_size=chunk_size, compression=compression) as writer:
        offered = [QosProfile()]
        channels = {t: writer.add_topic(TopicInfo(t, ty, offered_qos_profiles=offered)) for t, ty in TOPICS.items()}
        for i in range(n):
            for k, topic in enumerate(TOPICS):
                if topic == "/s":
                    data = string_cdr(f"s{i}")
                else:
                    data = serialize_message(JointState(name=[topic], position=[float(i)]))
                stamp = 1_000_000 + 3 * i + k
                writer.write(channels[topic], stamp, data)
                written.append(RawMessage(topic, TOPICS[topic], stamp, data))
    return written


def test_finished_bag_reads_in_log_time_order_with_topic_filter(tmp_path: Path) -> None:
    written = write_bag(tmp_path / "b", 200)
    bag = open_bag(tmp_path / "b")
    assert bag.truncations == ()
    assert list(bag.messages()) == written
    assert list(bag.messages(["/a/y"])) == [m for m in written if m.topic == "/a/y"]
    assert topic_counts(tmp_path / "b") == {"/a/x": 200, "/a/y": 200, "/s": 200}


def test_without_metadata_yaml_the_summary_gives_the_metadata(tmp_path: Path) -> None:
    written = write_bag(tmp_path / "b", 50)
    with_yaml = open_bag(tmp_path / "b").info
    (tmp_path / "b" / "metadata.yaml").unlink()
    bag = open_bag(tmp_path / "b")
    assert bag.truncations == ()
    assert bag.info == with_yaml  # topics, QoS, hashes, counts and times all come back
    assert list(bag.messages()) == written
    assert open_bag(tmp_path / "b" / "b_0.mcap").info == with_yaml


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_truncated_file_yields_every_complete_chunk_and_reports_the_cut(tmp_path: Path, compression: str) -> None:
    directory = tmp_path / "b"
    written = write_bag(directory, 600, compression=compression)
    file = directory / "b_0.mcap"
    with file.open("rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes  # type: ignore[union-attr]
    assert len(chunks) > 6
    cut_chunk = chunks[len(chunks) // 2]
    cut = cut_chunk.chunk_start_offset + cut_chunk.chunk_length // 2  # in the middle of the data section
    (directory / "metadata.yaml").unlink()  # a killed recorder never writes it
    os.truncate(file, cut)
    survivors = [m for m in written if m.log_time_ns < cut_chunk.message_start_time]
    assert 0 < len(survivors) < len(written)

    bag = open_bag(directory)
    [truncation] = bag.truncations
    assert truncation.file == file
    assert truncation.offset == cut_chunk.chunk_start_offset  # just after the last complete chunk's index
    assert truncation.messages_recovered == len(survivors)
    assert truncation.bytes_unread == cut - cut_chunk.chunk_start_offset
    assert "ends inside a record" in truncation.reason
    assert list(bag.messages()) == survivors
    assert list(bag.messages(["/s"])) == [m for m in survivors if m.topic == "/s"]
    assert bag.info.message_count == len(survivors)
    assert bag.topic_counts() == {t: sum(m.topic == t for m in survivors) for t in TOPICS}
    assert bag.info.starting_time_ns == survivors[0].log_time_ns
    assert bag.info.duration_ns == survivors[-1].log_time_ns - survivors[0].log_time_ns
    assert [t.offered_qos_profiles for t in bag.info.topics] == [[QosProfile()]] * 3
    last = decode(survivors[-1].type, survivors[-1].data)
    assert survivors[-1].topic != "/s" or last.data == f"s{(len(survivors) - 1) // 3}"


def test_truncation_is_reported_even_with_metadata_yaml(tmp_path: Path) -> None:
    written = write_bag(tmp_path / "b", 100)
    file = tmp_path / "b" / "b_0.mcap"
    os.truncate(file, file.stat().st_size - 3)  # inside the closing magic
    bag = open_bag(tmp_path / "b")
    assert bag.info.message_count == len(written)  # from metadata.yaml
    assert [t.reason for t in bag.truncations] == ["the file ends inside the closing magic"]
    assert list(bag.messages()) == written


def test_file_cut_before_any_chunk_recovers_nothing(tmp_path: Path) -> None:
    write_bag(tmp_path / "b", 10)
    (tmp_path / "b" / "metadata.yaml").unlink()
    os.truncate(tmp_path / "b" / "b_0.mcap", 5)
    bag = open_bag(tmp_path / "b")
    assert bag.truncations[0].offset == 0 and bag.truncations[0].messages_recovered == 0
    assert list(bag.messages()) == []


def test_not_a_bag_raises(tmp_path: Path) -> None:
    with pytest.raises(BagReadError, match=r"neither metadata\.yaml nor any \.mcap"):
        open_bag(tmp_path)
    (tmp_path / "x.mcap").write_bytes(b"NOTMCAP!" + bytes(100))
    with pytest.raises(BagReadError, match="not an MCAP file"):
        open_bag(tmp_path)
    with pytest.raises(BagReadError, match="does not exist"):
        open_bag(tmp_path / "nope")


def test_missing_listed_file_raises(tmp_path: Path) -> None:
    write_bag(tmp_path / "b", 3)
    (tmp_path / "b" / "b_0.mcap").unlink()
    with pytest.raises(BagReadError, match="do not exist"):
        open_bag(tmp_path / "b")


def test_decode_accepts_rclpy_serialize_message_padding() -> None:
    data = serialize_message(JointState(name=["a", "b"], position=[1.5, -2.0]))
    msg = decode("sensor_msgs/msg/JointState", data)
    assert list(msg.name) == ["a", "b"] and list(msg.position) == [1.5, -2.0]  # type: ignore[attr-defined]
    with pytest.raises(BagReadError, match="cannot decode"):
        decode("sensor_msgs/msg/JointState", data[:20])
    with pytest.raises(BagReadError, match="encapsulation"):
        decode("std_msgs/msg/String", b"\x07\x07\x00\x00")


def test_killed_writer_loses_at_most_the_chunk_in_progress(tmp_path: Path) -> None:
    directory, count, chunk_size = tmp_path / "killed", 5000, 4096
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "killed_writer.py"), str(directory), str(count), str(chunk_size)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == f"written {count}"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    bag = open_bag(directory)
    [truncation] = bag.truncations
    record = 9 + 22 + len(string_cdr("message 000000"))  # MCAP message record: opcode+length, fields, data
    lost = count - truncation.messages_recovered
    assert 0 <= lost <= chunk_size // record + 1
    texts = [decode(m.type, m.data).data for m in bag.messages()]  # type: ignore[attr-defined]
    assert texts == [f"message {i:06d}" for i in range(truncation.messages_recovered)]


def flip_in_chunk(bag: Path, which: int) -> tuple[int, set[tuple[str, int]]]:
    """Flip one byte in the middle of the ``which``-th (uncompressed) chunk; return its offset and its messages.

    The mcap library, not ours, says where the chunk is and which (topic, log time) it holds.
    """
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:
        reader = make_reader(stream)
        index = sorted(reader.get_summary().chunk_indexes, key=lambda i: i.chunk_start_offset)[which]
        data = bytearray(mcap.read_bytes())
        chunk = bytes(data[index.chunk_start_offset : index.chunk_start_offset + index.chunk_length])
        members = {(ch.topic, m.log_time) for _, ch, m in reader.iter_messages()
                   if index.message_start_time <= m.log_time <= index.message_end_time and chunk.find(m.data) >= 0}
    data[index.chunk_start_offset + index.chunk_length // 2] ^= 0x01
    mcap.write_bytes(bytes(data))
    return index.chunk_start_offset, members


def test_repair_leaves_out_a_chunk_failing_its_crc(tmp_path: Path) -> None:
    written = write_bag(tmp_path / "b", 400, compression="none")
    offset, lost = flip_in_chunk(tmp_path / "b", 2)
    with pytest.raises(BagReadError, match=f"damaged chunk at byte {offset}"):
        list(open_bag(tmp_path / "b").messages())
    report = repair_bag(tmp_path / "b", tmp_path / "fixed")
    assert [d.offset for d in report.damaged_chunks] == [offset] and len(lost) > 20
    kept = [m for m in written if (m.topic, m.log_time_ns) not in lost]
    assert list(open_bag(tmp_path / "fixed").messages()) == kept and report.messages == len(kept)


@pytest.mark.parametrize("mutation", ["another channel's message", "outside the chunk", "a schema record"])
def test_a_message_index_that_does_not_check_out_falls_back_to_the_records(tmp_path: Path, mutation: str) -> None:
    """Messages are found through each chunk's MessageIndex; an entry that points anywhere but at a message of its own
    channel inside the chunk makes the reader parse the chunk's records instead: the same messages either way."""
    written = write_bag(tmp_path / "b", 200)
    file = next((tmp_path / "b").glob("*.mcap"))
    with file.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    index = sorted(summary.chunk_indexes, key=lambda i: i.message_start_time)[1]
    ids = {ch.topic: cid for cid, ch in summary.channels.items()}
    data = bytearray(file.read_bytes())

    def pairs(cid: int) -> int:  # the first (log time, offset) pair of a channel's MessageIndex in the chunk
        return index.message_index_offsets[cid] + 15

    first_y = int.from_bytes(data[pairs(ids["/a/y"]) + 8:pairs(ids["/a/y"]) + 16], "little")
    target = {"another channel's message": first_y, "outside the chunk": 10**9, "a schema record": 0}[mutation]
    at = pairs(ids["/a/x"]) + 8
    data[at:at + 8] = target.to_bytes(8, "little")
    file.write_bytes(bytes(data))
    bag = open_bag(tmp_path / "b")
    assert list(bag.messages()) == written
    assert list(bag.messages(["/a/x"])) == [m for m in written if m.topic == "/a/x"]


def test_summaries_are_read_once_per_file_inside_the_context_and_again_once_the_file_changes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from rz_bag import storage
    from rz_bag.storage import BoundedFile, checked_summary, summaries_read_once

    bag = tmp_path / "bag"
    write_bag(bag, 20)
    file = next(bag.glob("*.mcap"))
    reads = []
    real = storage.make_reader  # the summary is read through mcap's reader, once per read

    def counted(stream: object, *args: object, **kwargs: object) -> object:
        reads.append(stream)
        return real(stream, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(storage, "make_reader", counted)
    with BoundedFile(file) as a:
        checked_summary(a)
    with BoundedFile(file) as a:
        checked_summary(a)
    assert len(reads) == 2  # outside the context: every call reads
    with summaries_read_once():
        for _ in range(3):
            with BoundedFile(file) as a:
                first = checked_summary(a)
        assert len(reads) == 3 and first is not None
        with summaries_read_once(), BoundedFile(file) as a:  # nested: the same record
            assert checked_summary(a) is first
        n = len(open_bag(bag).info.topics)
        assert len(reads) == 3 and n == len(TOPICS)  # the reader's own read is the kept one
        data = file.read_bytes()
        file.write_bytes(data[:-40])  # cut short: the footer is gone, the identity differs
        for _ in range(2):
            with BoundedFile(file) as a, pytest.raises(storage.DAMAGE):
                checked_summary(a)
        assert len(reads) == 5  # read again, and a malformed summary is not kept
