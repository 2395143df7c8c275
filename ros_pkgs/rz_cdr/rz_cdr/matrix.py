"""Serialized messages of one layout as a byte matrix (a row per message): their fields, a column at a time.

A bag's topic whose messages all have one length is read as an ``(N, length)`` uint8 matrix
(``rz_bag.columns.chunk_matrices``); these read the header stamp and the float64 fields of every row at
once. Offsets count from the start of a row, the 4-byte encapsulation header included.
"""

from __future__ import annotations

import numpy as np

from rz_cdr.codec import JointStateLayout

__all__ = ["doubles", "header_stamps", "joint_state_spans", "stamp_parts"]


def stamp_parts(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every row's ``header.stamp``: (sec, nanosec), int64."""
    sec = matrix[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nanosec = matrix[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    return sec, nanosec


def header_stamps(matrix: np.ndarray) -> np.ndarray:
    """Every row's ``header.stamp`` [ns], int64."""
    sec, nanosec = stamp_parts(matrix)
    stamps: np.ndarray = sec * 1_000_000_000 + nanosec
    return stamps


def doubles(matrix: np.ndarray, offset: int, count: int = 1) -> np.ndarray:
    """``count`` little-endian float64 of every row from byte ``offset``: shape ``(N, count)``."""
    return matrix[:, offset:offset + 8 * count].copy().view("<f8")


def joint_state_spans(layout: JointStateLayout) -> list[slice]:
    """The bytes of a JointState that fix its layout: the frame, the names and the three counts (the stamp and the
    values aside). Rows equal there share ``layout``."""
    return [slice(12, layout.count_offsets[0] + 4), *(slice(o, o + 4) for o in layout.count_offsets[1:])]
