"""BagWriter splitting (--max-bag-size, --max-bag-duration) and write failures, without ROS."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from rz_bag import writer as writer_module
from rz_bag.errors import BagWriteError
from rz_bag.metadata import TopicInfo, load_metadata
from rz_bag.reader import open_bag
from rz_bag.writer import MIN_BAG_SIZE, BagWriter

pytestmark = pytest.mark.offline

T0 = 1_718_000_000_000_000_000
TOPICS = ("/a", "/b")


def payload(i: int) -> bytes:
    text = f"message {i:06d} ".encode() * 4 + b"\x00"
    return b"\x00\x01\x00\x00" + len(text).to_bytes(4, "little") + text


def write(directory: Path, count: int, **options: int) -> None:
    with BagWriter(directory, chunk_size=4096, compression="none", **options) as bag:
        channels = [bag.add_topic(TopicInfo(t, "std_msgs/msg/String")) for t in TOPICS]
        for i in range(count):
            for channel in channels:
                bag.write(channel, T0 + i * 1_000_000, payload(i))


def per_file_sequences(directory: Path) -> list[dict[str, list[int]]]:
    out = []
    for name in load_metadata(directory).relative_file_paths:
        with (directory / name).open("rb") as f:
            seqs: dict[str, list[int]] = {}
            for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
                seqs.setdefault(channel.topic, []).append(message.sequence)
            out.append(seqs)
    return out


def test_size_split_names_files_like_rosbag2_and_loses_nothing(tmp_path: Path) -> None:
    directory = tmp_path / "drive"
    write(directory, 6000, max_bag_size=MIN_BAG_SIZE)
    info = load_metadata(directory)
    assert len(info.relative_file_paths) >= 3
    assert info.relative_file_paths == [f"drive_{i}.mcap" for i in range(len(info.relative_file_paths))]
    assert sorted(p.name for p in directory.glob("*.mcap")) == sorted(info.relative_file_paths)
    for file in info.files:
        with (directory / file.path).open("rb") as f:
            summary = make_reader(f).get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == file.message_count  # metadata per file = the MCAP's
        assert {c.topic for c in summary.channels.values()} == set(TOPICS)  # every file has every channel
        size = (directory / file.path).stat().st_size
        assert size < MIN_BAG_SIZE + 2 * 4096 + 8192  # at most one chunk (and the summary) over the limit
    assert sum(f.message_count for f in info.files) == info.message_count == 2 * 6000
    assert {t.name: t.message_count for t in info.topics} == dict.fromkeys(TOPICS, 6000)
    for topic in TOPICS:  # consecutive sequence numbers across every split
        joined = [s for part in per_file_sequences(directory) for s in part.get(topic, [])]
        assert joined == list(range(6000))
    with AnyReader([directory]) as reader:  # rosbags reads the split bag as one
        assert sum(1 for _ in reader.messages()) == 12000
    bag = open_bag(directory)
    times = [m.log_time_ns for m in bag.messages(["/a"])]
    assert times == [T0 + i * 1_000_000 for i in range(6000)]
    (directory / "metadata.yaml").unlink()  # without it, files are taken in index order (_10 after _9)
    assert [m.log_time_ns for m in open_bag(directory).messages(["/a"])] == times


def test_duration_split_starts_a_file_after_the_duration(tmp_path: Path) -> None:
    directory = tmp_path / "d"
    write(directory, 3500, max_bag_duration_ns=1_000_000_000)  # 3.5 s at 1 kHz, split every 1 s
    info = load_metadata(directory)
    # as rosbag2: a file takes messages up to exactly the duration after its first (1001 samples)
    assert [f.message_count for f in info.files] == [2 * 1001, 2 * 1001, 2 * 1001, 2 * 497]
    assert all(f.duration_ns <= 1_000_000_000 for f in info.files)
    assert info.files[1].starting_time_ns == T0 + 1001 * 1_000_000


@pytest.mark.parametrize(("option", "value"), [("max_bag_size", 1000), ("max_bag_size", -1),
                                               ("max_bag_duration_ns", -5), ("max_bag_size", 1.5)])
def test_bad_split_options_are_refused(tmp_path: Path, option: str, value: object) -> None:
    with pytest.raises(BagWriteError, match=option.removesuffix("_ns")):
        BagWriter(tmp_path / "x", **{option: value})  # type: ignore[arg-type]


def test_a_failed_write_stops_the_writer_and_leaves_a_repairable_bag(tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    real = writer_module.UnbufferedFile.write

    def full_disk(self: writer_module.UnbufferedFile, data: bytes) -> int:
        if self.written + len(data) > 40_000:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, data)

    monkeypatch.setattr(writer_module.UnbufferedFile, "write", full_disk)
    directory = tmp_path / "full"
    bag = BagWriter(directory, chunk_size=4096, compression="none")
    channel = bag.add_topic(TopicInfo("/a", "std_msgs/msg/String"))
    with pytest.raises(BagWriteError, match=r"No space left on device \(ENOSPC\); writing stopped") as failed:
        for i in range(10_000):
            bag.write(channel, T0 + i, payload(i))
    assert str(directory / "full_0.mcap") in str(failed.value)
    with pytest.raises(BagWriteError, match="writing stopped"):
        bag.write(channel, T0, payload(0))
    with pytest.raises(BagWriteError, match="rz bag repair"):
        bag.close()
    assert not (directory / "metadata.yaml").exists()
    contents = open_bag(directory)
    assert len(contents.truncations) == 1 and contents.truncations[0].messages_recovered > 300
