"""Schema text and RIHS01 hashes, checked against what the installed wheels ship."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from rz_bag.errors import BagError
from rz_bag.schemas import message_definition, type_hash

pytestmark = pytest.mark.offline

TYPES = ["sensor_msgs/msg/JointState", "geometry_msgs/msg/WrenchStamped", "diagnostic_msgs/msg/DiagnosticArray"]
DELIMITER = "\n" + "=" * 80 + "\n"


def installed_hash(type_name: str) -> str:
    package, _, name = type_name.split("/")
    data = json.loads((Path(sys.prefix) / "share" / package / "msg" / f"{name}.json").read_text())
    return str(data["type_hashes"][0]["hash_string"])


@pytest.mark.parametrize("type_name", TYPES)
def test_hash_equals_the_installed_rosidl_hash(type_name: str) -> None:
    assert message_definition(type_name)[1] == installed_hash(type_name)


def test_joint_state_definition_layout() -> None:
    text, _ = message_definition("sensor_msgs/msg/JointState")
    root, *deps = text.split(DELIMITER)
    assert root.splitlines() == [
        "std_msgs/Header header", "string[] name", "float64[] position", "float64[] velocity", "float64[] effort"]
    assert [d.splitlines()[0] for d in deps] == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]


def test_char_field_hash_comes_from_the_installed_json() -> None:
    # rosidl stores .msg `char` as uint8; rosbags' own hash differs, the installed JSON is right.
    assert type_hash("std_msgs/msg/Char") == installed_hash("std_msgs/msg/Char")


def test_type_missing_from_the_typestore_is_read_from_share() -> None:
    text, digest = message_definition("nav_msgs/msg/Goals")
    assert "geometry_msgs/PoseStamped[] goals" in text
    assert "MSG: geometry_msgs/PoseStamped" in text
    assert digest == installed_hash("nav_msgs/msg/Goals")


@pytest.mark.parametrize("name", ["nosuch_msgs/msg/Thing", "sensor_msgs/JointState", "JointState"])
def test_unknown_or_malformed_type_names_raise(name: str) -> None:
    with pytest.raises(BagError, match=name.replace("/", ".")):
        message_definition(name)
