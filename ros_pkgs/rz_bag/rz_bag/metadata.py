"""rosbag2 bag metadata, version 9 (ROS 2 Jazzy), as typed data and as YAML.

The same map appears twice in a bag: wrapped in ``rosbag2_bagfile_information`` in
``metadata.yaml``, and bare in the MCAP metadata record ``rosbag2`` (key
``serialized_metadata``). Keys are emitted in the order rosbag2's encoder writes them;
QoS enums are lowercase strings and QoS durations ``{sec, nsec}`` maps, as in v9.

Everything here is pure apart from :func:`load_metadata` and :func:`load_storage_layout`, which
read one file. No rclpy. :func:`load_storage_layout` also accepts the older versions 1-8 (Foxy
to Iron), for the little it needs: where the storage files are and what they are.
Metadata is untrusted input: it is parsed with YAML's safe loader (no tags that build
objects), limited to :data:`MAX_METADATA_BYTES`, and values quoted in error messages are
shortened, so a hostile file gives a short, clear error.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING, Any, NamedTuple

from rz_bag.bag_yaml import (
    as_map,
    check_int,
    dump_yaml,
    field_int,
    field_list,
    field_map,
    field_str,
    safe_path,
    safe_yaml,
    show,
)
from rz_bag.errors import BagError, BagReadError

if TYPE_CHECKING:
    import os
    from collections.abc import Mapping, Sequence

__all__ = [
    "DURABILITY",
    "HISTORY",
    "INFINITE_NS",
    "LIVELINESS",
    "MAX_METADATA_BYTES",
    "METADATA_FILENAME",
    "METADATA_VERSION",
    "RELIABILITY",
    "BagInfo",
    "FileInfo",
    "QosProfile",
    "StorageLayout",
    "TopicInfo",
    "dump_metadata_yaml",
    "from_metadata_dict",
    "load_metadata",
    "load_storage_layout",
    "qos_from_dict",
    "qos_from_yaml_string",
    "qos_to_dict",
    "qos_yaml_string",
    "serialized_metadata",
    "to_metadata_dict",
]

METADATA_FILENAME = "metadata.yaml"
#: Largest metadata.yaml read (a 4-corner bag's is about 10 KB).
MAX_METADATA_BYTES = 16 * 1024 * 1024
METADATA_VERSION = 9
TOP_KEY = "rosbag2_bagfile_information"
#: rmw's infinite duration, written ``{sec: 9223372036, nsec: 854775807}``.
INFINITE_NS = 9_223_372_036_854_775_807
_NS = 1_000_000_000

# Policy names as rmw_qos_*_policy_to_str writes them (v9 metadata).
HISTORY = ("system_default", "keep_last", "keep_all", "unknown")
RELIABILITY = ("system_default", "reliable", "best_effort", "unknown", "best_available")
DURABILITY = ("system_default", "transient_local", "volatile", "unknown", "best_available")
LIVELINESS = ("system_default", "automatic", "manual_by_topic", "unknown", "best_available")


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile, as rosbag2 stores it.

    Durations are integer nanoseconds; :data:`INFINITE_NS` is infinite, 0 is unspecified.
    DDS discovery does not carry history or depth, hence the ``unknown``/0 defaults.
    """

    history: str = "unknown"
    depth: int = 0
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for name, allowed in (
            ("history", HISTORY),
            ("reliability", RELIABILITY),
            ("durability", DURABILITY),
            ("liveliness", LIVELINESS),
        ):
            value = getattr(self, name)
            if value not in allowed:
                raise BagError(f"qos.{name} must be one of {', '.join(allowed)}, got {show(value)}")
        check_int("qos.depth", self.depth, 0, 2**32 - 1)
        for name in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns"):
            check_int(f"qos.{name}", getattr(self, name), 0, INFINITE_NS)
        if not isinstance(self.avoid_ros_namespace_conventions, bool):
            raise BagError(
                f"qos.avoid_ros_namespace_conventions must be a bool, got {show(self.avoid_ros_namespace_conventions)}"
            )


@dataclass(frozen=True)
class TopicInfo:
    """A recorded topic (``topic_metadata`` plus its ``message_count``)."""

    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: list[QosProfile] = field(default_factory=list)
    type_description_hash: str = ""
    message_count: int = 0


