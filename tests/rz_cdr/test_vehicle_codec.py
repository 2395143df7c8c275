"""The vehicle messages' CDR against two oracles, for 1 to 8 corners.

* rosbags' serializer (it zeroes its padding; the types registered from the installed .msg files
  by rosbags' own parser) must give exactly our bytes;
* rclpy's ``deserialize_message`` must read our bytes back to the message we meant. (rclpy's own
  bytes are not comparable as a whole: Fast CDR leaves its padding uninitialised; see test_codec.py.)
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from rz_cdr.codec import CdrError, decode_joint_state
from rz_cdr.vehicle import (
    WheelLoadsDecoder,
    decode_wheel_friction,
    decode_wheel_loads,
    decode_wheel_margins,
    joint_states_encoder,
    wheel_friction_encoder,
    wheel_loads_encoder,
    wheel_margins_encoder,
)

pytestmark = pytest.mark.offline


def _store() -> Any:
    store = get_typestore(Stores.ROS2_JAZZY)
    share = Path(sys.prefix) / "share" / "rz_interfaces" / "msg"
    for name in ("WheelLoads", "WheelMargins", "WheelFriction"):
        store.register(get_types_from_msg((share / f"{name}.msg").read_text(), f"rz_interfaces/msg/{name}"))
    return store


STORE = _store()

_names = st.lists(st.text(alphabet="abcdefghijklmnopqrstuvwxyz_0123456789", min_size=1, max_size=12),
                  min_size=1, max_size=8, unique=True)
_frames = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", max_size=11)
_stamps = st.tuples(st.integers(0, 2**31 - 1), st.integers(0, 999_999_999))


def _floats(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.normal(0.0, 1e4, n)


@settings(max_examples=60, deadline=None)
@given(_names, _frames, _stamps, st.integers(0, 2**32 - 1))
def test_wheel_loads_bytes_equal_rosbags(corners: list[str], frame: str, stamp: tuple[int, int], seed: int) -> None:
    from rclpy.serialization import deserialize_message
    from rz_interfaces.msg import WheelLoads

    rng = np.random.default_rng(seed)
    n = len(corners)
    r_z, sigma, state = _floats(rng, n), np.abs(_floats(rng, n)), rng.integers(0, 64, n).astype(np.uint8)
    data = wheel_loads_encoder(frame, corners)(*stamp, r_z, sigma, state)
    t = STORE.types
    theirs = t["rz_interfaces/msg/WheelLoads"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1]),
                                        frame_id=frame),
        corner=corners, normal_reaction=r_z, sigma=sigma, state=state)
    assert data == bytes(STORE.serialize_cdr(theirs, "rz_interfaces/msg/WheelLoads"))
    back = deserialize_message(data, WheelLoads)
    assert (back.header.stamp.sec, back.header.stamp.nanosec, back.header.frame_id) == (*stamp, frame)
    assert list(back.corner) == corners and list(back.normal_reaction) == r_z.tolist()
    assert list(back.sigma) == sigma.tolist() and list(back.state) == state.tolist()
    sec, nanosec, got_corners, got_r, got_sigma, got_state = decode_wheel_loads(data)
    assert (sec, nanosec, got_corners) == (*stamp, corners)
    assert got_r.tolist() == r_z.tolist() and got_sigma.tolist() == sigma.tolist()
    assert got_state.tolist() == state.tolist()


@settings(max_examples=60, deadline=None)
@given(_names, _frames, _stamps, st.integers(0, 2**32 - 1))
def test_wheel_margins_bytes_equal_rosbags(corners: list[str], frame: str, stamp: tuple[int, int], seed: int) -> None:
    from rclpy.serialization import deserialize_message
    from rz_interfaces.msg import WheelMargins

    rng = np.random.default_rng(seed)
    n = len(corners)
    valid = rng.integers(0, 2, n).astype(bool)
    margins, limits = rng.normal(0, 1e3, (3, n)), rng.normal(0, 1e3, (3, n))
    data = wheel_margins_encoder(frame, corners)(*stamp, valid, margins, limits)
    t = STORE.types
    fields = dict(zip(["bearing_margin", "traction_margin", "steering_margin", "bearing_capacity", "traction_limit",
                       "steering_limit"], [*margins, *limits], strict=True))
    theirs = t["rz_interfaces/msg/WheelMargins"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1]),
                                        frame_id=frame),
        corner=corners, valid=valid, **fields)
    assert data == bytes(STORE.serialize_cdr(theirs, "rz_interfaces/msg/WheelMargins"))
    back = deserialize_message(data, WheelMargins)
    assert list(back.corner) == corners and list(back.valid) == valid.tolist()
    assert list(back.steering_limit) == limits[2].tolist() and list(back.bearing_margin) == margins[0].tolist()
    sec, nanosec, got_corners, got_valid, got_margins, got_limits = decode_wheel_margins(data)
    assert (sec, nanosec, got_corners, got_valid.tolist()) == (*stamp, corners, valid.tolist())
    assert got_margins.tolist() == margins.tolist() and got_limits.tolist() == limits.tolist()


@settings(max_examples=40, deadline=None)
@given(_names, _frames, _stamps, st.integers(0, 2**32 - 1))
def test_wheel_friction_bytes_equal_rosbags(corners: list[str], frame: str, stamp: tuple[int, int], seed: int) -> None:
    from rclpy.serialization import deserialize_message
    from rz_interfaces.msg import WheelFriction

    rng = np.random.default_rng(seed)
    rows = rng.uniform(0.0, 1.0, (3, len(corners)))
    data = wheel_friction_encoder(frame, corners)(*stamp, *rows)
    t = STORE.types
    theirs = t["rz_interfaces/msg/WheelFriction"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1]),
                                        frame_id=frame),
        corner=corners, minimum=rows[0], mean=rows[1], maximum=rows[2])
    assert data == bytes(STORE.serialize_cdr(theirs, "rz_interfaces/msg/WheelFriction"))
    back = deserialize_message(data, WheelFriction)
    assert list(back.corner) == corners and list(back.maximum) == rows[2].tolist()
    sec, nanosec, got_corners, *got = decode_wheel_friction(data)
    assert (sec, nanosec, got_corners) == (*stamp, corners) and [g.tolist() for g in got] == rows.tolist()


@settings(max_examples=60, deadline=None)
@given(_names, _stamps, st.booleans(), st.booleans(), st.integers(0, 2**32 - 1))
def test_joint_states_bytes_equal_rosbags(names: list[str], stamp: tuple[int, int], with_effort: bool,
                                         with_velocity: bool, seed: int) -> None:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    rng = np.random.default_rng(seed)
    position, effort = _floats(rng, len(names)).tolist(), _floats(rng, len(names)).tolist()
    velocity = _floats(rng, len(names)).tolist()
    data = joint_states_encoder("", names, with_effort, with_velocity)(*stamp, position, effort, velocity)
    want_velocity = velocity if with_velocity else []
    t = STORE.types
    theirs = t["sensor_msgs/msg/JointState"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1]),
                                        frame_id=""),
        name=names, position=np.array(position), velocity=np.array(want_velocity, dtype=float),
        effort=np.array(effort if with_effort else [], dtype=float))
    assert data == bytes(STORE.serialize_cdr(theirs, "sensor_msgs/msg/JointState"))
    back = deserialize_message(data, JointState)
    assert list(back.name) == names and list(back.position) == position
    assert list(back.velocity) == want_velocity and list(back.effort) == (effort if with_effort else [])
    assert decode_joint_state(data) == (*stamp, names, position, want_velocity, effort if with_effort else [])


def test_truncated_or_foreign_bytes_are_refused() -> None:
    data = wheel_loads_encoder("base_link", ["fl", "fr"])(1, 2, np.ones(2), np.ones(2), np.ones(2, dtype=np.uint8))
    for cut in (3, 12, 20, len(data) - 1):
        with pytest.raises(CdrError):
            decode_wheel_loads(data[:cut])
    with pytest.raises(CdrError):
        decode_wheel_margins(data)
    bad_stamp = wheel_loads_encoder("base_link", ["fl"])(1, 1_000_000_000, np.ones(1), np.ones(1),
                                                         np.ones(1, dtype=np.uint8))
    with pytest.raises(CdrError, match="nanosec"):
        decode_wheel_loads(bad_stamp)


def _outcome(decode: Any, data: bytes) -> Any:
    """What ``decode`` gives for ``data``, with arrays as lists of their bits; or the error's type."""
    try:
        sec, nanosec, corners, r_z, sigma, state = decode(data)
    except CdrError as err:
        return type(err)
    return (sec, nanosec, corners, r_z.tobytes(), sigma.tobytes(), state.dtype.str, state.tolist())


