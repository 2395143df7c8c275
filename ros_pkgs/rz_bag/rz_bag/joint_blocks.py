"""JointState messages as blocks: runs that share their joint names and array lengths, in arrays.

A corner's travel, or a vehicle's ``/joint_states`` with its joints in a fixed order, has
messages that differ only in their stamps and values: :func:`uniform_joint_states` reads all of
them at once from a byte matrix. Anything else is decoded message by message
(:func:`grouped_joint_states`), and a message that does not decode stays in its place as an
:class:`Undecodable`, as the live observer refuses it and goes on.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rz_cdr.codec import CdrError, decode_joint_state, joint_state_layout
from rz_cdr.matrix import doubles, stamp_parts

__all__ = ["JointStates", "Undecodable", "grouped_joint_states", "uniform_joint_states"]


class JointStates(NamedTuple):
    """Consecutive JointState messages of one topic that share their names and array lengths."""

    sec: np.ndarray  # int64, shape (N,)
    nanosec: np.ndarray  # int64, shape (N,)
    names: tuple[str, ...]
    position: np.ndarray  # shape (N, P)
    effort: np.ndarray  # shape (N, E)


class Undecodable(NamedTuple):
    """A message of a JointState topic that does not decode as one."""

    reason: str


def uniform_joint_states(matrix: np.ndarray) -> JointStates | None:
    """All rows as one block, if every byte but the stamp, the position and the effort is the same; else None."""
    first = bytes(matrix[0])
    try:
        layout = joint_state_layout(first)
    except CdrError:
        return None
    n_position, n_velocity, n_effort = layout.counts
    if n_position < 1:
        return None
    length, pos = layout.length, layout.position
    eff = layout.effort if n_effort else None
    # The values that may differ: the stamp, and the position, velocity (ros2_control sends it) and effort arrays.
    varying = [(4, 12), (pos, pos + 8 * n_position)]
    varying += [(layout.velocity, layout.velocity + 8 * n_velocity)] if n_velocity else []
    varying += [(eff, eff + 8 * n_effort)] if eff is not None else []
    starts, ends = [0] + [b for _, b in varying], [a for a, _ in varying] + [length]
    for a, b in zip(starts, ends, strict=True):
        if not (matrix[:, a:b] == matrix[0, a:b]).all():
            return None
    count = matrix.shape[0]
    sec, nanosec = stamp_parts(matrix)
    position = doubles(matrix, pos, n_position)
    effort = doubles(matrix, eff, n_effort) if eff is not None else np.zeros((count, 0))
    return JointStates(sec, nanosec, layout.names, position, effort)


def _one_block(rows: list[tuple[int, int, list[float], list[float]]], names: tuple[str, ...]) -> JointStates:
    """Decoded rows of one name set as one block."""
    sec, nanosec, position, effort = zip(*rows, strict=True)
    count = len(rows)
    return JointStates(np.array(sec, dtype=np.int64), np.array(nanosec, dtype=np.int64), names,
                       np.array(position, dtype=float).reshape(count, len(position[0])),
                       np.array(effort, dtype=float).reshape(count, len(effort[0])))


def grouped_joint_states(datas: list[bytes]) -> list[JointStates | Undecodable]:
    """Message by message: runs of equal names and lengths become blocks; what does not decode is named."""
    out: list[JointStates | Undecodable] = []
    rows: list[tuple[int, int, list[float], list[float]]] = []
    key: tuple[tuple[str, ...], int, int] | None = None
    for data in datas:
        try:
            sec, nanosec, names, position, _, effort = decode_joint_state(data)
        except CdrError as err:
            if rows:
                out.append(_one_block(rows, key[0]))  # type: ignore[index]
            rows, key = [], None
            out.append(Undecodable(str(err)))
            continue
        this = (tuple(names), len(position), len(effort))
        if this != key and rows:
            out.append(_one_block(rows, key[0]))  # type: ignore[index]
            rows = []
        key = this
        rows.append((sec, nanosec, position, effort))
    if rows:
        out.append(_one_block(rows, key[0]))  # type: ignore[index]
    return out
