"""The replay schedule: rate, start offset, topic filter, remaps, loop and log-time order."""

from __future__ import annotations

from itertools import islice
from pathlib import Path

import pytest

from rz_bag.errors import BagError
from rz_bag.metadata import QosProfile, TopicInfo
from rz_bag.playback import PlaybackOptions, Schedule, parse_remap
from rz_bag.reader import BagContents, open_bag
from rz_bag.writer import BagWriter

pytestmark = pytest.mark.offline

T0 = 1_700_000_000_000_000_000
TYPES = {"/a": "std_msgs/msg/String", "/b": "std_msgs/msg/String", "/c": "std_msgs/msg/Int32"}


def payload(text: str) -> bytes:
    raw = text.encode() + b"\x00"
    return b"\x00\x01\x00\x00" + len(raw).to_bytes(4, "little") + raw


def write_bag(directory: Path) -> Path:
    """/a every 100 ms from 0 to 1 s, /b every 250 ms from 50 ms, /c once at 1 s (written out of order)."""
    times = [("/a", k * 100_000_000) for k in range(11)] + [("/b", 50_000_000 + k * 250_000_000) for k in range(4)]
    times += [("/c", 1_000_000_000)]
    with BagWriter(directory, chunk_size=4096) as writer:
        channels = {t: writer.add_topic(TopicInfo(t, ty, offered_qos_profiles=[QosProfile(depth=7)]))
                    for t, ty in TYPES.items()}
        for topic, t in sorted(times, key=lambda x: (x[0] != "/b", x[1])):  # /b first: the reader must reorder
            writer.write(channels[topic], T0 + t, payload(f"{topic}@{t}"))
    return directory


@pytest.fixture
def bag(tmp_path: Path) -> BagContents:
    return open_bag(write_bag(tmp_path / "bag"))


def test_all_topics_in_log_time_order_at_rate_one(bag: BagContents) -> None:
    out = list(Schedule(bag, PlaybackOptions()))
    assert len(out) == 16
    assert [m.log_time_ns for m in out] == sorted(m.log_time_ns for m in out)
    assert out[0].wall_offset_s == 0.0 and out[0].topic == "/a"
    assert out[1].topic == "/b" and out[1].wall_offset_s == pytest.approx(0.05)
    assert out[-1].wall_offset_s == pytest.approx(1.0)
    assert all(m.data == payload(f"{m.topic}@{m.log_time_ns - T0}") for m in out)
    assert {m.topic: m.type for m in out} == TYPES


def test_rate_divides_the_offsets(bag: BagContents) -> None:
    one = list(Schedule(bag, PlaybackOptions()))
    two = list(Schedule(bag, PlaybackOptions(rate=2.0)))
    half = list(Schedule(bag, PlaybackOptions(rate=0.5)))
    assert [m.wall_offset_s / 2 for m in one] == pytest.approx([m.wall_offset_s for m in two])
    assert [m.wall_offset_s * 2 for m in one] == pytest.approx([m.wall_offset_s for m in half])
    assert [m.data for m in one] == [m.data for m in two]


def test_start_offset_skips_and_shifts(bag: BagContents) -> None:
    out = list(Schedule(bag, PlaybackOptions(start_offset=0.3, rate=2.0)))
    assert min(m.log_time_ns for m in out) == T0 + 300_000_000
    assert len(out) == 8 + 3 + 1  # /a 0.3..1.0, /b 0.3 0.55 0.8, /c
    assert out[0].wall_offset_s == 0.0
    assert out[-1].wall_offset_s == pytest.approx(0.35)
    schedule = Schedule(bag, PlaybackOptions(start_offset=0.3, rate=2.0))
    assert schedule.bag_time_ns(0.1) == T0 + 500_000_000
    assert schedule.bag_time_ns(99.0) == T0 + 1_000_000_000


def test_topics_filter_and_remap(bag: BagContents) -> None:
    schedule = Schedule(bag, PlaybackOptions(topics=("/b", "/c"), remaps={"/b": "/x/b", "/a": "/unused"}))
    out = list(schedule)
    assert [m.topic for m in out] == ["/x/b"] * 4 + ["/c"]
    assert out[0].wall_offset_s == pytest.approx(0.05)  # the bag start is over every topic
    assert [(o.name, o.type, len(o.offered_qos_profiles)) for o in schedule.outputs] == [
        ("/c", "std_msgs/msg/Int32", 1), ("/x/b", "std_msgs/msg/String", 1)]
    assert schedule.outputs[0].offered_qos_profiles[0].depth == 7


def test_unknown_topic_and_conflicting_remap_are_refused(bag: BagContents) -> None:
    with pytest.raises(BagError, match="/nope"):
        Schedule(bag, PlaybackOptions(topics=("/a", "/nope")))
    with pytest.raises(BagError, match="already carries"):
        Schedule(bag, PlaybackOptions(remaps={"/a": "/c"}))
    merged = Schedule(bag, PlaybackOptions(remaps={"/a": "/b"}))
    assert [o.name for o in merged.outputs] == ["/b", "/c"]
    assert len(merged.outputs[0].offered_qos_profiles) == 2


def test_loop_repeats_the_window_back_to_back(bag: BagContents) -> None:
    schedule = Schedule(bag, PlaybackOptions(loop=True, rate=2.0, start_offset=0.5))
    once = list(Schedule(bag, PlaybackOptions(rate=2.0, start_offset=0.5)))
    assert schedule.period_s == pytest.approx(0.25)
    out = list(islice(schedule, 3 * len(once)))
    for k in range(3):
        part = out[k * len(once):(k + 1) * len(once)]
        assert [m.data for m in part] == [m.data for m in once]
        assert [m.wall_offset_s for m in part] == pytest.approx([m.wall_offset_s + k * 0.25 for m in once])
    offsets = [m.wall_offset_s for m in out]
    assert offsets == sorted(offsets)
    assert schedule.bag_time_ns(0.3) == T0 + 600_000_000  # 0.05 s into the second pass, at rate 2


def test_loop_over_nothing_ends(bag: BagContents) -> None:
    assert list(Schedule(bag, PlaybackOptions(loop=True, start_offset=5.0))) == []


def test_options_and_remap_rules_are_checked() -> None:
    with pytest.raises(BagError, match="rate must be"):
        PlaybackOptions(rate=0.0)
    with pytest.raises(BagError, match="start offset"):
        PlaybackOptions(start_offset=-1.0)
    assert parse_remap("/a:=/b") == ("/a", "/b")
    with pytest.raises(BagError, match="from:=to"):
        parse_remap("/a=/b")
    with pytest.raises(BagError, match="from:=to"):
        parse_remap(":=/b")
