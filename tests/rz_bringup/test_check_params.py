"""rz check-params: a bad file is refused with the parameter named; a good one prints its static figures.

The figures are held against computations written here: R_z,s and the steering limit by hand,
the two natural frequencies from the closed-form roots of the two-mass corner's characteristic
equation, W_s and R_z^min from the monitor's interpolated boundary table at R_z,s (the static
figures solve the sinkage at R_z,s directly).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from cli_here import rz_here

from rz_model.config import scenario_from_parameters
from rz_model.monitoring.boundaries import BoundaryTable

pytestmark = pytest.mark.offline

RZ = str(Path(sys.executable).parent / "rz")
TEMPLATE = Path(__file__).resolve().parents[2] / "ros_pkgs" / "rz_bringup" / "config" / "vehicle_template.yaml"

GOOD = """\
/**:
  ros__parameters:
    rate_hz: 500.0
    corner:
      sprung_mass: 420.0
      unsprung_mass: 45.0
      suspension_stiffness: 30000.0
      suspension_damping: 2500.0
      tire_stiffness: 250000.0
      ground_stiffness: 1.0e+06
    tire: {diameter: 0.66, width: 0.205}
    soil: {name: dry_sand}
    peak_friction_default: 0.5
/rr/**:
  ros__parameters:
    corner:
      sprung_mass: 380.0
"""


def check(*args: str) -> subprocess.CompletedProcess[str]:
    """``rz check-params ARGS`` in this process (``test_the_console_script_exits_2_with_one_line`` runs the
    console script itself)."""
    return rz_here("check-params", *args)


def test_the_console_script_exits_2_with_one_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("/**:\n  ros__parameters:\n    corner:\n      sprung_mass: -3.0\n")
    done = subprocess.run([RZ, "check-params", str(path)], capture_output=True, text=True, timeout=120,
                          env=dict(os.environ))
    assert done.returncode == 2 and done.stdout == f"rz check-params: {path}\n"
    assert done.stderr == "rz: error: corner.sprung_mass must be in (0, 1e+06], got -3.0\n"


def figures(out: str) -> dict[str, dict[str, float]]:
    """Each corner's printed figures: label's first word(s) -> value."""
    result: dict[str, dict[str, float]] = {}
    corner = ""
    for line in out.splitlines():
        if m := re.match(r"^(fl|fr|rl|rr): ok", line):
            corner = m[1]
            result[corner] = {}
        elif m := re.match(r"^  (.+?)\s+(-?[0-9.e+-]+) (kN|Hz|-)", line):
            result[corner][m[1]] = float(m[2])
    return result


def test_good_file_prints_the_static_figures_of_each_corner(tmp_path: Path) -> None:
    path = tmp_path / "my_vehicle.yaml"
    path.write_text(GOOD)
    done = check(str(path), "--corner", "fl,rr")
    print(done.stdout)
    assert done.returncode == 0, done.stderr
    got = figures(done.stdout)
    assert set(got) == {"fl", "rr"}
    for corner, m_s in (("fl", 420.0), ("rr", 380.0)):
        m_u, k_s, k_t, k_g, g = 45.0, 30000.0, 250000.0, 1.0e6, 9.81
        static = (m_s + m_u) * g
        row = got[corner]
        assert row["R_z,s  static normal reaction (m_s + m_u) g"] == pytest.approx(static / 1e3, rel=1e-3)
        assert row["0.2 R_z,s steering limit"] == pytest.approx(0.2 * static / 1e3, rel=1e-3)
        # m_s m_u w^4 - (m_s (K_s + K_tg) + m_u K_s) w^2 + K_s K_tg = 0, K_tg = K_t K_g / (K_t + K_g) (eq 1)
        k_tg = k_t * k_g / (k_t + k_g)
        a, b, c = m_s * m_u, -(m_s * (k_s + k_tg) + m_u * k_s), k_s * k_tg
        roots = sorted(((-b - s * math.sqrt(b * b - 4 * a * c)) / (2 * a)) for s in (1, -1))
        body, hop = (math.sqrt(w2) / (2 * math.pi) for w2 in roots)
        assert row["body frequency"] == pytest.approx(body, rel=1e-3)
        assert row["wheel-hop frequency"] == pytest.approx(hop, rel=1e-3)
        scenario = scenario_from_parameters({"corner.sprung_mass": m_s, "corner.unsprung_mass": m_u,
                                             "corner.suspension_stiffness": k_s, "corner.tire_stiffness": k_t,
                                             "corner.ground_stiffness": k_g, "tire.diameter": 0.66,
                                             "tire.width": 0.205, "soil.name": "dry_sand"})
        table = BoundaryTable(scenario.corner, scenario.tire, scenario.soil, scenario.traction)
        w_s, r_min = table.at(static, 0.5)
        assert row["mu_px  peak friction behind R_z^min"] == 0.5
        assert row["W_s    bearing capacity at R_z,s"] == pytest.approx(w_s / 1e3, rel=5e-3)
        assert row["R_z^min traction limit at R_z,s"] == pytest.approx(r_min / 1e3, rel=5e-3)
    assert got["fl"]["body frequency"] < got["rr"]["body frequency"]  # the lighter rear body rides faster


def test_the_shipped_template_is_valid_for_every_corner() -> None:
    done = check(str(TEMPLATE))
    assert done.returncode == 0, done.stderr
    assert set(figures(done.stdout)) == {"fl", "fr", "rl", "rr"}
    assert "joint rr_suspension" in done.stdout


@pytest.mark.parametrize(("body", "message"), [
    ("/**:\n  ros__parameters:\n    corner:\n      sprung_mass: -3.0\n",
     "corner.sprung_mass must be in (0, 1e+06], got -3.0"),
    ("/**:\n  ros__parameters:\n    alarm:\n      latchh: true\n",
     "alarm.latchh must be a known parameter of alarm: "),
    ("/**:\n  ros__parameters:\n    corner:\n      sprung_mas: 400.0\n",
     "corner.sprung_mas must be a known parameter of corner: "),
    ("/**:\n  ros__parameters:\n    rate_hz: 40.0\n    margins_rate_hz: 50.0\n",
     "margins_rate_hz must be in (0, rate_hz = 40], got 50.0"),
    ("/**:\n  ros__parameters:\n    suspension: {mode: hydraulic}\n",
     "suspension.mode must be one of passive, semi_active, active, got 'hydraulic'"),
    ("/front/**:\n  ros__parameters:\n    rate_hz: 500.0\n",
     "bad.yaml: section must be one of /**, /fl/**, /fr/**, /rl/**, /rr/**, got '/front/**'"),
    ("/**:\n  ros__parameters:\n    travel_topic: 'shock travel'\n",
     "travel_topic must be a ROS topic name, absolute or relative to /<corner>, got 'shock travel'"),
    ("/**:\n  ros__parameters:\n    rate_hz: .nan\n", "rate_hz must be in [1, 100000], got nan"),
    ("/**:\n  ros__parameters:\n    balance: {window: 0.1}\n", "balance.window must be in [0.5, 600], got 0.1"),
    ("/**:\n  ros__parameters:\n    balance: {windw: 2.0}\n", "balance.windw must be a known parameter of balance: "),
    ("/**:\n  ros__parameters:\n    fusion: {enable: true}\n", "fusion.enable must be a known parameter of fusion: "),
    ("/**:\n  ros__parameters:\n    fusion: {enabled: true, hold: 5.0}\n", "fusion.hold must be in [0, 1], got 5.0"),
    # Names no node declares (asked of the nodes): rcl would read them and every node ignore them.
    ("/**:\n  ros__parameters:\n    travel_topc: /driver/fl\n",
     "travel_topc must be a parameter of the observer, monitor or load balance (no node reads it)"),
    ("/fl/**:\n  ros__parameters:\n    joint_nme: fl_shock\n",
     "joint_nme must be a parameter of the observer, monitor or load balance (no node reads it)"),
    ("/**:\n  ros__parameters:\n    sensor: {bias: 0.002}\n",  # a simulator's parameter: no vehicle node has it
     "sensor.bias must be a parameter of the observer, monitor or load balance (no node reads it)"),
])
def test_a_bad_file_is_refused_with_the_parameter_named(tmp_path: Path, body: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(body)
    done = check(str(path))
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert done.stderr.startswith("rz: error: ") and message in done.stderr, done.stderr
    assert "R_z,s" not in done.stdout  # no figures for a refused file


def test_a_bad_corner_only_fails_that_corner(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("/**:\n  ros__parameters: {rate_hz: 500.0}\n/rl/**:\n  ros__parameters:\n"
                    "    corner: {unsprung_mass: 0.0}\n")
    assert check(str(path), "--corner", "fl").returncode == 0
    done = check(str(path), "--corner", "rl")
    assert done.returncode == 2 and "corner.unsprung_mass must be in (0, 100000], got 0.0" in done.stderr
    assert check(str(path), "--corner", "xx").stderr.startswith("rz: error: --corner must be")
