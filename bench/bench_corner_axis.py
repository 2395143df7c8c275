"""Whether the corners should be an array axis of the Kalman bank's live step: the cost of each, side by side.

The adaptive estimator's live step (:meth:`rz_model.estimation.kalman_bank.KalmanBank.step`) is plain-float
Python per corner: one stacked matrix product, then the members' likelihoods, weights, mixture and flight test in
floats.  The alternative steps every corner of a sample in one call, as numpy operations over an array of shape
(corners, members).  This measures, in one run, for 1, 4 and 8 corners:

* ``per_corner_us``: the library's bank step, called once per corner (what ``VehicleObserver`` does);
* ``array_floor_us``: the fewest numpy operations that arithmetic needs over the corner axis (one batched matrix
  product, the likelihood updates, the weights, the mixture and the flight test), with the bank's shapes
  (7 members of 4 states, a 2-state flight filter) and stand-in numbers (the cost of an operation does not
  depend on them), and none of the bookkeeping a real implementation adds (restarts, fresh rows, a subset
  of corners refused).  It is a lower bound on what an array step costs.

Each numpy call costs about 1 us on small arrays whatever their size, so the array step costs nearly the same
at 1 and at 8 corners, and the per-corner step grows with the corners.  Usage:
``python -m bench.bench_corner_axis [samples]``.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

from rz_bringup.blas import one_blas_thread
from rz_model.estimation.kalman_bank import KalmanBank
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionMode

CORNERS = (1, 4, 8)
MEMBERS = 7
RATE_HZ = 1000.0


def _bank() -> KalmanBank:
    """The default observer's own bank (active, 1 kHz): 7 filters of [L, L', F, F'] and a flight filter."""
    bank = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), RATE_HZ).bank
    assert bank is not None  # the default estimator is the adaptive bank
    return bank


def _per_corner(corners: int, z: list[list[float]]) -> float:
    banks = [_bank() for _ in range(corners)]
    for row in z[:500]:
        for bank, zc in zip(banks, row, strict=True):
            bank.step(zc, 0.0)
    start = time.perf_counter()
    for row in z[500:]:
        for bank, zc in zip(banks, row, strict=True):
            bank.step(zc, 0.0)
    return (time.perf_counter() - start) / (len(z) - 500)


def _array_floor(corners: int, z: np.ndarray) -> float:
    m, n = MEMBERS, 4 * MEMBERS + 2  # members, stacked states
    rows = n + m + 2 * m + 1  # new states, components, members' scaled innovations twice, the flight's
    rng = np.random.default_rng(0)
    matrix = rng.normal(0.0, 0.1, (corners, rows, n + 3))
    v = np.zeros((corners, n + 3))
    v[:, n + 2] = 1.0
    ll = np.zeros((corners, 2 * m + 1))  # long and short windows, and the flight's
    lam = np.full((corners, 2 * m + 1), 0.99)
    half_log_s = rng.normal(0.0, 1.0, (corners, 2 * m + 1))
    var = rng.random((corners, m))
    value, u = np.zeros(corners), np.zeros(corners)

    def step(zk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v[:, n + 1] = zk
        y = np.matmul(matrix, v[:, :, None])[:, :, 0]
        v[:, :n] = y[:, :n]
        v[:, n] = u
        comps, scaled = y[:, n:n + m], y[:, n + m:]
        new = lam * ll - scaled * scaled - half_log_s
        ll[:] = new
        long = new[:, :m]
        top = long.max(axis=1, keepdims=True)
        w = np.exp(long - top)
        total = w.sum(axis=1)
        mean = (w * comps).sum(axis=1) / total
        d = comps - mean[:, None]
        variance = (w * (var + d * d)).sum(axis=1) / total
        contact = new[:, m:2 * m] + long
        top2 = contact.max(axis=1, keepdims=True)
        contact_ll = top2[:, 0] + np.log(np.exp(contact - top2).sum(axis=1)) - top[:, 0] - np.log(total)
        p = 0.5 * (1.0 + np.tanh(np.minimum(np.maximum(0.5 * (new[:, 2 * m] - contact_ll), -350.0), 350.0)))
        out = mean + p * (value - mean)
        dm, dv = mean - out, value - out
        return out, (1.0 - p) * (variance + dm * dm) + p * dv * dv

    for zk in z[:500]:
        step(zk)
    start = time.perf_counter()
    for zk in z[500:]:
        step(zk)
    return (time.perf_counter() - start) / (len(z) - 500)


def run(samples: int = 5000) -> dict[str, Any]:
    """Per sample of the vehicle, in us: the per-corner bank steps and the array floor, at each corner count."""
    one_blas_thread()
    out: dict[str, Any] = {}
    for corners in CORNERS:
        z = np.random.default_rng(corners).normal(0.0, 1e-3, (samples + 500, corners))
        scalar, floor = _per_corner(corners, z.tolist()), _array_floor(corners, z)
        out[str(corners)] = {"per_corner_us": 1e6 * scalar, "array_floor_us": 1e6 * floor}
        print(f"{corners} corner(s): per-corner bank steps {1e6 * scalar:6.1f} us per sample, "
              f"array floor {1e6 * floor:6.1f} us ({floor / scalar:.2f}x)")
    return out


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else 5000)
