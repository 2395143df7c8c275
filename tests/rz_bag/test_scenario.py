"""The scenario travels with the bag: params.yaml in the directory and in every MCAP file, from the start.

Oracles: the mcap library's own readers (the seeking one for finished files, the streaming
one for a file cut short) and rosbags, which must still read the bag as before.
"""

from __future__ import annotations

import hashlib
import shutil
import struct
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.records import Attachment, Metadata
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader

from rz_bag.errors import BagWriteError
from rz_bag.metadata import TopicInfo, load_metadata
from rz_bag.reader import open_bag
from rz_bag.repair import repair_bag
from rz_bag.scenario import MAX_SCENARIO_BYTES, bag_scenario, code_version, embedded_scenario, find_scenario
from rz_bag.writer import MIN_BAG_SIZE, BagWriter

pytestmark = pytest.mark.offline

T0 = 1_718_000_000_000_000_000
SCENARIO = "/**:\n  ros__parameters:\n    suspension:\n      mode: active\n    estimator:\n      noise_std: 5e-05\n"
VERSION = "rz-suite 0.1.0, git 0123456789ab"


def payload(i: int) -> bytes:
    text = f"message {i:06d} ".encode() * 4 + b"\x00"
    return b"\x00\x01\x00\x00" + len(text).to_bytes(4, "little") + text


def write(directory: Path, count: int, scenario: str | None = SCENARIO, **options: int) -> BagWriter:
    writer = BagWriter(directory, chunk_size=4096, compression="none", scenario=scenario, code_version=VERSION,
                       **options)
    channel = writer.add_topic(TopicInfo("/a", "std_msgs/msg/String"))
    for i in range(count):
        writer.write(channel, T0 + i * 1_000_000, payload(i))
    return writer


def streamed(data: bytes) -> list[Attachment | Metadata]:
    """Attachments and metadata records the mcap streaming reader finds before the file ends."""
    import io

    found: list[Attachment | Metadata] = []
    try:
        for record in StreamReader(io.BytesIO(data), emit_chunks=True).records:
            if isinstance(record, (Attachment, Metadata)):
                found.append(record)
    except Exception:
        pass
    return found


def test_scenario_is_in_the_directory_and_the_mcap_before_any_message(tmp_path: Path) -> None:
    directory = tmp_path / "drive"
    writer = BagWriter(directory, scenario=SCENARIO, code_version=VERSION)
    assert sorted(p.name for p in directory.iterdir()) == ["drive_0.mcap", "params.yaml"]
    assert (directory / "params.yaml").read_text() == SCENARIO
    at_start = (directory / "drive_0.mcap").read_bytes()  # what a SIGKILL now would leave
    records = streamed(at_start)
    [attachment] = [r for r in records if isinstance(r, Attachment)]
    assert (attachment.name, attachment.media_type, attachment.data) == ("params.yaml", "application/yaml",
                                                                         SCENARIO.encode())
    [meta] = [r.metadata for r in records if isinstance(r, Metadata) and r.name == "rz_scenario"]
    assert meta == {"attachment": "params.yaml", "sha256": hashlib.sha256(SCENARIO.encode()).hexdigest(),
                    "code_version": VERSION}
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(at_start)
    found = embedded_scenario(cut)
    assert found is not None and (found.text, found.embedded, found.code_version) == (SCENARIO, True, VERSION)
    channel = writer.add_topic(TopicInfo("/a", "std_msgs/msg/String"))
    writer.write(channel, T0, payload(0))
    writer.close()
    with (directory / "drive_0.mcap").open("rb") as f:  # the finished file, through its summary
        reader = make_reader(f)
        assert [(a.name, a.data) for a in reader.iter_attachments()] == [("params.yaml", SCENARIO.encode())]
        assert [m.name for m in reader.iter_metadata()] == ["rosbag2", "rz_scenario", "rosbag2"]
    with AnyReader([directory]) as bag:  # rosbags is not disturbed by the attachment or params.yaml
        assert sum(1 for _ in bag.messages()) == 1


def test_without_a_scenario_there_is_none(tmp_path: Path) -> None:
    write(tmp_path / "plain", 10, scenario=None).close()
    assert sorted(p.name for p in (tmp_path / "plain").iterdir()) == ["metadata.yaml", "plain_0.mcap"]
    with (tmp_path / "plain" / "plain_0.mcap").open("rb") as f:
        reader = make_reader(f)
        assert list(reader.iter_attachments()) == []
        assert [m.name for m in reader.iter_metadata()] == ["rosbag2", "rosbag2"]
    assert bag_scenario(open_bag(tmp_path / "plain")) is None
    with pytest.raises(BagWriteError, match="scenario must be at most"):
        BagWriter(tmp_path / "big", scenario="x" * (MAX_SCENARIO_BYTES + 1))
    assert not (tmp_path / "big").exists()


