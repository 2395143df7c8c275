"""The load-balance check live: a 4-corner rz graph drive stays OK; a 2 mm bias on rr's travel sensor is named.

The drives run in lockstep at 1 kHz, composed, so the check's windows and staleness follow the simulated
clock (the statuses' stamps); the statuses are read back from the recorded bag with rosbags (not our
reader). The correct drive runs on vehicle streams, where the check is part of the vehicle monitor's step
(``monitor: load balance``), the biased one on per-corner streams, where it is a process of its own
(``vehicle: load balance``): each layout's check is seen live, at about half the CPU of both drives in both.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from graph_helpers import COMPOSED, lockstep_graph
from rosbags.highlevel import AnyReader

from rz_bringup.graph import load_balance_specs
from rz_bringup.launch_yaml import NodeSpec
from rz_bringup.packages import command_for, find_package_share
from rz_model.monitoring.load_balance import CORNERS

pytestmark = pytest.mark.graph

NAME = {"corner": "vehicle: load balance", "vehicle": "monitor: load balance"}  # per --streams
DURATION = 6.0  # the 4 s window filled, then 2 s judged
DEFAULT_PARAMS = find_package_share("rz_bringup") / "config" / "default.yaml"


def _drive(tmp_path: Path, streams: str, params: str | None = None,
           ) -> tuple[list[tuple[float, int, str, dict[str, str]]], float]:
    """Run the graph; return the check's statuses (simulated stamp [s], level, message, values) and the first R_z
    sample's stamp [s]."""
    bag = tmp_path / "drive"
    args = [*COMPOSED, "--duration", str(DURATION), "--bag", str(bag), "--corners", ",".join(CORNERS),
            "--streams", streams]
    if params:
        path = tmp_path / "params.yaml"
        path.write_text(params)
        args += ["--params", str(path)]
    done = lockstep_graph(*args)
    assert done.returncode == 0, done.stdout + done.stderr
    # the composed graph and, per corner, the check beside it
    assert f"rz graph: {2 if streams == 'corner' else 1} node" in done.stdout
    statuses = []
    first = math.inf
    with AnyReader([bag]) as reader:
        diagnostics = [c for c in reader.connections if c.topic == "/diagnostics"]
        for conn, _, raw in reader.messages(diagnostics):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            for s in msg.status:
                if s.name == NAME[streams]:
                    assert s.hardware_id == "vehicle"
                    values = {kv.key: kv.value for kv in s.values}
                    assert all(math.isfinite(float(v)) for v in values.values())  # bare numbers, never NaN
                    statuses.append((stamp, int.from_bytes(s.level) if isinstance(s.level, bytes) else int(s.level),
                                     s.message, values))
        reactions = [c for c in reader.connections if c.topic in ("/rr/normal_reaction", "/vehicle/normal_reaction")]
        for conn, _, raw in reader.messages(reactions):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/rr/normal_reaction" or msg.state[list(msg.corner).index("rr")] & msg.VALID:  # rr's R_z
                first = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                break
        # Log times follow the simulated clock, also for what came before its first /clock (the check's first
        # status): no message at time 0, which would make the bag span decades and a player wait for them.
        earliest = min(t for _, t, _ in reader.messages())
        assert reader.start_time == earliest and earliest / 1e9 > first - DURATION, (earliest, first)
        assert reader.duration < 2 * DURATION * 1e9, reader.duration
    assert statuses, f"no {NAME[streams]} status recorded"
    return statuses, first


def test_a_correct_drive_stays_ok(tmp_path: Path) -> None:
    statuses, _ = _drive(tmp_path, "vehicle")
    judged = [s for s in statuses if s[2].startswith("load balance ok") or " reads " in s[2]]
    assert judged, "never judged"  # the window filled (every bin of every corner) and was judged
    assert {level for _, level, _, _ in judged} == {0}, [s[2] for s in judged if s[1]]
    worst = max(abs(float(values[f"{c}_deviation [N]"])) for _, _, _, values in judged for c in CORNERS)
    residual = max(abs(float(values["sum_residual [N]"])) for _, _, _, values in judged)
    sigma = float(judged[0][3]["sigma_w [N]"])
    print(f"{len(judged)} judged statuses; worst corner deviation {worst:.0f} N, worst sum residual {residual:.0f} N, "
          f"sigma_w {sigma:.0f} N")
    assert worst < 4.0 * sigma


def test_a_biased_travel_sensor_on_rr_is_named(tmp_path: Path) -> None:
    params = "/rr/corner_sim:\n  ros__parameters:\n    sensor:\n      bias: 0.002\n"
    statuses, first = _drive(tmp_path, "corner", params)
    flagged = [s for s in statuses if s[1] in (1, 2) and s[2].startswith("rr reads +")]
    assert flagged, [s[2] for s in statuses]
    after = flagged[0][0] - first
    print(f"rr flagged {after:.2f} s after its first R_z: {flagged[0][2]}")
    assert after < 6.0  # the 4 s window, filled, on the simulated clock
    assert float(flagged[-1][3]["rr_deviation [N]"]) > 300.0  # eq 15: 459 N for 2 mm
    assert not any(s[1] in (1, 2) and " reads " in s[2] and not s[2].startswith("rr ") for s in statuses)


def test_the_launch_file_starts_the_check_as_vehicle() -> None:
    specs = load_balance_specs(DEFAULT_PARAMS)
    assert specs == [NodeSpec("rz_monitor", "load_balance", "vehicle", params_files=(DEFAULT_PARAMS,),
                              params={"autostart": True, "lockstep.enabled": False, "use_sim_time": False},
                              output="screen")]
    assert command_for(specs[0])[1:3] == ["-m", "rz_monitor.load_balance_node"]
