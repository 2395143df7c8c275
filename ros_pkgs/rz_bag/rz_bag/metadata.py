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

import reprlib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import TYPE_CHECKING, Any, NamedTuple

import yaml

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
                raise BagError(f"qos.{name} must be one of {', '.join(allowed)}, got {_show(value)}")
        _check_int("qos.depth", self.depth, 0, 2**32 - 1)
        for name in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns"):
            _check_int(f"qos.{name}", getattr(self, name), 0, INFINITE_NS)
        if not isinstance(self.avoid_ros_namespace_conventions, bool):
            raise BagError(
                f"qos.avoid_ros_namespace_conventions must be a bool, got {_show(self.avoid_ros_namespace_conventions)}"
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
    return _dump({TOP_KEY: to_metadata_dict(info)})


def serialized_metadata(info: BagInfo) -> str:
    """Return the value of the MCAP ``rosbag2`` metadata record's ``serialized_metadata`` key."""
    return _dump(to_metadata_dict(info))


def qos_yaml_string(profiles: Sequence[QosProfile]) -> str:
    """Return the MCAP channel metadata value ``offered_qos_profiles`` (a YAML sequence as text)."""
    return _dump([qos_to_dict(p) for p in profiles])


class _Dumper(yaml.SafeDumper):
    """yaml-cpp-like block style: sequences indented under their key, ``~`` for null, ``""``."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        del indentless
        super().increase_indent(flow, indentless=False)


def _represent_none(dumper: yaml.SafeDumper, _: None) -> yaml.ScalarNode:
    return dumper.represent_scalar("tag:yaml.org,2002:null", "~")


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.ScalarNode:
    if value == "":
        return dumper.represent_scalar("tag:yaml.org,2002:str", value, style='"')
    return dumper.represent_str(value)


_Dumper.add_representer(type(None), _represent_none)
_Dumper.add_representer(str, _represent_str)


def _dump(data: object) -> str:
    return str(yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=2**31 - 1))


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
                           f"got {_show(version)}")
    try:
        if version == METADATA_VERSION:
            info = from_metadata_dict(data)
            return StorageLayout(version, info.storage_identifier, tuple(info.relative_file_paths),
                                 info.compression_mode, info)
        names = []
        for i, entry in enumerate(_list(data, "relative_file_paths", "")):
            where = f"relative_file_paths[{i}]"
            if not isinstance(entry, str):
                raise BagError(f"{where} must be a string, got {_show(entry)}")
            names.append(_safe_path(PurePosixPath(entry.replace("\\", "/")).name, where))
        mode = data.get("compression_mode", "")
        return StorageLayout(version, _str(data, "storage_identifier", ""), tuple(names),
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
    document = _safe_yaml(text, f"bag metadata {file}", BagReadError)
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
    version = _int(data, "version", "")
    if version != METADATA_VERSION:
        raise BagError(f"version must be {METADATA_VERSION} (ROS 2 Jazzy), got {version}")
    entries = _list(data, "topics_with_message_count", "")
    topics = [_topic(entry, f"topics_with_message_count[{i}]") for i, entry in enumerate(entries)]
    paths = [_safe_path(p, f"relative_file_paths[{i}]") for i, p in enumerate(_list(data, "relative_file_paths", ""))]
    files = [_file(entry, f"files[{i}]") for i, entry in enumerate(_list(data, "files", ""))]
    custom = data.get("custom_data", None)
    if custom is not None and not (
        isinstance(custom, dict) and all(isinstance(k, str) and isinstance(v, str) for k, v in custom.items())
    ):
        raise BagError(f"custom_data must be ~ or a map of strings, got {_show(custom)}")
    return BagInfo(
        version=version,
        storage_identifier=_str(data, "storage_identifier", ""),
        duration_ns=_int(_map(data, "duration", ""), "nanoseconds", "duration"),
        starting_time_ns=_int(_map(data, "starting_time", ""), "nanoseconds_since_epoch", "starting_time"),
        message_count=_int(data, "message_count", ""),
        topics=topics,
        compression_format=_str(data, "compression_format", ""),
        compression_mode=_str(data, "compression_mode", ""),
        relative_file_paths=paths,
        files=files,
        custom_data=custom,
        ros_distro=_str(data, "ros_distro", ""),
    )


def qos_from_dict(data: Mapping[str, Any], where: str = "qos") -> QosProfile:
    """Parse one v9 QoS map. ``history`` may also be the integer enum value, as rosbag2 allows."""
    history = data.get("history")
    if isinstance(history, int) and not isinstance(history, bool) and 0 <= history < len(HISTORY):
        history = HISTORY[history]
    try:
        return QosProfile(
            history=history,  # type: ignore[arg-type]  # checked by QosProfile
            depth=_int(data, "depth", where),
            reliability=_str(data, "reliability", where),
            durability=_str(data, "durability", where),
            deadline_ns=_duration_ns(data, "deadline", where),
            lifespan_ns=_duration_ns(data, "lifespan", where),
            liveliness=_str(data, "liveliness", where),
            liveliness_lease_duration_ns=_duration_ns(data, "liveliness_lease_duration", where),
            avoid_ros_namespace_conventions=data.get("avoid_ros_namespace_conventions"),  # type: ignore[arg-type]
        )
    except BagError as err:
        raise BagError(f"{where}: {err}") from err


def _topic(entry: object, where: str) -> TopicInfo:
    if not isinstance(entry, dict):
        raise BagError(f"{where} must be a map, got {_show(entry)}")
    meta = _map(entry, "topic_metadata", where)
    where_meta = f"{where}.topic_metadata"
    profiles = meta.get("offered_qos_profiles")
    if not isinstance(profiles, list):
        raise BagError(f"{where_meta}.offered_qos_profiles must be a YAML sequence (v9), got {_show(profiles)}")
    return TopicInfo(
        name=_str(meta, "name", where_meta),
        type=_str(meta, "type", where_meta),
        serialization_format=_str(meta, "serialization_format", where_meta),
        offered_qos_profiles=[_qos_entry(p, f"{where_meta}.offered_qos_profiles[{i}]") for i, p in enumerate(profiles)],
        type_description_hash=_str(meta, "type_description_hash", where_meta),
        message_count=_int(entry, "message_count", where),
    )


def qos_from_yaml_string(text: str) -> list[QosProfile]:
    """Parse an MCAP channel's ``offered_qos_profiles`` (the inverse of :func:`qos_yaml_string`).

    Raises:
        BagError: The text is not a YAML sequence of v9 QoS maps.
    """
    if len(text) > MAX_METADATA_BYTES:
        raise BagError(f"offered_qos_profiles is longer than {MAX_METADATA_BYTES} characters")
    profiles = _safe_yaml(text, "offered_qos_profiles", BagError)
    if profiles is None:
        return []
    if not isinstance(profiles, list):
        raise BagError(f"offered_qos_profiles must be a YAML sequence (v9), got {_show(profiles)}")
    return [_qos_entry(p, f"offered_qos_profiles[{i}]") for i, p in enumerate(profiles)]


_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_SHORT = reprlib.Repr()
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlevel = 80, 80, 3


def _show(value: object) -> str:
    """A short repr for error messages: a hostile value (huge, deeply nested, aliased) stays short."""
    return _SHORT.repr(value)


def _safe_yaml(text: str, what: str, error: type[BagError]) -> Any:
    """Parse YAML with the safe loader; any tag that would build an object is an error."""
    try:
        return yaml.load(text, Loader=_SafeLoader)
    except yaml.YAMLError as err:
        raise error(f"{what} is not valid YAML (safe subset): {str(err)[:300]}") from err
    except RecursionError:
        raise error(f"{what} is nested too deeply") from None
    except (ValueError, TypeError, OverflowError) as err:  # e.g. an integer of more than 4300 digits
        raise error(f"{what} holds a value that cannot be read: {str(err)[:200]}") from None


def _qos_entry(entry: object, where: str) -> QosProfile:
    return qos_from_dict(_as_map(entry, where), where)


def _file(entry: object, where: str) -> FileInfo:
    data = _as_map(entry, where)
    return FileInfo(
        path=_safe_path(data.get("path"), f"{where}.path"),
        starting_time_ns=_int(_map(data, "starting_time", where), "nanoseconds_since_epoch", f"{where}.starting_time"),
        duration_ns=_int(_map(data, "duration", where), "nanoseconds", f"{where}.duration"),
        message_count=_int(data, "message_count", where),
    )


def _safe_path(value: object, where: str) -> str:
    """Accept only a relative path that stays inside the bag directory."""
    if not isinstance(value, str) or not value or any(ord(c) < 32 for c in value):
        raise BagError(f"{where} must be a non-empty relative path without control characters, got {_show(value)}")
    posix, windows = PurePosixPath(value), PureWindowsPath(value)
    if posix.is_absolute() or windows.is_absolute() or windows.drive or windows.root:
        raise BagError(f"{where} must be relative to the bag directory, got absolute path {_show(value)}")
    if ".." in posix.parts or ".." in windows.parts:
        raise BagError(f"{where} must stay inside the bag directory, got {_show(value)}")
    return value


def _duration_ns(data: Mapping[str, Any], key: str, where: str) -> int:
    value = _map(data, key, where)
    ns = _int(value, "sec", f"{where}.{key}") * _NS + _int(value, "nsec", f"{where}.{key}")
    return min(ns, INFINITE_NS)


def _key(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _map(data: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    return _as_map(data.get(key), _key(where, key))


def _as_map(value: object, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise BagError(f"{where} must be a map, got {_show(value)}")
    return value


def _list(data: Mapping[str, Any], key: str, where: str) -> list[Any]:
    value = data.get(key)
    if not isinstance(value, list):
        raise BagError(f"{_key(where, key)} must be a sequence, got {_show(value)}")
    return value


def _str(data: Mapping[str, Any], key: str, where: str) -> str:
    value = data.get(key)
    if not isinstance(value, str):
        raise BagError(f"{_key(where, key)} must be a string, got {_show(value)}")
    return value


def _int(data: Mapping[str, Any], key: str, where: str) -> int:
    value = data.get(key)
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise BagError(f"{_key(where, key)} must be a non-negative integer, got {_show(value)}")
    return value


def _check_int(name: str, value: object, low: int, high: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise BagError(f"{name} must be an integer in [{low}, {high}], got {_show(value)}")
