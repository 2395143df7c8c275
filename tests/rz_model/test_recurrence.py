"""LinearRecurrence: a short run (stepped sample by sample) and a long one (first_order passes) give the same states."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.physics.recurrence import LinearRecurrence, first_order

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


@pytest.mark.parametrize("pole", [0.9999, 0.5, -0.3, 0.3 + 0.6j])
def test_first_order_is_the_loop_and_lfilter_to_the_bit_or_rounding(pole: complex) -> None:
    """scipy.signal's lfilter is the independent oracle (imported here only, as no node imports it)."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(3)
    x = rng.normal(size=(500, 3)) * 1e4
    previous = rng.normal(size=3)
    y = first_order(x, pole, previous)
    loop, last = np.empty_like(y), previous.astype(y.dtype)
    for k in range(x.shape[0]):
        last = x[k] + pole * last
        loop[k] = last
    oracle = lfilter([1.0], [1.0, -pole], x, axis=0, zi=(pole * previous)[None, :])[0]
    if isinstance(pole, complex):  # complex products: LAPACK and numpy may round differently
        assert np.abs(y - loop).max() <= 1e-14 * np.abs(loop).max()
        assert np.abs(y - oracle).max() <= 1e-14 * np.abs(oracle).max()
    else:
        assert np.array_equal(y, loop) and np.array_equal(y, oracle)
    assert np.array_equal(first_order(x[:, 1], pole, previous[1]), y[:, 1])  # one column as a vector
    assert first_order(np.zeros((0, 3)), pole, previous).shape == (0, 3)
    x[100, 0] = np.nan  # propagates from its sample on, as in the loop
    z = first_order(x, pole, previous)
    assert np.isfinite(z[:100, 0]).all() and np.isnan(z[100:, 0]).all() and np.isfinite(z[:, 1]).all()
