"""LinearRecurrence: a short run (stepped sample by sample) and a long one (first_order passes) give the same
states; first_order is a plain loop's arithmetic, to the bit, in one block or many."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from rz_model.physics.recurrence import LinearRecurrence, first_order

pytestmark = pytest.mark.offline


@pytest.mark.parametrize("samples", [1, 64, 65, 250, 1024, 5000])  # a batch of 2: 64 is the last stepped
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


def _loop(pole: complex, x: np.ndarray, before: np.ndarray, gain: float) -> np.ndarray:
    """The oracle: y[k] = gain x[k] + pole y[k-1], one sample at a time, in plain Python numbers."""
    out, y = [], before.tolist() if np.ndim(before) else before
    for row in x.tolist():
        if isinstance(row, list):
            y = [gain * v + pole * w for v, w in zip(row, y, strict=True)]
        else:
            y = gain * row + pole * y
        out.append(y)
    return np.array(out)


@pytest.mark.parametrize("kind", ["real", "gain", "complex", "columns"])
def test_first_order_is_a_plain_loop_to_the_bit_whatever_the_blocks(kind: str) -> None:
    rng = np.random.default_rng(3)
    n = 3000
    pole: complex = 0.9993
    gain = 1.0 - pole if kind == "gain" else 1.0
    x: np.ndarray = rng.normal(size=n) * 1e4
    before: object = 12.5
    if kind == "complex":
        pole = 0.995 * np.exp(0.2j)
        x = x + 1j * rng.normal(size=n)
        before = 0.5 - 2.0j
    if kind == "columns":
        x = rng.normal(size=(n, 5))
        before = rng.normal(size=5)
    want = _loop(pole, x, np.asarray(before), gain)
    assert np.array_equal(first_order(pole, x, before, gain), want)
    cut = [0, 1, 2, 250, 251, 1999, n]  # blocks of 1, 1, 248, 1, 1748 and 1001 samples, each from the last one's end
    y, parts = before, []
    for start, stop in itertools.pairwise(cut):
        part = first_order(pole, x[start:stop], y, gain)
        parts.append(part)
        y = part[-1]
    assert np.array_equal(np.concatenate(parts), want)
    assert first_order(pole, x[:0], before, gain).shape == x[:0].shape


def test_first_order_over_more_samples_than_one_lapack_pass() -> None:
    x = np.random.default_rng(5).normal(size=(300_000, 2))  # three passes of 2**17 samples
    assert np.array_equal(first_order(0.99, x, np.array([1.0, -1.0]), 0.01), _loop(0.99, x, np.array([1.0, -1.0]),
                                                                                   0.01))
