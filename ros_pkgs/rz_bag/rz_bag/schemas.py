"""Message definitions (``ros2msg`` text) and RIHS01 type hashes for MCAP schema records.

Definitions come from rosbags' ROS 2 Jazzy typestore (``generate_msgdef``: the root
definition, then each dependency after a line of 80 ``=`` and ``MSG: pkg/Type``). A type the
typestore lacks is parsed from the installed ``share/<pkg>/msg/<Type>.msg`` (dependencies
too) and added to this module's store.

Hashes come first from the installed ``share/<pkg>/msg/<Type>.json``, which rosidl generated
for the very types the publishers use, and only then from rosbags' ``hash_rihs01``. The two
disagree for fields declared ``char`` (rosidl stores .msg ``char`` as uint8, rosbags as
char), for example ``std_msgs/msg/Char``; they agree for the types this project records.

Results are cached; none of this imports rclpy.
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

from rz_bag.errors import BagError

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = ["ensure_type", "message_definition", "share_directories", "type_hash", "typestore"]

_TYPE_NAME = re.compile(r"^[A-Za-z][\w]*/msg/[A-Za-z][\w]*$")


@functools.cache
def typestore() -> Typestore:
    """Return this module's Jazzy typestore (types found in share/ are added to it)."""
    return get_typestore(Stores.ROS2_JAZZY)


def share_directories() -> list[Path]:
    """Return the ``share`` directories searched for .msg and .json files.

    Those of ``AMENT_PREFIX_PATH`` first (a sourced ROS install or workspace), then the one of
    the running Python prefix (where the PyPI wheels install them).
    """
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs = [Path(p) / "share" for p in [*prefixes, sys.prefix]]
    return list(dict.fromkeys(d for d in dirs if d.is_dir()))


@functools.cache
def message_definition(type_name: str) -> tuple[str, str]:
    """Return the ``ros2msg`` schema text and the RIHS01 hash of a message type.

    Args:
        type_name: For example ``sensor_msgs/msg/JointState``.

    Returns:
        ``(definition, "RIHS01_<64 hex>")``.

    Raises:
        BagError: The name is not ``pkg/msg/Type``, or the type (or one of its fields' types)
            is neither in the typestore nor installed under a share directory.
    """
    ensure_type(type_name)
    definition, _ = typestore().generate_msgdef(type_name, ros_version=2)
    return definition, type_hash(type_name)


@functools.cache
def type_hash(type_name: str) -> str:
    """Return the RIHS01 hash: the installed rosidl JSON's if present, else rosbags'."""
    _check_name(type_name)
    for json_file in _interface_files(type_name, ".json"):
        try:
            return str(json.loads(json_file.read_text(encoding="utf-8"))["type_hashes"][0]["hash_string"])
        except (OSError, ValueError, KeyError, IndexError, TypeError):
            continue
    ensure_type(type_name)
    return str(typestore().hash_rihs01(type_name))


def ensure_type(type_name: str) -> None:
    """Make sure :func:`typestore` knows ``type_name`` and every type its fields use.

    Types missing from the store are parsed from the installed share/<pkg>/msg/<Type>.msg.

    Raises:
        BagError: The name is not ``pkg/msg/Type``, or a type is neither in the store nor installed.
    """
    _check_name(type_name)
    store = typestore()
    pending = [type_name]
    while pending:
        name = pending.pop()
        if name in store.fielddefs:
            continue
        text = _read_msg(name)
        try:
            types = get_types_from_msg(text, name)
        except TypesysError as err:
            raise BagError(f"cannot parse the message definition of {name}: {err}") from err
        store.register(types)
        pending.extend(dep for dep in _nested_types(store, name) if dep not in store.fielddefs)


def _nested_types(store: Typestore, type_name: str) -> list[str]:
    names: list[str] = []
    for _, field_type in store.fielddefs[type_name][1]:
        kind: Nodetype
        detail: Any
        kind, detail = field_type
        while kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):  # (element type, size)
            (kind, detail), _ = detail
        if kind == Nodetype.NAME:
            names.append(detail)
    return names


def _read_msg(type_name: str) -> str:
    for msg_file in _interface_files(type_name, ".msg"):
        try:
            return msg_file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            continue
    searched = ", ".join(str(d) for d in share_directories()) or "(none)"
    raise BagError(
        f"unknown message type {type_name}: not in the rosbags Jazzy typestore and no "
        f"<share>/{type_name}.msg under {searched}"
    )


def _interface_files(type_name: str, suffix: str) -> list[Path]:
    package, _, name = type_name.split("/")
    candidates = [d / package / "msg" / f"{name}{suffix}" for d in share_directories()]
    return [c for c in candidates if c.is_file()]


def _check_name(type_name: str) -> None:
    if not _TYPE_NAME.match(type_name):
        raise BagError(f"message type must be 'pkg/msg/Type', got {type_name!r}")
