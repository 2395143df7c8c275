"""The YAML of bag metadata: written as rosbag2 writes it, and read as the untrusted input it is.

:func:`dump_yaml` writes yaml-cpp's block style (sequences indented under their key, ``~`` for
null, ``""`` for the empty string). A bag's ``metadata.yaml`` and the QoS strings inside it are
untrusted input, so reading uses the safe loader, and every error names where in the document
the bad value is and quotes it shortened: a hostile file gives a short, clear error.
"""

from __future__ import annotations

import reprlib
from collections.abc import Mapping
from pathlib import PurePosixPath, PureWindowsPath
from typing import Any

import yaml

from rz_bag.errors import BagError

__all__ = [
    "as_map",
    "check_int",
    "dump_yaml",
    "field_int",
    "field_key",
    "field_list",
    "field_map",
    "field_str",
    "safe_path",
    "safe_yaml",
    "show",
]

_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_SHORT = reprlib.Repr()
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlevel = 80, 80, 3


def show(value: object) -> str:
    """A short repr for error messages: a hostile value (huge, deeply nested, aliased) stays short."""
    return _SHORT.repr(value)


def safe_yaml(text: str, what: str, error: type[BagError]) -> Any:
    """Parse YAML with the safe loader; any tag that would build an object is an error."""
    try:
        return yaml.load(text, Loader=_SafeLoader)
    except yaml.YAMLError as err:
        raise error(f"{what} is not valid YAML (safe subset): {str(err)[:300]}") from err
    except RecursionError:
        raise error(f"{what} is nested too deeply") from None
    except (ValueError, TypeError, OverflowError) as err:  # e.g. an integer of more than 4300 digits
        raise error(f"{what} holds a value that cannot be read: {str(err)[:200]}") from None


def safe_path(value: object, where: str) -> str:
    """Accept only a relative path that stays inside the bag directory."""
    if not isinstance(value, str) or not value or any(ord(c) < 32 for c in value):
        raise BagError(f"{where} must be a non-empty relative path without control characters, got {show(value)}")
    posix, windows = PurePosixPath(value), PureWindowsPath(value)
    if posix.is_absolute() or windows.is_absolute() or windows.drive or windows.root:
        raise BagError(f"{where} must be relative to the bag directory, got absolute path {show(value)}")
    if ".." in posix.parts or ".." in windows.parts:
        raise BagError(f"{where} must stay inside the bag directory, got {show(value)}")
    return value


def field_key(where: str, key: str) -> str:
    """The dotted path of ``key`` inside ``where`` (just ``key`` at the top)."""
    return f"{where}.{key}" if where else key


def field_map(data: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    """The map at ``data[key]``, or an error naming its path."""
    return as_map(data.get(key), field_key(where, key))


def as_map(value: object, where: str) -> dict[str, Any]:
    """``value`` if it is a map, or an error naming ``where``."""
    if not isinstance(value, dict):
        raise BagError(f"{where} must be a map, got {show(value)}")
    return value


def field_list(data: Mapping[str, Any], key: str, where: str) -> list[Any]:
    """The sequence at ``data[key]``, or an error naming its path."""
    value = data.get(key)
    if not isinstance(value, list):
        raise BagError(f"{field_key(where, key)} must be a sequence, got {show(value)}")
    return value


def field_str(data: Mapping[str, Any], key: str, where: str) -> str:
    """The string at ``data[key]``, or an error naming its path."""
    value = data.get(key)
    if not isinstance(value, str):
        raise BagError(f"{field_key(where, key)} must be a string, got {show(value)}")
    return value


def field_int(data: Mapping[str, Any], key: str, where: str) -> int:
    """The non-negative integer at ``data[key]``, or an error naming its path."""
    value = data.get(key)
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise BagError(f"{field_key(where, key)} must be a non-negative integer, got {show(value)}")
    return value


def check_int(name: str, value: object, low: int, high: int) -> None:
    """Refuse ``value`` unless it is an integer in ``[low, high]``, naming it."""
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise BagError(f"{name} must be an integer in [{low}, {high}], got {show(value)}")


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


def dump_yaml(data: object) -> str:
    """``data`` as rosbag2's YAML: block style, keys in the order given."""
    return str(yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=2**31 - 1))
