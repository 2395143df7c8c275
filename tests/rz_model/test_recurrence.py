"""LinearRecurrence: a short run (stepped sample by sample) and a long one (lfilter) give the same states."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.physics.recurrence import LinearRecurrence

pytestmark = pytest.mark.offline


@pytest.mark.parametrize("samples", [1, 250, 1024, 5000])
def test_every_length_equals_a_plain_loop(samples: int) -> None:
    rng = np.random.default_rng(7)
    a = np.array([[0.99, 0.01, 0.0, 0.0], [-0.2, 0.97, 0.03, 0.0], [0.0, 0.0, 0.5, 0.2], [0.0, 0.0, -0.3, 0.6]])
    forcing = rng.normal(size=(2, samples, 4)) * np.array([1e-3, 1.0, 1e3, 1e-2])  # very different magnitudes
    x0 = rng.normal(size=(2, 4))
    states, last = LinearRecurrence(a).run(x0, forcing)
    x = x0.copy()
    worst = 0.0
    for k in range(samples):  # the oracle: x[k+1] = A x[k] + u[k], one sample at a time
        worst = max(worst, float(np.abs(states[:, k] - x).max() / np.abs(x).max()))
        x = x @ a.T + forcing[:, k]
    worst = max(worst, float(np.abs(last - x).max() / np.abs(x).max()))
    assert worst < 1e-12  # of the largest component: rounding only