def test_every_split_file_carries_the_scenario(tmp_path: Path) -> None:
    directory = tmp_path / "split"
    write(directory, 6000, max_bag_size=MIN_BAG_SIZE).close()
    files = load_metadata(directory).relative_file_paths
    assert len(files) >= 3
    for name in files:
        with (directory / name).open("rb") as f:
            assert [a.data for a in make_reader(f).iter_attachments()] == [SCENARIO.encode()], name
        found = embedded_scenario(directory / name)
        assert found is not None and found.text == SCENARIO


def test_a_truncated_bag_keeps_it_and_repair_carries_it_over(tmp_path: Path) -> None:
    directory = tmp_path / "killed"
    writer = write(directory, 3000)
    del writer  # never closed: no summary, no metadata.yaml, as after SIGKILL
    mcap = directory / "killed_0.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-100])  # and the last chunk cut in the middle
    (directory / "params.yaml").unlink()  # the directory copy lost too
    contents = open_bag(directory)
    assert contents.truncations
    found = bag_scenario(contents)
    assert found is not None and found.source == mcap and found.embedded and found.code_version == VERSION
    report = repair_bag(directory, tmp_path / "fixed")
    assert report.scenario == mcap
    assert (tmp_path / "fixed" / "params.yaml").read_text() == SCENARIO
    fixed = embedded_scenario(tmp_path / "fixed" / "fixed_0.mcap")
    assert fixed is not None and (fixed.text, fixed.code_version) == (SCENARIO, VERSION)  # the recording's version
    plain = tmp_path / "plain"
    write(plain, 10, scenario=None).close()
    assert repair_bag(plain, tmp_path / "plain_fixed").scenario is None
    assert not (tmp_path / "plain_fixed" / "params.yaml").exists()


def test_the_directory_copy_comes_first_and_a_symlink_is_not_followed(tmp_path: Path) -> None:
    directory = tmp_path / "drive"
    write(directory, 10).close()
    files = [directory / "drive_0.mcap"]
    found = find_scenario(directory, files)
    assert found is not None and (found.source, found.embedded, found.code_version) == (
        directory / "params.yaml", False, VERSION)
    (directory / "params.yaml").write_text(SCENARIO + "    speed: 5.0\n")  # edited by hand: used, version unknown
    found = find_scenario(directory, files)
    assert found is not None and found.text.endswith("speed: 5.0\n") and found.code_version == ""
    outside = tmp_path / "elsewhere.yaml"
    outside.write_text("/**:\n  ros__parameters: {}\n")
    (directory / "params.yaml").unlink()
    (directory / "params.yaml").symlink_to(outside)
    found = find_scenario(directory, files)
    assert found is not None and found.embedded and found.text == SCENARIO


def test_damaged_or_hostile_records_are_skipped(tmp_path: Path) -> None:
    directory = tmp_path / "drive"
    write(directory, 10).close()
    (directory / "params.yaml").unlink()
    mcap = directory / "drive_0.mcap"
    data = bytearray(mcap.read_bytes())
    at = data.index(SCENARIO.encode())
    flipped = tmp_path / "flipped.mcap"
    flipped.write_bytes(data[:at] + bytes([data[at] ^ 1]) + data[at + 1:])  # the attachment CRC no longer matches
    assert embedded_scenario(flipped) is None
    huge = bytearray(data)
    start = data.index(b"params.yaml") - 4 - 8 - 8 - 8  # opcode 0x09, length, log_time, create_time
    assert huge[start - 1] == 0x09
    huge[start:start + 8] = struct.pack("<Q", 2**62)  # a length past the end of the file
    (tmp_path / "huge.mcap").write_bytes(huge)
    assert embedded_scenario(tmp_path / "huge.mcap") is None
    (tmp_path / "garbage.mcap").write_bytes(b"not an mcap file at all")
    assert embedded_scenario(tmp_path / "garbage.mcap") is None
    shutil.copy(mcap, tmp_path / "intact.mcap")
    assert embedded_scenario(tmp_path / "intact.mcap") is not None


def test_code_version_names_the_release() -> None:
    assert code_version().startswith("rz-suite ")
