"""Smoke test of ``bench/run.py --quick``: it runs, and its JSON has every section's figures, finite.

Timings are not asserted; only that the runner produces what the performance page is rendered from.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from graph_helpers import ros_env

pytestmark = pytest.mark.graph

ROOT = Path(__file__).resolve().parents[2]  # `python -m bench.run` runs from here


def _numbers(obj: Any) -> list[float]:
    if isinstance(obj, bool):
        return []
    if isinstance(obj, (int, float)):
        return [float(obj)]
    if isinstance(obj, dict):
        return [x for v in obj.values() for x in _numbers(v)]
    if isinstance(obj, list):
        return [x for v in obj for x in _numbers(v)]
    return []


@pytest.fixture(scope="module")
def result(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("results")
    env = ros_env()
    env["RZ_BENCH_DOMAIN"] = env["ROS_DOMAIN_ID"]  # the latency section's processes stay in this test's domain
    done = subprocess.run([sys.executable, "-m", "bench.run", "--quick", "--results-dir", str(out)], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "PASS" in done.stdout or "MISS" in done.stdout  # the table carries verdicts
    stamped = [p for p in out.glob("*.json") if p.name != "latest.json"]
    assert len(stamped) == 1
    full = json.loads(stamped[0].read_text(encoding="utf-8"))
    latest = json.loads((out / "latest.json").read_text(encoding="utf-8"))  # what the performance page renders
    assert set(latest["sections"]) == set(full["sections"])
    for name, entry in latest["sections"].items():
        assert entry["quick"] and entry["lines"] == [line for line in full["summary"] if line["section"] == name]
    return full


def test_every_section_is_present(result: dict[str, Any]) -> None:
    assert set(result["sections"]) == {"accuracy", "rough", "payload", "identification", "fig13", "alarms", "fusion",
                                       "simulation", "analysis", "latency", "graph", "lockstep"}
    assert result["machine"]["python"] and result["command"]


def test_alarms_score_every_boundary_and_the_confidence_curve(result: dict[str, Any]) -> None:
    ala = result["sections"]["alarms"]
    assert {r["boundary"] for r in ala["rows"]} == {"bearing", "traction", "steering"}
    assert {t["metric"] for t in ala["targets"]} == {"recall", "precision", "delay_median_ms", "lead_median_ms",
                                                     "changes_per_min"}
    assert not set(ala["config"]["seeds"]) & set(ala["config"]["training_seeds"])
    assert [p["confidence"] for p in ala["pr_curve"]] == sorted(p["confidence"] for p in ala["pr_curve"])
    assert any(line["section"] == "alarms" and line["verdict"] in ("PASS", "MISS") for line in result["summary"])


def test_rough_ground_reports_ratios_coverage_and_cost(result: dict[str, Any]) -> None:
    rough = result["sections"]["rough"]
    assert not set(rough["config"]["evaluation_seeds"]) & set(rough["config"]["training_seeds"])
    for row in rough["rms"]:
        assert row["verdict"] in ("PASS", "MISS") and row["ratio_tuned"] > 0.0 and row["ratio_oracle"] > 0.0
    assert {r["case"] for r in rough["cases"]} >= {"nominal"}
    assert all(0.0 <= r["coverage"] <= 1.0 for r in rough["cases"] if not r.get("refused"))
    assert rough["cpu"]["kalman"]["us_per_sample"] > 0.0 and rough["cpu"]["adaptive"]["us_per_sample"] > 0.0


def test_payload_reports_before_and_after_and_the_convergence(result: dict[str, Any]) -> None:
    pay = result["sections"]["payload"]
    assert pay["payload"], "no payload row"
    for row in pay["payload"]:
        assert set(row["verdicts"].values()) <= {"PASS", "MISS"}
        for variant in ("before", "zero only", "after"):
            assert row[variant]["ratio_nominal"] > 0.0 and 0.0 <= row[variant]["coverage"] <= 1.0
    assert pay["cpu"]["with_us"] > 0.0 and pay["cpu"]["without_us"] > 0.0


def test_identification_reports_before_and_after_and_the_values_against_time(result: dict[str, Any]) -> None:
    ident = result["sections"]["identification"]
    rows = [r for r in ident["identification"] if not r.get("refused")]
    assert rows, "no identification row"
    for row in rows:
        assert row["identified_ratio"] > 0.0 and row["untold_ratio"] > 0.0 and 0.0 <= row["coverage"] <= 1.0
        assert [c["t_s"] for c in row["checkpoints"]] == sorted(c["t_s"] for c in row["checkpoints"])
        assert row["checkpoints"][-1]["t_s"] == ident["config"]["duration_s"]  # the drive's end is a checkpoint
    assert ident["cpu"]["with_us"] > 0.0 and ident["cpu"]["without_us"] > 0.0


def test_fig13_calibrates_the_roughness_and_compares_every_peak(result: dict[str, Any]) -> None:
    fig = result["sections"]["fig13"]
    assert fig["roughness_m3"] > 0.0
    assert fig["calibration"][-1]["passive_peak_n"] == pytest.approx(1440.0, rel=0.05)  # the one knob, calibrated
    assert len(fig["peaks"]["passive"]) == 1 and len(fig["peaks"]["active"]) == 2
    assert all(v["verdict"] in ("PASS", "MISS") for rows in fig["verdicts"].values() for v in rows)
    why = fig["why"]  # the ratio that one knob cannot move, and the road slope that moves it
    assert why["paper_ratio"] == pytest.approx(1800.0 / 1440.0)
    assert why["ratio_quarter_roughness"] == pytest.approx(why["ratio"], rel=0.1)
    ratios = [row["ratio"] for row in why["waviness"]]
    assert [row["waviness"] for row in why["waviness"]] == [4.0, 3.0, 2.0, 1.5, 1.0, 0.5] and ratios == sorted(ratios)


def test_accuracy_covers_the_grid_and_the_targets(result: dict[str, Any]) -> None:
    acc = result["sections"]["accuracy"]
    grid = acc["config"]
    expected = (len(grid["estimators"]) * len(grid["noise_m"]) * len(grid["rates_hz"]) * len(grid["modes"])
                * len(grid["terrain_classes"]) * len(grid["seeds"]))
    assert grid["runs"] == expected
    assert {r["estimator"] for r in acc["rows"]} == {"finite_difference", "kalman", "adaptive", "super_twisting"}
    assert grid["tuning_seed"] not in grid["seeds"]
    for row in acc["rows"]:
        for key in ("rms_n", "p99_n", "rms_pct", "p99_pct", "lag_ms"):
            assert math.isfinite(row[key])
        assert row["rms_pct"] > 0.0 and row["p99_n"] > 0.0
        assert set(row["alarms"]) == {"bearing", "traction", "steering", "all"}
    metrics = {t["metric"] for t in acc["targets"]}
    assert metrics == {"rms_pct", "p99_pct", "lag_ms", "recall", "precision", "delay_median_ms"}
    assert all(t["verdict"] in ("PASS", "MISS", "n/a") for t in acc["targets"])
    assert {o["mode"] for o in acc["oracle"]} == set(grid["modes"])


def test_throughput_sections_carry_raw_values_and_ratios(result: dict[str, Any]) -> None:
    sim = result["sections"]["simulation"]
    assert set(sim["one_corner"]) == {"passive", "active", "semi_active"}
    for r in sim["one_corner"].values():
        assert r["wall_s"] > 0.0 and r["sim_s_per_wall_s"] > 0.0
    for r in sim["batch"].values():
        assert r["speedup"] > 0.0
    assert set(sim["live_blocks"]) == {"passive", "active", "semi_active"}
    for r in sim["live_blocks"].values():
        assert r["block"] == 250 and r["cpu_percent_per_corner"] == pytest.approx(100.0 / r["sim_s_per_wall_s"])
    analysis = result["sections"]["analysis"]
    for bag, corners in ((analysis, 1), (analysis["vehicle"], 4)):
        assert bag["corners"] == corners and bag["samples"] == corners * round(bag["simulated_s"] * 1000)
        paths = bag["paths"]
        assert paths["mcap_raw_read"]["vs_mcap_raw_read"] == pytest.approx(1.0)
        assert paths["rz_analyze"]["samples_per_s"] > 0.0
    rows = [line for line in result["summary"] if line["section"] == "analysis" and line["verdict"]]
    assert [r["figure"] for r in rows] == ["rz analyze, 4 corners, vehicle streams, 5 s bag"]
    assert rows[0]["verdict"] == ("PASS" if rows[0]["ratio"] >= 10.0 else "MISS")


def test_latency_has_the_floor_and_the_graph_side_by_side(result: dict[str, Any]) -> None:
    lat = result["sections"]["latency"]
    for floor in (lat["floor"], lat["floor_vehicle"]):
        assert floor["one_hop"]["count"] > 0 and floor["two_hop"]["count"] > 0
    assert (lat["floor"]["joints"], lat["floor_vehicle"]["joints"]) == (1, 4)
    (graph,) = lat["graph"]
    assert graph["exit_status"] == 0 and graph["streams"] == "vehicle"
    assert graph["normal_reaction_two_hops"]["count"] > 0 and graph["observer_added"]["count"] > 0
    assert graph["p99_ratio_to_raw_two_hop"] > 0 and graph["wheel_loads_p99_ratio_to_raw_one_hop"] > 0
    assert graph["added_p99_ratio_to_raw_relay"] > 0
    assert graph["cpu_target_percent"] == 100.0  # processes; composed is held to 50 %
    assert graph["meets_cpu_target"] == (graph["cpu"]["total_percent"] <= 100.0)
    assert set(graph["cpu"]["cpu_percent"]) == {"rz_observer.vehicle_observer_node", "rz_monitor.vehicle_monitor_node",
                                                "sim_publisher.corner_sim", "rz_bag.recorder_node"}


def test_the_graph_section_counts_the_message_ends_and_the_cpu_of_each_process(result: dict[str, Any]) -> None:
    (run,) = result["sections"]["graph"]["runs"]
    assert (run["corners"], run["layout"], run["streams"], run["exit_status"]) == ("fl,fr,rl,rr", "processes",
                                                                                   "vehicle", 0)
    assert set(run["cpu"]) == {"rz_observer.vehicle_observer_node", "rz_monitor.vehicle_monitor_node",
                               "sim_publisher.corner_sim", "rz_bag.recorder_node"}
    assert run["subscribers"]["/joint_states"] >= 2  # the observer and the recorder, found on the live graph
    assert run["lost"] and run["message_ends_per_sample"] > 0.0  # rz graph's summary was read
    rows = {line["figure"]: line for line in result["summary"] if line["section"] == "graph"}
    ends = rows["4 corners, processes, vehicle streams: message ends per sample"]
    assert ends["verdict"] == ("PASS" if ends["value"] <= 8.0 else "MISS")
    cpu = rows["4 corners, processes, vehicle streams: CPU all nodes"]
    assert cpu["value"] == pytest.approx(100.0 * run["cpu_total"])
    assert cpu["verdict"] == ("PASS" if cpu["value"] <= 100.0 else "MISS")


def test_every_number_is_finite(result: dict[str, Any]) -> None:
    numbers = _numbers(result)
    assert numbers and all(math.isfinite(x) for x in numbers)
    assert all(line["verdict"] in ("", "PASS", "MISS", "n/a") for line in result["summary"])


def test_fusion_has_fused_and_not_fused_side_by_side(result: dict[str, Any]) -> None:
    fus = result["sections"]["fusion"]
    assert {(r["terrain_class"], r["mode"]) for r in fus["rows"]} >= {("D", "passive"), ("D", "active")}
    for r in fus["rows"]:
        assert r["fused_rms_n"] > 0.0 and r["not_fused_rms_n"] > 0.0
        assert r["ratio"] == pytest.approx(r["fused_rms_n"] / r["not_fused_rms_n"])
    assert {t["mode"] for t in fus["targets"]} == {"passive", "active"}
    assert fus["cpu"]["fused_us"] > 0.0 and fus["cpu"]["not_fused_us"] > 0.0
    assert {(f["terrain_class"], f["mode"]) for f in fus["flight"]} == {("G", "passive"), ("G", "active")}
    for f in fus["flight"]:
        shares = (f["fused_within"], f["travel_only_within"], f["flight_published"])
        assert all(x is None for x in shares) if f["flight_samples"] == 0 else all(0.0 <= x <= 1.0 for x in shares)
        # outside the fused 2 sigma: a share of the published in-flight samples, none when none was published
        assert (f["fused_outside_2_sigma"] is None) == (not f["flight_published"])
        assert 0.0 <= f["unpublished"] <= 1.0 and f["travel_max_m"] > 0.0 and f["flights"] <= f["flight_samples"]
    [passive] = [f for f in fus["flight"] if f["mode"] == "passive"]
    assert passive["flights"] > 0 and passive["fused_within"] is not None  # the quick drive does leave the ground
    # The active plant's flights again with the other actuator (the ideal beside a limited default, or the reverse).
    other = fus["flight_other_actuator"]
    assert [(f["terrain_class"], f["mode"]) for f in other["flight"]] == [("G", "active")]
    assert any("actuator" in line["figure"] for line in result["summary"] if line["section"] == "fusion")
    assert any(line["section"] == "fusion" and line["verdict"] in ("PASS", "MISS") for line in result["summary"])
