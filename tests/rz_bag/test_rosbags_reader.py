"""The general path: bags written by rosbags (sqlite3, MCAP) and other MCAP writers, read through rosbags.

The oracle is the fast path on the original sample bag: the same topics, counts, QoS and
message bytes must come out of the rewritten bag, through a different reader.
"""

from __future__ import annotations

import random
import shutil
from pathlib import Path

import pytest
import yaml
from bag_consumer import consume
from converted_bags import SAMPLES, convert, converted_sample
from mcap.reader import make_reader
from mcap.writer import Writer

from rz_bag.errors import BagReadError
from rz_bag.metadata import QosProfile, qos_yaml_string
from rz_bag.reader import open_bag
from rz_bag.schemas import message_definition

pytestmark = pytest.mark.offline

STORAGES = ("sqlite3", "mcap")


@pytest.fixture(scope="module")
def converted(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], Path]:
    root = tmp_path_factory.mktemp("converted")
    return {(name, storage): converted_sample(name, root, storage) for name in ("passive", "active")
            for storage in STORAGES}


def per_topic(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {}
    last = -1
    for message in open_bag(bag).messages():
        assert message.log_time_ns >= last  # log-time order across topics
        last = message.log_time_ns
        out.setdefault(message.topic, []).append((message.log_time_ns, message.data))
    return out


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("name", ["passive", "active"])
def test_rewritten_sample_reads_as_the_original(converted: dict[tuple[str, str], Path], name: str,
                                               storage: str) -> None:
    bag = converted[name, storage]
    original, rewritten = open_bag(SAMPLES / name), open_bag(bag)
    assert rewritten.general == frozenset(rewritten.files) and not original.general  # rosbags, fast path
    assert rewritten.info.storage_identifier == storage
    want = {t.name: t for t in original.info.topics}
    got = {t.name: t for t in rewritten.info.topics}
    assert set(got) == set(want) and len(want) == 9  # the graph's topics, normal_reaction_sigma among them
    for topic, info in want.items():
        assert (got[topic].type, got[topic].message_count) == (info.type, info.message_count)
        assert [(q.reliability, q.durability) for q in got[topic].offered_qos_profiles] == \
            [(q.reliability, q.durability) for q in info.offered_qos_profiles]
    assert rewritten.info.starting_time_ns == original.info.starting_time_ns
    assert rewritten.info.duration_ns == original.info.duration_ns
    assert per_topic(bag) == per_topic(SAMPLES / name)


def test_a_db3_file_and_a_directory_without_metadata_read_alike(converted: dict[tuple[str, str], Path],
                                                                tmp_path: Path) -> None:
    bag = converted["passive", "sqlite3"]
    db3 = next(bag.glob("*.db3"))
    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(db3, bare / db3.name)
    counts = open_bag(bag).topic_counts()
    assert open_bag(db3).topic_counts() == counts == open_bag(bare).topic_counts()
    assert open_bag(bare).info.message_count == sum(counts.values()) > 30000


def test_older_metadata_versions_give_the_file_list(converted: dict[tuple[str, str], Path], tmp_path: Path) -> None:
    """A Humble-era (v5) metadata.yaml, its files listed with the bag's name in front as up to v3."""
    bag = tmp_path / "humble"
    shutil.copytree(converted["active", "sqlite3"], bag)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    db3 = next(bag.glob("*.db3")).name
    info.update(version=5, relative_file_paths=[f"humble/{db3}"])
    for entry in info["topics_with_message_count"]:
        entry["topic_metadata"]["offered_qos_profiles"] = ""
        entry["topic_metadata"].pop("type_description_hash")
    for key in ("files", "custom_data", "ros_distro"):
        info.pop(key)
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))
    contents = open_bag(bag)
    assert contents.files == (bag / db3,) and contents.general == {bag / db3}
    assert contents.topic_counts() == open_bag(SAMPLES / "active").topic_counts()


def test_a_bag_compressed_per_file_is_refused_with_a_hint(tmp_path: Path) -> None:
    bag = convert(SAMPLES / "passive", tmp_path / "z", "--dst-storage", "sqlite3", "--compress", "zstd",
                  "--compress-mode", "file")
    with pytest.raises(BagReadError, match=r"compressed per 'file'.*rosbags-convert"):
        open_bag(bag)


