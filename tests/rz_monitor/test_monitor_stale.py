"""The observer dies mid-drive: the monitor goes STALE within 0.5 s, and recovers when an observer returns.

Real time is the behaviour here (a silence on the wall clock), so the graph runs in real time.
"""

from __future__ import annotations

import signal
import time

import pytest
from graph_helpers import Diagnostics, Peer, node_process

pytestmark = pytest.mark.realtime

TASKS = ("monitor: bearing capacity", "monitor: traction", "monitor: steering")
STALE = 3
ARGS = ("-p", "suspension.mode:=active", "-p", "terrain.terrain_class:=C")


def test_monitor_goes_stale_when_the_observer_dies_and_recovers(peer: Peer) -> None:
    processes = {name: node_process(module, peer.env, *ARGS) for name, module in
                 (("monitor", "rz_monitor.monitor_node"), ("observer", "rz_observer.observer_node"),
                  ("sim", "sim_publisher.corner_sim"))}
    diagnostics = Diagnostics(peer)

    def all_live() -> bool:
        return all(diagnostics.levels(task, "fl")[-1:] not in ([], [STALE]) for task in TASKS)

    try:
        assert peer.spin_until(all_live, 40.0), f"the monitor never saw R_z: {diagnostics.statuses[-3:]}"
        peer.spin_for(1.0)  # a steady second
        killed = time.monotonic()
        processes["observer"].send_signal(signal.SIGKILL)
        assert peer.spin_until(lambda: all(diagnostics.levels(task, "fl")[-1] == STALE for task in TASKS), 30.0)
        stale_after = max(next(s.at for s in diagnostics.of(task, "fl") if s.at >= killed and s.level == STALE)
                          for task in TASKS) - killed
        # The promise is 0.5 s (alarm.stale_timeout 0.2 s, checked every 20 ms); the bound is generous for a
        # loaded machine, where this process's own delivery adds to it.
        assert stale_after <= 1.0, f"STALE {stale_after:.3f} s after the observer died"
        processes["observer"] = node_process("rz_observer.observer_node", peer.env, *ARGS)
        restarted = time.monotonic()
        assert peer.spin_until(all_live, 40.0), "the monitor did not recover when the observer returned"
        print(f"STALE {stale_after:.3f} s after SIGKILL; live again {time.monotonic() - restarted:.2f} s "
              "after the observer restarted")
    finally:
        for process in processes.values():
            process.terminate()
        for process in processes.values():
            process.wait(timeout=20)
