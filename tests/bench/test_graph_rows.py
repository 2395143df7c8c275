"""The graph section's rows and verdicts, from made-up runs (the live runs are the smoke test's)."""

from __future__ import annotations

from typing import Any

import pytest
from bench.bench_graph import EIGHT, FOUR, lost_topics, section_rows

pytestmark = pytest.mark.offline

ENDS = {"/joint_states": 3.0, "/vehicle/normal_reaction": 3.0, "/vehicle/ground_truth/normal_reaction": 2.0}
READERS = {"/joint_states": 2, "/vehicle/normal_reaction": 2, "/vehicle/ground_truth/normal_reaction": 1,
           "/fl/body/imu": 0}  # a topic the drive does not record counts for nothing


def _run(corners: str, layout: str, cpu: float, *, streams: str = "vehicle", readers: dict[str, int] | None = None,
         lost: list[str] | None = None, exit_status: int = 0) -> dict[str, Any]:
    return {"corners": corners, "layout": layout, "streams": streams, "cpu": {"rz_bringup.composed": cpu},
            "cpu_total": cpu, "message_ends_per_sample": sum(ENDS.values()), "message_ends": ENDS,
            "subscribers": READERS if readers is None else readers,
            "lost": ["dropped (stamp gaps): none"] if lost is None else lost, "exit_status": exit_status}


def _rows(*runs: dict[str, Any]) -> dict[str, tuple[Any, ...]]:
    return {row[0]: row for row in section_rows({"runs": list(runs)})}


def test_the_cpu_targets_are_the_layouts_own_and_apply_to_the_vehicle_streams_only() -> None:
    rows = _rows(_run(FOUR, "processes", 1.0), _run(FOUR, "composed", 0.5001),
                 _run(FOUR, "processes", 1.9, streams="corner"))
    assert rows["4 corners, processes, vehicle streams: CPU all nodes"][5] == "PASS"  # at the target
    assert rows["4 corners, composed, vehicle streams: CPU all nodes"][5] == "MISS"
    assert rows["4 corners, processes, corner streams: CPU all nodes"][5] == ""  # the per-corner code, beside it
    assert rows["4 corners, processes, corner streams: message ends per sample"][5] == ""


def test_the_message_ends_pass_at_eight_and_are_not_counted_when_a_reader_was_not_found() -> None:
    rows = _rows(_run(FOUR, "processes", 0.9))
    assert rows["4 corners, processes, vehicle streams: message ends per sample"][1:6:4] == (8.0, "PASS")
    missing = {**READERS, "/vehicle/normal_reaction": 0}  # not discovered in time: the count would be too low
    row = _rows(_run(FOUR, "processes", 0.9, readers=missing))["4 corners, processes, vehicle streams: message ends"
                                                               " per sample"]
    assert (row[1], row[5]) == (None, "n/a")
    composed = _rows(_run(FOUR, "composed", 0.4, readers=missing))  # composed: no DDS reader is the point
    assert composed["4 corners, composed, vehicle streams: message ends per sample"][5] == "PASS"


def test_eight_corners_are_held_to_a_quarter_more_than_four_in_the_same_layout() -> None:
    rows = _rows(_run(FOUR, "processes", 0.8), _run(EIGHT, "processes", 1.0), _run(FOUR, "composed", 0.4),
                 _run(EIGHT, "composed", 0.52))
    assert rows["8 corners, processes, vehicle streams: CPU against 4 corners"][4:] == (pytest.approx(1.25), "PASS")
    assert rows["8 corners, composed, vehicle streams: CPU against 4 corners"][4:] == (pytest.approx(1.3), "MISS")
    assert "8 corners, processes, vehicle streams: CPU all nodes" in rows  # no target of its own
    alone = _rows(_run(EIGHT, "processes", 1.0))  # no 4-corner run to compare with: no ratio row
    assert not any(name.endswith("CPU against 4 corners") for name in alone)


def test_loss_is_counted_per_topic_and_a_run_without_a_summary_misses() -> None:
    lines = ["dropped (stamp gaps): /fl/limits 60, /fl/margins 60, /fr/normal_reaction 1370"]
    assert lost_topics(lines) == ["/fl/limits", "/fl/margins", "/fr/normal_reaction"]
    assert lost_topics(["dropped (stamp gaps): none"]) == []
    row = _rows(_run(FOUR, "processes", 0.9, lost=lines))["4 corners, processes, vehicle streams: messages lost"]
    assert (row[1], row[5]) == (3.0, "MISS")
    for broken in (_run(FOUR, "processes", 0.9, lost=[]), _run(FOUR, "processes", 0.9, exit_status=1)):
        assert _rows(broken)["4 corners, processes, vehicle streams: messages lost"][5] == "MISS"
    assert _rows(_run(FOUR, "processes", 0.9))["4 corners, processes, vehicle streams: messages lost"][5] == "PASS"
