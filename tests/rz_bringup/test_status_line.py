"""The live status line: what the statuses on /diagnostics become, and how the line is written."""

from __future__ import annotations

import io

import pytest

from rz_bringup.status_line import LiveState, Reading, StatusPrinter, progress_bar, status_line

pytestmark = pytest.mark.offline

OK, WARN, ERROR, STALE = 0, 1, 2, 3


def _input(corner: str, accepted: int, **values: int) -> Reading:
    return Reading("observer: travel input", corner, OK, {"accepted": str(accepted), **{k.replace("_", " "): str(v)
                                                                                         for k, v in values.items()}})


def _state() -> LiveState:
    state = LiveState(("fl", "rr"))
    state.update(_input("fl", 12_000))
    state.update(Reading("observer: travel input", "rr", WARN,
                         {"accepted": "11900", "missing samples": "40", "refused: duplicate stamp": "2",
                          "dropout": "1", "off-grid stamps": "5"}))
    for task, level in (("bearing capacity", WARN), ("traction", OK), ("steering", OK)):
        state.update(Reading(f"monitor: {task}", "fl", level, {"R_z [N]": "13751"}))
    state.update(Reading("monitor: bearing capacity", "rr", ERROR, {}))
    state.update(Reading("recorder: bag", "", OK, {"messages": "50000", "files": "1"}))
    return state


def test_the_statuses_become_samples_losses_and_levels_per_corner() -> None:
    state = _state()
    fl, rr = state.per_corner["fl"], state.per_corner["rr"]
    assert (fl.samples, fl.lost, fl.input_level) == (12_000, 0, OK)
    assert (rr.samples, rr.lost, rr.input_level) == (11_900, 42, WARN)  # missing in gaps plus refused; not events
    assert fl.alarms == {"bearing": WARN, "traction": OK, "steering": OK}
    assert rr.alarms == {"bearing": ERROR}
    assert state.bag_messages == 50_000
    assert state.drive_time(1000.0) == 12.0


def test_a_vehicle_nodes_fully_qualified_names_carry_the_corner_and_read_the_same() -> None:
    state = LiveState(("fl", "rr"))
    state.update(Reading("/vehicle/observer: rr travel input", "rr", WARN, {"accepted": "900", "missing samples": "3"}))
    state.update(Reading("/vehicle/monitor: rr bearing capacity", "rr", ERROR, {}))
    state.update(Reading("/vehicle/monitor: fl steering", "fl", WARN, {}))
    state.update(Reading("/vehicle/monitor: load balance", "vehicle", WARN, {}))
    rr = state.per_corner["rr"]
    assert (rr.samples, rr.lost, rr.input_level, rr.alarms) == (900, 3, WARN, {"bearing": ERROR})
    assert state.per_corner["fl"].alarms == {"steering": WARN} and state.balance == WARN


def test_a_status_of_another_corner_or_node_is_ignored() -> None:
    state = _state()
    state.update(_input("fr", 99))  # not a corner of this graph
    state.update(Reading("corner_sim: something", "fl", ERROR, {}))
    assert set(state.per_corner) == {"fl", "rr"}
    assert state.per_corner["fl"].samples == 12_000 and state.per_corner["fl"].alarms["bearing"] == WARN


def test_the_line_of_a_finite_drive_has_a_progress_bar() -> None:
    line = status_line(_state(), 12.0, 20.0, 3 * 2**20 + 2**19, 1)
    assert line == ("[######----] 12.0/20 s | fl 12.0k -0 WARN/OK/OK | rr 11.9k -42 ERROR/-/- input WARN "
                    "| bag 3.5 MiB, 1 file")


def test_the_load_balance_and_a_failed_recorder_are_shown() -> None:
    state = _state()
    state.update(Reading("vehicle: load balance", "vehicle", WARN, {}))  # as the load_balance node reports
    state.update(Reading("recorder: bag", "", ERROR, {}))
    line = status_line(state, 5.0, None, 900, 2)
    assert line.startswith("5 s | fl ")  # a drive until stopped: no bar
    assert line.endswith("| balance WARN | bag 900 B, 2 files ERROR")


def test_a_narrow_terminal_loses_the_bar_then_the_tail_never_wraps() -> None:
    full = status_line(_state(), 12.0, 20.0, 1000, 1)
    assert status_line(_state(), 12.0, 20.0, 1000, 1, width=len(full) + 1) == full
    without_bar = status_line(_state(), 12.0, 20.0, 1000, 1, width=len(full))
    assert without_bar == full.removeprefix(progress_bar(0.6) + " ")
    assert len(status_line(_state(), 12.0, 20.0, 1000, 1, width=40)) == 39


def test_progress_bar_clips() -> None:
    assert progress_bar(0.0) == "[----------]"
    assert progress_bar(1.7) == "[##########]"
    assert progress_bar(0.25, 4) == "[#---]"


def test_a_terminal_gets_one_line_rewritten_in_place_ended_by_a_newline() -> None:
    out = io.StringIO()
    printer = StatusPrinter(out, tty=True)
    assert not printer.due(100.0) and printer.due(101.0)
    printer.show("a", 101.0)
    assert not printer.due(101.5)
    printer.show("b", 102.0)
    printer.finish("c")
    assert out.getvalue() == "\ra\x1b[K\rb\x1b[K\rc\x1b[K\n"


def test_a_pipe_gets_plain_lines_every_ten_seconds() -> None:
    out = io.StringIO()
    printer = StatusPrinter(out, tty=False)
    assert not printer.due(0.0) and not printer.due(9.9) and printer.due(10.0)
    printer.show("a", 10.0)
    printer.finish("b")
    assert out.getvalue() == "a\nb\n"
    printer.finish()
    assert out.getvalue() == "a\nb\n"  # nothing left open