def test_a_stream_decoder_gives_what_decode_wheel_loads_gives_message_by_message() -> None:
    """Same layouts with new stamps and values, other frames and corners (some of the same length: only the
    names differ), truncations, a flipped header, and a nanosec out of range at a known layout."""
    rng = np.random.default_rng(5)
    stream: list[bytes] = []
    for frame, corners in (("base_link", ["fl", "fr", "rl", "rr"]), ("base_link", ["fl", "fr", "rl", "rx"]),
                           ("base_lynx", ["fl", "fr", "rl", "rx"]), ("b", ["fl"]), ("base_link", ["fl", "frr"]),
                           ("base_link", ["fl", "fr", "rl", "rr"])):
        encode = wheel_loads_encoder(frame, corners)
        n = len(corners)
        for k in range(6):
            state = rng.integers(0, 64, n).astype(np.uint8)
            data = encode(k, 1000 * k, _floats(rng, n), np.abs(_floats(rng, n)), state)
            stream += [data, data[:-1], b"\x00\x00" + data[2:]]
        stream.append(encode(1, 1_000_000_000, np.ones(n), np.ones(n), np.ones(n, dtype=np.uint8)))
    decoder = WheelLoadsDecoder()
    for data in stream:
        assert _outcome(decoder, data) == _outcome(decode_wheel_loads, data)
    assert decoder.fast_reads >= 6 * 5  # the fixed-offset path did serve the repeated layouts
