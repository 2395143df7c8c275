"""The reference-value database: queries, interpolated limits, plots, Dask, and the monitor's WARN margins."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from distributed import Client, LocalCluster
from graph_helpers import Diagnostics, Lockstep, Peer, node_process, ros_env

from rz_bringup.reference_plots import plot
from rz_bringup.sweep import run_sweep
from rz_model.errors import ParameterError
from rz_model.reference.reference_db import ReferenceDb, interpolate_limits, query, warn_fractions

pytestmark = pytest.mark.node

GRID = ("soil: [norfolk_sandy_loam, dry_sand]\nspeed_kph: [20, 40]\nmode: [passive, active]\nseed: [0, 1]\n"
        "duration_s: 3\n")


@pytest.fixture(scope="module")
def db_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("reference")
    grid = tmp / "grid.yaml"
    grid.write_text(GRID)
    path = tmp / "ref.sqlite"
    assert run_sweep(grid, path, workers=2) == 16
    return path


def test_query_and_interpolated_limits(db_path: Path) -> None:
    db = ReferenceDb(db_path)
    rows = query(db, {"soil": "dry_sand", "mode": "active", "speed_kph": 20})
    assert len(rows) == 2 and {r["seed"] for r in rows} == {0, 1}
    at20 = interpolate_limits(db, "dry_sand", 20.0, "active")
    at40 = interpolate_limits(db, "dry_sand", 40.0, "active")
    mid = interpolate_limits(db, "dry_sand", 30.0, "active")
    assert at20["r_z_p99_n"] == pytest.approx(sum(r["r_z_p99_n"] for r in rows) / 2)
    assert mid["r_z_p99_n"] == pytest.approx((at20["r_z_p99_n"] + at40["r_z_p99_n"]) / 2)
    with pytest.raises(ParameterError, match=r"hull \[20, 40\]"):
        interpolate_limits(db, "dry_sand", 55.0, "active")
    with pytest.raises(ParameterError, match="present in the database"):
        interpolate_limits(db, "snow_us", 30.0, "active")
    fractions = warn_fractions(mid)
    assert all(0.01 <= v <= 1.0 for v in fractions.values())
    db.close()


def test_plots(db_path: Path, tmp_path: Path) -> None:
    db = ReferenceDb(db_path)
    paths = plot(db, tmp_path)
    db.close()
    assert [p.name for p in paths] == ["exceedance_vs_speed.png", "quantiles_vs_scale.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_dask_cluster_gives_the_local_rows(db_path: Path, tmp_path: Path) -> None:
    grid = tmp_path / "grid.yaml"
    grid.write_text(GRID)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        added = run_sweep(grid, tmp_path / "dask.sqlite", workers=2, executor=client.get_executor())
    assert added == 16
    local, remote = ReferenceDb(db_path).rows(), ReferenceDb(tmp_path / "dask.sqlite").rows()
    assert remote == local  # deterministic: same grid and seeds, same rows


def test_monitor_takes_warn_margins_from_the_database(db_path: Path, peer: Peer) -> None:
    base = [sys.executable, "-m", "rz_monitor.monitor_node", "--ros-args", "-p", f"reference_db:={db_path}",
            "-p", "soil.name:=dry_sand", "-p", "suspension.mode:=active"]
    outside = subprocess.run([*base, "-p", "speed:=20.0"], env=ros_env(), capture_output=True, text=True, timeout=60)
    assert outside.returncode == 2 and "reference_db" in outside.stderr and "hull" in outside.stderr
    inside = subprocess.Popen([*base, "-p", "speed:=8.333"], env=peer.env, stderr=subprocess.PIPE, text=True)
    try:  # it starts and runs: its status arrives on /diagnostics, and it is still running after
        diagnostics = Diagnostics(peer)
        assert peer.spin_until(lambda: diagnostics.of("monitor: bearing capacity"), 60.0)
        assert inside.poll() is None
    finally:
        inside.terminate()
        inside.wait(timeout=20)


def test_reference_warn_margin_decides_the_steering_level(db_path: Path, peer: Peer) -> None:
    """With the database, a steady R_z between the default and the database's steering WARN margin warns.

    The default margin (0.05 R_z,s) would say OK there, so a WARN proves the database's margin is in use.
    The test plays the observer in lockstep.
    """
    from geometry_msgs.msg import WrenchStamped

    from rz_model.parameters.params import SuspensionMode, SuspensionParams
    from rz_model.physics.coupling import static_normal_reaction
    from rz_model.physics.scenario import Scenario
    from rz_model.reference.reference_db import reference_warn_fractions
    from rz_model.soil.soils import soil_by_name
    from rz_ros.qos import SAMPLE_QOS

    scenario = Scenario(soil=soil_by_name("dry_sand"), speed=8.333,
                        suspension=SuspensionParams(mode=SuspensionMode.ACTIVE))
    fraction = reference_warn_fractions(db_path, scenario)["alarm.steering_warn_fraction"]
    assert fraction > 0.05 + 0.05, "the database must move the steering margin well past the default"
    r_zs = static_normal_reaction(scenario.corner)
    margin = (0.05 + fraction) / 2 * r_zs  # below the database's WARN margin, above the default's
    r_z = 0.2 * r_zs + margin
    monitor = node_process("rz_monitor.monitor_node", peer.env, "-p", f"reference_db:={db_path}",
                           "-p", "soil.name:=dry_sand", "-p", "suspension.mode:=active", "-p", "speed:=8.333",
                           lockstep=True)
    try:
        publisher = peer.node.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        diagnostics = Diagnostics(peer)
        step = Lockstep(peer, "/fl/observer/progress", "/fl/monitor")
        assert peer.spin_until(publisher.get_subscription_count, 60.0)
        step.ready(0)
        msg = WrenchStamped()
        msg.wrench.force.z = r_z

        def samples():
            for k in range(1, 501):
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
                yield k * 1_000_000, msg

        step.feed(publisher.publish, samples())
        warns = [s for s in diagnostics.of("monitor: steering") if s.level == 1]
        assert warns, f"no WARN on the steering status; levels seen {diagnostics.levels('monitor: steering')}"
        assert float(warns[0].values["steering_margin [N]"]) == pytest.approx(margin, rel=1e-6)
    finally:
        monitor.terminate()
        monitor.wait(timeout=20)
