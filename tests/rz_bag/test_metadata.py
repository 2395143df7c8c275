"""metadata.yaml v9: exact layout, round trip, and refusal of malformed or unsafe files."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rz_bag.errors import BagError, BagReadError
from rz_bag.metadata import (
    BagInfo,
    FileInfo,
    QosProfile,
    TopicInfo,
    dump_metadata_yaml,
    from_metadata_dict,
    load_metadata,
    qos_from_yaml_string,
    qos_yaml_string,
    serialized_metadata,
    to_metadata_dict,
)

pytestmark = pytest.mark.offline

JOINT_HASH = "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
DIAG_HASH = "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e"
INF = """\
              sec: 9223372036
              nsec: 854775807"""
QOS_TEXT = f"""\
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
{INF}
            lifespan:
{INF}
            liveliness: automatic
            liveliness_lease_duration:
{INF}
            avoid_ros_namespace_conventions: false
"""
# The rosbag2 v9 layout as Jazzy's yaml-cpp emitter writes it (key order of rosbag2's encoder).
EXPECTED = f"""\
rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 10021532144
  starting_time:
    nanoseconds_since_epoch: 1718000000123456789
  message_count: 1012
  topics_with_message_count:
    - topic_metadata:
        name: /joint_states
        type: sensor_msgs/msg/JointState
        serialization_format: cdr
        offered_qos_profiles:
{QOS_TEXT}        type_description_hash: {JOINT_HASH}
      message_count: 1002
    - topic_metadata:
        name: /diagnostics
        type: diagnostic_msgs/msg/DiagnosticArray
        serialization_format: cdr
        offered_qos_profiles:
{QOS_TEXT}        type_description_hash: {DIAG_HASH}
      message_count: 10
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - my_bag_0.mcap
  files:
    - path: my_bag_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1718000000123456789
      duration:
        nanoseconds: 10021532144
      message_count: 1012
  custom_data: ~
  ros_distro: jazzy