def damage(data: bytes, kind: str) -> bytes:
    rng = random.Random(kind)
    out = bytearray(data)
    if kind == "truncated":
        return bytes(out[: len(out) // 2])
    if kind == "garbage_pages":
        at = len(out) // 3
        out[at : at + 65536] = rng.randbytes(65536)
    elif kind == "garbage_header":
        out[16:100] = rng.randbytes(84)
    elif kind == "zeroed_tail":
        out[len(out) // 2 :] = bytes(len(out) - len(out) // 2)
    elif kind == "no_magic":
        out[:16] = rng.randbytes(16)
    return bytes(out)


@pytest.mark.parametrize("kind", ["truncated", "garbage_pages", "garbage_header", "zeroed_tail", "no_magic"])
def test_a_damaged_sqlite3_file_is_a_clear_bag_error(converted: dict[tuple[str, str], Path], tmp_path: Path,
                                                     kind: str) -> None:
    bag = tmp_path / kind
    shutil.copytree(converted["passive", "sqlite3"], bag)
    db3 = next(bag.glob("*.db3"))
    db3.write_bytes(damage(db3.read_bytes(), kind))
    outcome = consume(bag)  # anything but "ok N" or "BagError <message>" raises here
    print(f"{kind}: {outcome[:200]}")
    assert outcome.startswith("BagError ") and str(db3) in outcome and len(outcome) < 2000


def test_a_damaged_chunk_of_another_writers_mcap_is_a_bag_error(tmp_path: Path) -> None:
    """rosbags' zstd fails on a garbled frame with its own exception; it arrives as a BagReadError.

    (rosbags writes no chunk CRC, so a garbled byte inside the frame would pass unseen by any reader.)
    """
    bag = convert(SAMPLES / "passive", tmp_path / "zstd", "--dst-storage", "mcap", "--compress", "zstd",
                  "--compress-mode", "storage")
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert {c.compression for c in chunks} == {"zstd"}
    # opcode and length, times, size, CRC, "zstd", data length: then the zstd frame's magic number
    at = chunks[1].chunk_start_offset + 9 + 24 + 4 + 4 + len("zstd") + 8
    data = bytearray(mcap.read_bytes())
    assert data[at : at + 4] == b"\x28\xb5\x2f\xfd"
    data[at : at + 4] = b"\x00\x00\x00\x00"
    mcap.write_bytes(bytes(data))
    contents = open_bag(bag)
    assert contents.general == {mcap}
    with pytest.raises(BagReadError, match=f"cannot read {mcap} with rosbags: ") as caught:
        list(contents.messages())
    print(caught.value)
    assert "ReaderError" not in str(caught.value)  # not one rosbags converts itself


def test_messages_outside_chunks_are_read_through_rosbags(tmp_path: Path) -> None:
    """Another writer's layout (no chunks at all): the fast path's chunk index would see nothing."""
    file = tmp_path / "flat.mcap"
    sent = [(1_000 + 10 * i, b"\x00\x01\x00\x00" + (4).to_bytes(4, "little") + f"m{i:02d}".encode() + b"\x00")
            for i in range(50)]
    with file.open("wb") as stream:
        writer = Writer(stream, use_chunking=False)
        writer.start(profile="ros2", library="another-writer 1.0")
        text, digest = message_definition("std_msgs/msg/String")
        schema = writer.register_schema("std_msgs/msg/String", "ros2msg", text.encode())
        channel = writer.register_channel("/chatter", "cdr", schema, {
            "offered_qos_profiles": qos_yaml_string([QosProfile(reliability="best_effort")]),
            "topic_type_hash": digest})
        for i, (stamp, data) in enumerate(sent):
            writer.add_message(channel, stamp, data, stamp, sequence=i)
        writer.finish()
    contents = open_bag(file)
    assert contents.general == {file}
    assert [(m.topic, m.log_time_ns, m.data) for m in contents.messages()] == [("/chatter", *m) for m in sent]
    (topic,) = contents.info.topics
    assert (topic.type, topic.message_count, topic.offered_qos_profiles[0].reliability) == \
        ("std_msgs/msg/String", 50, "best_effort")


def test_another_writers_cut_mcap_is_recovered_by_the_fast_scan(converted: dict[tuple[str, str], Path],
                                                                tmp_path: Path) -> None:
    """rosbags needs the footer; the sequential scan recovers the complete chunks, as for our own files."""
    bag = tmp_path / "cut"
    shutil.copytree(converted["passive", "mcap"], bag)
    (bag / "metadata.yaml").unlink()
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])
    contents = open_bag(bag)
    assert not contents.general and contents.truncations
    recovered = per_topic(bag)
    original = per_topic(SAMPLES / "passive")
    assert 10_000 < sum(map(len, recovered.values())) < sum(map(len, original.values()))
    for topic, messages in recovered.items():
        assert messages == original[topic][: len(messages)]  # a prefix of every topic, bytes intact
