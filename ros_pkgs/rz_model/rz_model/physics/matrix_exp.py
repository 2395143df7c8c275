"""The one matrix exponential of the physics: every exact discretisation and every switch goes through it."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["expm"]


def expm(a: np.ndarray) -> np.ndarray:
    """exp(a) of a small matrix by scaling and squaring of a degree-16 Taylor polynomial.

    Used inside a sample interval, where it runs per switch: scipy's ``expm`` goes through
    LAPACK, whose threads stall for milliseconds on a loaded machine, while these 9 x 9
    products do not.  With ``||a / 2^s||_1 <= 1/2`` the truncation error is below
    0.5^17 / 17! ~ 2e-20 (Moler and Van Loan, "Nineteen dubious ways", method 3).
    """
    norm = float(np.abs(a).sum(axis=0).max())
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    scaled = a / 2.0**squarings
    term = np.eye(a.shape[0])
    out = term.copy()
    for k in range(1, 17):
        term = term @ scaled / k
        out += term
    for _ in range(squarings):
        out = out @ out
    return out
