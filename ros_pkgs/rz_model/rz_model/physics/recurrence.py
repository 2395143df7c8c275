"""Vectorised linear recurrences ``x[k+1] = A x[k] + u[k]``, shared by the dynamics and the estimators.

:func:`first_order` is the scalar case ``y[k] = g x[k] + p y[k-1]`` (forgetting averages, likelihoods),
and :class:`LinearRecurrence` the matrix case, built from it.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

__all__ = ["LinearRecurrence", "first_order"]


_PASS = 1 << 17  # samples per ?tbtrs call: bounds each cached band to 2 (real) or 4 MB (complex)


@functools.lru_cache(maxsize=16)
def _band(pole: float | complex, n: int) -> np.ndarray:
    """LAPACK's lower band of the n x n system: the unit diagonal, then -pole below it (read only: the
    passes of a block, and the blocks of one length, share it)."""
    band = np.empty((2, n), dtype=type(pole), order="F")
    band[0] = 1.0
    band[1, :-1] = -pole
    band[1, -1] = 0.0
    band.flags.writeable = False
    return band


def first_order(pole: Any, x: np.ndarray, before: Any, gain: float = 1.0) -> np.ndarray:
    """``y[k] = gain * x[k] + pole * y[k-1]`` along axis 0 of ``x``, from ``y[-1] = before``.

    The same arithmetic, in the same order, as a loop over the samples (and as ``scipy.signal.lfilter([gain],
    [1, -pole], x, axis=0, zi=pole * before)``), so that a block and its samples one at a time agree to the
    bit, however the block is cut. It runs at C speed as the unit lower-bidiagonal system
    ``y[k] - pole y[k-1] = gain x[k]``, solved by LAPACK's banded triangular solve (``?tbtrs``, in
    scipy.linalg), and so needs no ``scipy.signal``, whose import costs about 0.8 s of CPU in every process
    that loads it.

    Args:
        pole: The pole p (real or complex), |p| < 1 for a forgetting average.
        x: The input, shape ``(N,)`` or ``(N, M)`` (M recurrences side by side).
        before: y[-1], a scalar or shape ``(M,)``.
        gain: The input's gain g.

    Returns:
        y, shaped as ``x``.
    """
    from scipy.linalg.lapack import dtbtrs, ztbtrs  # here, not at import: most nodes never run a block

    x = np.asarray(x)
    complex_ = np.iscomplexobj(x) or np.iscomplexobj(pole) or np.iscomplexobj(before)
    dtype = complex if complex_ else float
    n = x.shape[0]
    columns = x.reshape(n, int(np.prod(x.shape[1:], dtype=int)))
    solve = ztbtrs if complex_ else dtbtrs
    pieces, last = [], before
    for start in range(0, n, _PASS):
        stop = min(start + _PASS, n)
        rhs = np.empty((stop - start + 1, columns.shape[1]), dtype=dtype, order="F")  # y[start - 1], then g x
        rhs[0] = last
        rhs[1:] = columns[start:stop] if gain == 1.0 else gain * columns[start:stop]
        band = _band(complex(pole) if complex_ else float(pole), stop - start + 1)
        y, info = solve(band, rhs, uplo="L", diag="U", overwrite_b=1)
        if info != 0:
            raise ValueError(f"first_order: LAPACK ?tbtrs returned info {info}")
        pieces.append(y[1:])
        last = y[-1]
    out = pieces[0] if len(pieces) == 1 else np.concatenate(pieces) if pieces else columns.astype(dtype)
    return np.asarray(out).reshape(x.shape)


_CHUNK = 1 << 18  # samples x scenarios per block: bounds the complex temporaries to ~16 MB
# Samples x scenarios up to which a run steps sample by sample instead of through first_order: about 3 us a
# sample here, against about 0.45 ms for the vectorised passes of a 5-state run whatever its length.
_LOOP = 128


class LinearRecurrence:
    """Run ``x[k+1] = A x[k] + u[k]`` over long inputs at C speed.

    In Schur coordinates ``y = Q^H x`` (``A = Q T Q^H``, T upper triangular) the
    last coordinate is a scalar first-order recurrence and each one above it is
    driven by those below, so the whole run is ``n`` :func:`first_order` passes, back to
    front.  Unlike an eigenbasis this stays well conditioned for a defective A.  The state is
    first scaled by powers of two (``scipy.linalg.matrix_balance``), which is exact, so that
    components of very different magnitude (a travel in m beside a force rate in N/s) do not
    lose the small ones to the rounding of the large: for the observer's Kalman filter this
    takes the difference to a sample-by-sample loop from ~1e-7 to ~1e-13 of R_z.

    A short run (at most ``_LOOP`` samples x scenarios: the pieces of a switching plant between two
    switches) steps ``x[k+1] = A x[k] + u[k]`` sample by sample in real arithmetic instead, which is
    faster there; the two agree to rounding (about 1e-13 of the state).

    Args:
        matrix: The n x n transition matrix A.
    """

    def __init__(self, matrix: np.ndarray) -> None:
        from scipy.linalg import matrix_balance, schur  # here, not at import: most nodes never build one

        self.matrix = np.asarray(matrix, dtype=float)
        balanced, (self._scale, _) = matrix_balance(self.matrix, permute=False, separate=True)
        self._tri, self._unitary = schur(balanced.astype(complex), output="complex")

    def run(self, x0: np.ndarray, forcing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Iterate from ``x0`` under ``forcing``.

        Args:
            x0: Initial states, shape ``(B, n)``.
            forcing: u[k], shape ``(B, N, n)``.

        Returns:
            (states x[0..N-1] of shape ``(B, N, n)``, state x[N] of shape ``(B, n)``).
        """
        tri, unitary = self._tri, self._unitary
        n_batch, n, dim = forcing.shape
        states = np.empty((n_batch, n, dim))
        if n * n_batch <= _LOOP:
            x = np.array(x0, dtype=float)
            step = self.matrix.T
            for k in range(n):
                states[:, k, :] = x
                x = x @ step + forcing[:, k, :]
            return states, x
        scale = self._scale
        y = (np.asarray(x0, dtype=float) / scale) @ unitary.conj()
        chunk = max(4096, _CHUNK // n_batch)  # same temporaries whatever the batch size
        for start in range(0, n, chunk):
            stop = min(start + chunk, n)
            f = (forcing[:, start:stop, :] / scale) @ unitary.conj()
            block = np.empty((n_batch, stop - start, dim), dtype=complex)
            for i in range(dim - 1, -1, -1):
                drive = f[:, :, i]
                for j in range(i + 1, dim):
                    drive = drive + tri[i, j] * block[:, :, j]
                nxt = first_order(tri[i, i], drive.T, y[:, i]).T
                block[:, 0, i] = y[:, i]
                block[:, 1:, i] = nxt[:, :-1]
                y[:, i] = nxt[:, -1]
            states[:, start:stop, :] = (block @ unitary.T).real * scale
        return states, (y @ unitary.T).real * scale