@dataclass(frozen=True)
class FileInfo:
    """One storage file of the bag, relative to the bag directory."""

    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass(frozen=True)
class BagInfo:
    """The whole ``rosbag2_bagfile_information`` map."""

    duration_ns: int
    starting_time_ns: int
    message_count: int
    topics: list[TopicInfo]
    relative_file_paths: list[str]
    files: list[FileInfo]
    version: int = METADATA_VERSION
    storage_identifier: str = "mcap"
    compression_format: str = ""
    compression_mode: str = ""
    custom_data: dict[str, str] | None = None
    ros_distro: str = "jazzy"


# --------------------------------------------------------------------------- to YAML


def qos_to_dict(profile: QosProfile) -> dict[str, Any]:
    """Return one profile as the v9 map, keys in rosbag2's order."""
    return {
        "history": profile.history,
        "depth": profile.depth,
        "reliability": profile.reliability,
        "durability": profile.durability,
        "deadline": _duration(profile.deadline_ns),
        "lifespan": _duration(profile.lifespan_ns),
        "liveliness": profile.liveliness,
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": profile.avoid_ros_namespace_conventions,
    }


def to_metadata_dict(info: BagInfo) -> dict[str, Any]:
    """Return the bag metadata as the v9 map (without the ``rosbag2_bagfile_information`` wrapper)."""
    return {
        "version": info.version,
        "storage_identifier": info.storage_identifier,
        "duration": {"nanoseconds": info.duration_ns},
        "starting_time": {"nanoseconds_since_epoch": info.starting_time_ns},
        "message_count": info.message_count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": topic.name,
                    "type": topic.type,
                    "serialization_format": topic.serialization_format,
                    "offered_qos_profiles": [qos_to_dict(p) for p in topic.offered_qos_profiles],
                    "type_description_hash": topic.type_description_hash,
                },
                "message_count": topic.message_count,
            }
            for topic in info.topics
        ],
        "compression_format": info.compression_format,
        "compression_mode": info.compression_mode,
        "relative_file_paths": list(info.relative_file_paths),
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": f.starting_time_ns},
                "duration": {"nanoseconds": f.duration_ns},
                "message_count": f.message_count,
            }
            for f in info.files
        ],
        "custom_data": None if info.custom_data is None else dict(info.custom_data),
        "ros_distro": info.ros_distro,
    }


def dump_metadata_yaml(info: BagInfo) -> str:
    """Return the text of ``metadata.yaml``."""
    return dump_yaml({TOP_KEY: to_metadata_dict(info)})


def serialized_metadata(info: BagInfo) -> str:
    """Return the value of the MCAP ``rosbag2`` metadata record's ``serialized_metadata`` key."""
    return dump_yaml(to_metadata_dict(info))


def qos_yaml_string(profiles: Sequence[QosProfile]) -> str:
    """Return the MCAP channel metadata value ``offered_qos_profiles`` (a YAML sequence as text)."""
    return dump_yaml([qos_to_dict(p) for p in profiles])


