"""The observer with fusion.enabled and no accelerometer: the travel alone, every sample, and a warning.

The fused case (corner_sim's accelerometer recorded and fused) is
``tests/rz_bringup/test_graph.py::test_accelerometer_is_recorded_and_fused_when_enabled``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from graph_helpers import COMPOSED, lockstep_graph

from rz_bag.series import load_series
from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction

pytestmark = pytest.mark.graph

R_ZS = static_normal_reaction(CornerParams())
STATUS = "observer: accelerometer input"


def test_without_the_accelerometer_the_travel_alone_and_a_warning(tmp_path: Path) -> None:
    bag = tmp_path / "drive"
    params = tmp_path / "fusion.yaml"
    params.write_text("/**:\n  ros__parameters:\n    fusion: {enabled: true}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "6", "--terrain-class", "D", "--bag", str(bag),
                          "--params", str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    series, events = load_series(bag, ["/fl/normal_reaction", "/fl/ground_truth/normal_reaction", "/diagnostics"])
    est, truth = series["/fl/normal_reaction"], series["/fl/ground_truth/normal_reaction"]
    assert all(math.isfinite(v) for v in est.values[:, 0])
    _, i, j = np.intersect1d(est.stamps_ns, truth.stamps_ns, return_indices=True)
    late = est.stamps_ns[i] >= truth.stamps_ns[0] + 1_000_000_000
    err = (est.values[i, 0] - truth.values[j, 0])[late]
    print(f"travel-alone R_z RMS {np.sqrt(np.mean(err**2)):.1f} N over {late.sum()} samples")
    assert late.sum() == truth.count - 1000  # still estimating, every sample after the first second
    assert np.sqrt(np.mean(err**2)) < 0.04 * R_ZS
    warned = [e for e in events if e.name == STATUS and e.hardware_id == "fl" and e.level == 1]
    assert warned and "estimating from the travel alone" in warned[0].message