"""


def example() -> BagInfo:
    start, duration = 1718000000123456789, 10021532144
    return BagInfo(
        duration_ns=duration,
        starting_time_ns=start,
        message_count=1012,
        topics=[
            TopicInfo("/joint_states", "sensor_msgs/msg/JointState", "cdr", [QosProfile()], JOINT_HASH, 1002),
            TopicInfo("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "cdr", [QosProfile()], DIAG_HASH, 10),
        ],
        relative_file_paths=["my_bag_0.mcap"],
        files=[FileInfo("my_bag_0.mcap", start, duration, 1012)],
    )


def write_bag_dir(tmp_path: Path, text: str) -> Path:
    bag = tmp_path / "my_bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text(text)
    return bag


def test_dump_is_exactly_the_rosbag2_v9_layout() -> None:
    assert dump_metadata_yaml(example()) == EXPECTED


def test_serialized_metadata_is_the_same_map_without_the_wrapper() -> None:
    info = example()
    assert yaml.safe_load(serialized_metadata(info)) == yaml.safe_load(EXPECTED)["rosbag2_bagfile_information"]
    assert not serialized_metadata(info).startswith("rosbag2_bagfile_information")


def test_round_trip_through_file(tmp_path: Path) -> None:
    info = example()
    bag = write_bag_dir(tmp_path, dump_metadata_yaml(info))
    assert load_metadata(bag) == info
    assert load_metadata(bag / "metadata.yaml") == info


def test_custom_data_and_qos_variants_round_trip() -> None:
    profile = QosProfile("keep_last", 7, "best_effort", "transient_local", 5, 0, "manual_by_topic", 1_500_000_000, True)
    info = BagInfo(0, 0, 0, [TopicInfo("/t", "std_msgs/msg/String", offered_qos_profiles=[profile])], [], [],
                   custom_data={"operator": "rz"})
    data = to_metadata_dict(info)
    assert data["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]["deadline"] == {
        "sec": 0, "nsec": 5}
    assert from_metadata_dict(yaml.safe_load(serialized_metadata(info))) == info
    assert qos_from_yaml_string(qos_yaml_string([profile, QosProfile()])) == [profile, QosProfile()]
    assert qos_yaml_string([]).strip() == "[]"


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("relative_file_paths", ["../outside_0.mcap"]),
        ("relative_file_paths", ["/etc/passwd"]),
        ("relative_file_paths", ["sub/../../outside_0.mcap"]),
        ("relative_file_paths", ["C:\\bags\\x_0.mcap"]),
        ("relative_file_paths", [""]),
        ("files", [{"path": "../../x_0.mcap", "starting_time": {"nanoseconds_since_epoch": 0},
                    "duration": {"nanoseconds": 0}, "message_count": 0}]),
    ],
)
def test_paths_outside_the_bag_directory_are_refused(tmp_path: Path, key: str, value: object) -> None:
    document = yaml.safe_load(EXPECTED)
    document["rosbag2_bagfile_information"][key] = value
    bag = write_bag_dir(tmp_path, yaml.safe_dump(document))
    with pytest.raises(BagReadError, match=r"bag directory|relative"):
        load_metadata(bag)


def test_safe_relative_paths_are_accepted(tmp_path: Path) -> None:
    document = yaml.safe_load(EXPECTED)
    document["rosbag2_bagfile_information"]["relative_file_paths"] = ["sub/my_bag_0.mcap"]
    info = load_metadata(write_bag_dir(tmp_path, yaml.safe_dump(document)))
    assert info.relative_file_paths == ["sub/my_bag_0.mcap"]


def _edited(edit: str) -> str:
    document = yaml.safe_load(EXPECTED)
    info = document["rosbag2_bagfile_information"]
    qos = info["topics_with_message_count"][0]["topic_metadata"]
    if edit == "version8":
        info["version"] = 8
    elif edit == "qos_as_string":  # the v4-v8 shape
        qos["offered_qos_profiles"] = "- history: 3\n"
    elif edit == "qos_int_enum":  # v8 wrote ints; v9 wants strings
        qos["offered_qos_profiles"][0]["reliability"] = 1
    elif edit == "no_hash":
        del qos["type_description_hash"]
    elif edit == "negative_count":
        info["message_count"] = -1
    elif edit == "no_wrapper":
        document = info
    return yaml.safe_dump(document)


EDITS = ["version8", "qos_as_string", "qos_int_enum", "no_hash", "negative_count", "no_wrapper"]


@pytest.mark.parametrize("edit", EDITS)
def test_files_that_are_not_v9_shaped_are_refused(tmp_path: Path, edit: str) -> None:
    with pytest.raises(BagReadError, match="metadata"):
        load_metadata(write_bag_dir(tmp_path, _edited(edit)))


def test_history_may_be_an_integer_as_rosbag2_accepts(tmp_path: Path) -> None:
    document = yaml.safe_load(EXPECTED)
    document["rosbag2_bagfile_information"]["topics_with_message_count"][0]["topic_metadata"][
        "offered_qos_profiles"][0]["history"] = 1
    info = load_metadata(write_bag_dir(tmp_path, yaml.safe_dump(document)))
    assert info.topics[0].offered_qos_profiles[0].history == "keep_last"


def test_unreadable_or_invalid_yaml_is_a_read_error(tmp_path: Path) -> None:
    with pytest.raises(BagReadError, match="cannot read"):
        load_metadata(tmp_path / "missing")
    with pytest.raises(BagReadError, match="not valid YAML"):
        load_metadata(write_bag_dir(tmp_path, "a: [unclosed"))


def test_qos_profile_rejects_unknown_policy_names() -> None:
    with pytest.raises(BagError, match=r"qos\.reliability must be one of .*got 'RELIABLE'"):
        QosProfile(reliability="RELIABLE")
    with pytest.raises(BagError, match=r"qos\.depth"):
        QosProfile(depth=-1)