def _duration(ns: int) -> dict[str, int]:
    return {"sec": ns // _NS, "nsec": ns % _NS}


# --------------------------------------------------------------------------- from YAML


class StorageLayout(NamedTuple):
    """What ``metadata.yaml`` of any version says about a bag's storage.

    Attributes:
        version: The metadata version (9 for Jazzy; 4-8 for Foxy to Iron).
        storage_identifier: ``mcap`` or ``sqlite3`` (not checked here).
        relative_file_paths: The storage files, relative to the bag directory.
        compression_mode: ``""`` or ``none`` for uncompressed files, else ``file`` or ``message``.
        info: The whole metadata, for version 9; None for older versions.
    """

    version: int
    storage_identifier: str
    relative_file_paths: tuple[str, ...]
    compression_mode: str
    info: BagInfo | None


def load_storage_layout(path: str | os.PathLike[str]) -> StorageLayout:
    """Read ``metadata.yaml`` of any version 1-9: where the storage files are, and for v9 everything.

    Older versions listed the files with the bag directory's name in front (``bag/bag_0.db3``);
    as rosbag2 and rosbags do, only the file name counts there.

    Raises:
        BagReadError: As :func:`load_metadata`, or the version is not an integer in 1-9.
    """
    file = _metadata_file(path)
    data = _load_document(file)
    version = data.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or not 1 <= version <= METADATA_VERSION:
        raise BagReadError(f"bag metadata {file}: version must be an integer from 1 to {METADATA_VERSION}, "
                           f"got {show(version)}")
    try:
        if version == METADATA_VERSION:
            info = from_metadata_dict(data)
            return StorageLayout(version, info.storage_identifier, tuple(info.relative_file_paths),
                                 info.compression_mode, info)
        names = []
        for i, entry in enumerate(field_list(data, "relative_file_paths", "")):
            where = f"relative_file_paths[{i}]"
            if not isinstance(entry, str):
                raise BagError(f"{where} must be a string, got {show(entry)}")
            names.append(safe_path(PurePosixPath(entry.replace("\\", "/")).name, where))
        mode = data.get("compression_mode", "")
        return StorageLayout(version, field_str(data, "storage_identifier", ""), tuple(names),
                             mode if isinstance(mode, str) else "", None)
    except BagError as err:
        raise BagReadError(f"bag metadata {file}: {err}") from err


def load_metadata(path: str | os.PathLike[str]) -> BagInfo:
    """Read ``metadata.yaml`` (v9) of a bag.

    Args:
        path: The bag directory, or the ``metadata.yaml`` file itself.

    Returns:
        The parsed metadata.

    Raises:
        BagReadError: The file cannot be read, is not YAML, is not v9-shaped, or names a
            storage file that is absolute or outside the bag directory.
    """
    file = _metadata_file(path)
    try:
        return from_metadata_dict(_load_document(file))
    except BagError as err:
        raise BagReadError(f"bag metadata {file}: {err}") from err


def _metadata_file(path: str | os.PathLike[str]) -> Path:
    file = Path(path)
    return file / METADATA_FILENAME if file.is_dir() else file


def _load_document(file: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` map of a metadata file: bounded size, safe YAML."""
    try:
        with file.open("rb") as stream:
            raw = stream.read(MAX_METADATA_BYTES + 1)
        if len(raw) > MAX_METADATA_BYTES:
            raise BagReadError(f"bag metadata {file} is larger than {MAX_METADATA_BYTES} bytes")
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise BagReadError(f"cannot read bag metadata {file}: {err}") from err
    document = safe_yaml(text, f"bag metadata {file}", BagReadError)
    if not isinstance(document, dict) or not isinstance(document.get(TOP_KEY), dict):
        raise BagReadError(f"bag metadata {file} has no '{TOP_KEY}' map at the top")
    top: dict[str, Any] = document[TOP_KEY]
    return top


def from_metadata_dict(data: Mapping[str, Any]) -> BagInfo:
    """Parse the v9 map (the inverse of :func:`to_metadata_dict`).

    Raises:
        BagError: A key is missing or has the wrong shape, the version is not 9, or a file
            path is absolute or contains ``..``.
    """
    version = field_int(data, "version", "")
    if version != METADATA_VERSION:
        raise BagError(f"version must be {METADATA_VERSION} (ROS 2 Jazzy), got {version}")
    entries = field_list(data, "topics_with_message_count", "")
    topics = [_topic(entry, f"topics_with_message_count[{i}]") for i, entry in enumerate(entries)]
    listed = field_list(data, "relative_file_paths", "")
    paths = [safe_path(p, f"relative_file_paths[{i}]") for i, p in enumerate(listed)]
    files = [_file(entry, f"files[{i}]") for i, entry in enumerate(field_list(data, "files", ""))]
    custom = data.get("custom_data", None)
    if custom is not None and not (
        isinstance(custom, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in custom.items())
    ):
        raise BagError(f"custom_data must be ~ or a map of strings, got {show(custom)}")
    return BagInfo(
        version=version,
        storage_identifier=field_str(data, "storage_identifier", ""),
        duration_ns=field_int(field_map(data, "duration", ""), "nanoseconds", "duration"),
        starting_time_ns=field_int(field_map(data, "starting_time", ""), "nanoseconds_since_epoch", "starting_time"),
        message_count=field_int(data, "message_count", ""),
        topics=topics,
        compression_format=field_str(data, "compression_format", ""),
        compression_mode=field_str(data, "compression_mode", ""),
        relative_file_paths=paths,
        files=files,
        custom_data=custom,
        ros_distro=field_str(data, "ros_distro", ""),
    )


def qos_from_dict(data: Mapping[str, Any], where: str = "qos") -> QosProfile:
    """Parse one v9 QoS map. ``history`` may also be the integer enum value, as rosbag2 allows."""
    history = data.get("history")
    if isinstance(history, int) and not isinstance(history, bool) and 0 <= history < len(HISTORY):
        history = HISTORY[history]
    try:
        return QosProfile(
            history=history,  # type: ignore[arg-type]  # checked by QosProfile
            depth=field_int(data, "depth", where),
            reliability=field_str(data, "reliability", where),
            durability=field_str(data, "durability", where),
            deadline_ns=_duration_ns(data, "deadline", where),
            lifespan_ns=_duration_ns(data, "lifespan", where),
            liveliness=field_str(data, "liveliness", where),
            liveliness_lease_duration_ns=_duration_ns(data, "liveliness_lease_duration", where),
            avoid_ros_namespace_conventions=data.get("avoid_ros_namespace_conventions"),  # type: ignore[arg-type]
        )
    except BagError as err:
        raise BagError(f"{where}: {err}") from err


def _topic(entry: object, where: str) -> TopicInfo:
    if not isinstance(entry, dict):
        raise BagError(f"{where} must be a map, got {show(entry)}")
    meta = field_map(entry, "topic_metadata", where)
    where_meta = f"{where}.topic_metadata"
    profiles = meta.get("offered_qos_profiles")
    if not isinstance(profiles, list):
        raise BagError(f"{where_meta}.offered_qos_profiles must be a YAML sequence (v9), got {show(profiles)}")
    return TopicInfo(
        name=field_str(meta, "name", where_meta),
        type=field_str(meta, "type", where_meta),
        serialization_format=field_str(meta, "serialization_format", where_meta),
        offered_qos_profiles=[_qos_entry(p, f"{where_meta}.offered_qos_profiles[{i}]") for i, p in enumerate(profiles)],
        type_description_hash=field_str(meta, "type_description_hash", where_meta),
        message_count=field_int(entry, "message_count", where),
    )


def qos_from_yaml_string(text: str) -> list[QosProfile]:
    """Parse an MCAP channel's ``offered_qos_profiles`` (the inverse of :func:`qos_yaml_string`).

    Raises:
        BagError: The text is not a YAML sequence of v9 QoS maps.
    """
    if len(text) > MAX_METADATA_BYTES:
        raise BagError(f"offered_qos_profiles is longer than {MAX_METADATA_BYTES} characters")
    profiles = safe_yaml(text, "offered_qos_profiles", BagError)
    if profiles is None:
        return []
    if not isinstance(profiles, list):
        raise BagError(f"offered_qos_profiles must be a YAML sequence (v9), got {show(profiles)}")
    return [_qos_entry(p, f"offered_qos_profiles[{i}]") for i, p in enumerate(profiles)]


def _qos_entry(entry: object, where: str) -> QosProfile:
    return qos_from_dict(as_map(entry, where), where)


def _file(entry: object, where: str) -> FileInfo:
    data = as_map(entry, where)
    return FileInfo(
        path=safe_path(data.get("path"), f"{where}.path"),
        starting_time_ns=field_int(field_map(data, "starting_time", where), "nanoseconds_since_epoch",
                                   f"{where}.starting_time"),
        duration_ns=field_int(field_map(data, "duration", where), "nanoseconds", f"{where}.duration"),
        message_count=field_int(data, "message_count", where),
    )


def _duration_ns(data: Mapping[str, Any], key: str, where: str) -> int:
    value = field_map(data, key, where)
    ns = field_int(value, "sec", f"{where}.{key}") * _NS + field_int(value, "nsec", f"{where}.{key}")
    return min(ns, INFINITE_NS)
