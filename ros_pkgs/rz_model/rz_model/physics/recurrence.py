"""Vectorised linear recurrences ``x[k+1] = A x[k] + u[k]``, shared by the dynamics and the estimators."""

from __future__ import annotations

import numpy as np

__all__ = ["LinearRecurrence"]

_CHUNK = 1 << 18  # samples x scenarios per block: bounds the complex temporaries to ~16 MB
_LOOP = 1024  # samples x scenarios up to which a run steps sample by sample instead of through lfilter


class LinearRecurrence:
    """Run ``x[k+1] = A x[k] + u[k]`` over long inputs at C speed.

    In Schur coordinates ``y = Q^H x`` (``A = Q T Q^H``, T upper triangular) the
    last coordinate is a scalar first-order recurrence and each one above it is
    driven by those below, so the whole run is ``n`` ``lfilter`` passes, back to
    front.  Unlike an eigenbasis this stays well conditioned for a defective A.  The state is
    first scaled by powers of two (``scipy.linalg.matrix_balance``), which is exact, so that
    components of very different magnitude (a travel in m beside a force rate in N/s) do not
    lose the small ones to the rounding of the large: for the observer's Kalman filter this
    takes the difference to a sample-by-sample loop from ~1e-7 to ~1e-13 of R_z.

    A short run (at most ``_LOOP`` samples x scenarios: the live simulator's 250-sample blocks)
    steps the same triangular recurrence sample by sample instead, which is as fast there and
    needs no ``scipy.signal`` (about 2 s of CPU to import); the two agree to rounding.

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
        scale = self._scale
        y = (np.asarray(x0, dtype=float) / scale) @ unitary.conj()
        if n * n_batch <= _LOOP:
            f = (np.asarray(forcing) / scale) @ unitary.conj()
            block = np.empty((n_batch, n, dim), dtype=complex)
            step = tri.T
            for k in range(n):
                block[:, k, :] = y
                y = y @ step + f[:, k, :]
            return (block @ unitary.T).real * scale, (y @ unitary.T).real * scale
        from scipy.signal import lfilter  # here, not at import: scipy.signal takes ~2 s to load

        chunk = max(4096, _CHUNK // n_batch)  # same temporaries whatever the batch size
        for start in range(0, n, chunk):
            stop = min(start + chunk, n)
            f = (forcing[:, start:stop, :] / scale) @ unitary.conj()
            block = np.empty((n_batch, stop - start, dim), dtype=complex)
            for i in range(dim - 1, -1, -1):
                drive = f[:, :, i]
                for j in range(i + 1, dim):
                    drive = drive + tri[i, j] * block[:, :, j]
                nxt, _ = lfilter([1.0], [1.0, -tri[i, i]], drive, axis=-1, zi=(tri[i, i] * y[:, i])[:, None])
                block[:, 0, i] = y[:, i]
                block[:, 1:, i] = nxt[:, :-1]
                y[:, i] = nxt[:, -1]
            states[:, start:stop, :] = (block @ unitary.T).real * scale
        return states, (y @ unitary.T).real * scale
