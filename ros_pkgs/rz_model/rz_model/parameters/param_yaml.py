"""ROS 2 parameter YAML read and written with the scalar rules of ``rcl_yaml_param_parser``.

The nodes read ``--params-file`` through rcl, whose parser types a scalar by its own rules,
not by YAML 1.1's: ``5e-05`` is a double to rcl and a string to PyYAML, ``y`` is a boolean
to rcl and a string to PyYAML, ``~`` is the string ``"~"`` to rcl and null to PyYAML.
:func:`load_parameter_yaml` reads a file as rcl does, so that ``rz analyze``, ``rz report``
and ``rz graph`` see the values the nodes see; :func:`dump_parameter_yaml` writes one that
rcl reads back as written (a string that rcl would take for a number is quoted).

The rules, from ``get_value()`` and ``parse_value()`` in ``rcl_yaml_param_parser/src/parse.c``
(ros2/rcl 9.2.0, Jazzy; the copy in this install is 9.2.8), are in :func:`ros_scalar` and
:class:`ParameterYamlLoader`. Keys are taken as written (rcl uses the key text as the name).
"""

from __future__ import annotations

import re
import sys
from fractions import Fraction
from typing import Any, ClassVar

import yaml

from rz_model.errors import ParameterError

__all__ = ["ParameterYamlLoader", "ScalarValue", "dump_parameter_yaml", "load_parameter_yaml", "ros_scalar"]

ScalarValue = bool | int | float | str

# parse.c get_value(), "Check if it is bool": these exact words, case-sensitive, unquoted.
_TRUE = frozenset(("Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"))
_FALSE = frozenset(("N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"))
# get_value(), "Check for float": these forms are special-cased before strtod.
_SPECIAL = {".nan": float("nan"), ".NaN": float("nan"), ".NAN": float("nan")}
_SPECIAL |= {f"{sign}.{word}": (-1.0 if sign == "-" else 1.0) * float("inf")
             for sign in ("", "+", "-") for word in ("inf", "Inf", "INF")}
# strtoll(value, &end, 0) and strtod(value, &end) skip leading C isspace() characters; the whole
# rest must be consumed (*end == '\0'), so trailing characters (even a newline) make a string.
_SPACE = "[ \t\n\v\f\r]*"
# strtoll base 0 (C11 7.22.1.4): hexadecimal after 0x/0X, octal after a leading 0, else decimal.
_INTEGER = re.compile(_SPACE + r"([+-]?)(?:0[xX]([0-9a-fA-F]+)|(0[0-7]*)|([1-9][0-9]*))")
# strtod (C11 7.22.1.3): decimal or hexadecimal floating constant, INF/INFINITY, NAN/NAN(n-chars).
_DECIMAL = re.compile(_SPACE + r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_HEXADECIMAL = re.compile(_SPACE + r"([+-]?)0[xX]([0-9a-fA-F]*)\.?([0-9a-fA-F]*)(?:[pP]([+-]?[0-9]+))?")
_INF_NAN = re.compile(_SPACE + r"([+-]?)(?:(inf(?:inity)?)|nan(?:\([0-9A-Za-z_]*\))?)", re.IGNORECASE)
_INT64 = (-(2**63), 2**63 - 1)
_STR_TAG = "tag:yaml.org,2002:str"
_SEQ_TAG = "tag:yaml.org,2002:seq"
_MAP_TAG = "tag:yaml.org,2002:map"
_RCL_SCALAR = "tag:rz,2024:rcl-scalar"  # every untagged scalar: typed by ros_scalar() from its style


def ros_scalar(text: str) -> ScalarValue:
    """The value rcl gives an unquoted scalar (``get_value()`` in parse.c, in its order).

    A boolean word; else an integer if ``strtoll(text, &end, 0)`` consumes it all within
    int64; else a double if ``strtod`` consumes it all without a range error (or it is one
    of ``.nan .inf +.inf -.inf`` in three cases); else the text itself.

    Examples:
        >>> [ros_scalar(t) for t in ("5e-05", "0x10", "010", "on", "1_000", "~")]
        [5e-05, 16, 8, True, '1_000', '~']
    """
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    match = _INTEGER.fullmatch(text)
    if match:
        sign, hexadecimal, octal, decimal = match.groups()
        if hexadecimal is not None:
            value = int(hexadecimal, 16)
        elif octal is not None:
            value = int(octal, 8)
        else:
            value = int(decimal)
        value = -value if sign == "-" else value
        if _INT64[0] <= value <= _INT64[1]:
            return value
        # out of range: strtoll sets ERANGE, and rcl tries strtod next
    if text in _SPECIAL:
        return _SPECIAL[text]
    number = _strtod(text)
    return text if number is None else number


def _strtod(text: str) -> float | None:
    """strtod's value of the whole text, or None if it does not consume it all or sets ERANGE."""
    special = _INF_NAN.fullmatch(text)
    if special:
        sign, infinity = special.groups()
        value = float("inf") if infinity else float("nan")
        return -value if sign == "-" else value
    decimal = _DECIMAL.fullmatch(text)
    hexadecimal = None if decimal else _HEXADECIMAL.fullmatch(text)
    if decimal:
        value = float(text)
        digits = re.sub(r"[eE].*", "", text)
    elif hexadecimal and (hexadecimal.group(2) or hexadecimal.group(3)):
        try:
            value = float.fromhex(text)
        except OverflowError:
            return None
        digits = hexadecimal.group(2) + hexadecimal.group(3)
    else:
        return None
    # glibc's strtod sets ERANGE on overflow, and on underflow: a result that is zero or
    # subnormal but not exact. rcl then takes the text as a string.
    if value in (float("inf"), float("-inf")):
        return None
    if value == 0.0:
        return value if not re.search("[1-9a-fA-F]", digits) else None
    if abs(value) < sys.float_info.min and Fraction(value) != _exact(text, hexadecimal):
        return None
    return value


def _exact(text: str, hexadecimal: re.Match[str] | None) -> Fraction | None:
    """The exact value of a subnormal's text (its exponent is then small), None if out of reach."""
    try:
        if hexadecimal is None:
            return Fraction(text.lstrip(" \t\n\v\f\r"))
        sign, whole, fraction, exponent = hexadecimal.groups()
        if abs(int(exponent or 0)) > 100_000:
            return None
        exact = Fraction(int(whole + fraction, 16), 16 ** len(fraction)) * Fraction(2) ** int(exponent or 0)
    except ValueError:  # more digits than int() converts
        return None
    return -exact if sign == "-" else exact


class ParameterYamlLoader(yaml.SafeLoader):
    """A safe loader that types scalars as ``rcl_yaml_param_parser`` does.

    parse.c: a scalar tagged ``!!str`` or quoted (single or double) is a string; any other
    scalar, plain or block (``|``, ``>``), goes through :func:`ros_scalar`; other tags are
    ignored. An unquoted empty value is an error ("No value at line"), aliases are refused
    ("Will not support aliasing"), and a sequence holds scalars of one type ("Sequence
    should be of same type"). Map keys are their text.
    """

    yaml_constructors: ClassVar[dict[Any, Any]] = {}  # PyYAML's registry, replaced rather than inherited

    def resolve(self, kind: type[yaml.Node], value: str, implicit: tuple[bool, bool]) -> str:
        """Untagged scalars get one tag and are typed in construction, where their style is known.

        Sequences and maps get YAML's default tags (implicit resolvers only ever apply to scalars).
        """
        if kind is yaml.ScalarNode:
            return _RCL_SCALAR
        return _SEQ_TAG if kind is yaml.SequenceNode else _MAP_TAG

    def compose_node(self, parent: yaml.Node | None, index: yaml.Node | int | None) -> yaml.Node:
        """Compose the next node as PyYAML does, but refuse an alias, as rcl's parser does."""
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()  # type: ignore[no-untyped-call]
            raise yaml.composer.ComposerError(None, None, "aliases are not supported in ROS parameter files "
                                              "(rcl_yaml_param_parser refuses them)", event.start_mark)
        return super().compose_node(parent, index)


def _error(node: yaml.Node, message: str) -> yaml.constructor.ConstructorError:
    return yaml.constructor.ConstructorError(None, None, message, node.start_mark)


def _construct_str(loader: ParameterYamlLoader, node: yaml.ScalarNode) -> str:
    """``!!str``: rcl keeps the text whatever it looks like."""
    return str(node.value)


def _construct_scalar(loader: ParameterYamlLoader, node: yaml.ScalarNode) -> ScalarValue:
    if node.style in ("'", '"'):
        return str(node.value)
    if node.value == "":
        raise _error(node, "a value is required (rcl: 'No value'); write '' for an empty string")
    return ros_scalar(node.value)


def _construct_sequence(loader: ParameterYamlLoader, node: yaml.SequenceNode) -> list[ScalarValue]:
    items = []
    for item in node.value:
        if not isinstance(item, yaml.ScalarNode):
            raise _error(item, "a list in a ROS parameter file holds scalars only")
        items.append(loader.construct_object(item))
    kinds = {type(item) for item in items}
    if len(kinds) > 1:
        names = ", ".join(sorted(k.__name__ for k in kinds))
        raise _error(node, f"a list must hold values of one type (rcl: 'Sequence should be of same type'), "
                           f"got {names}: {items!r}"[:300])
    return items


def _construct_mapping(loader: ParameterYamlLoader, node: yaml.MappingNode) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in node.value:
        if not isinstance(key, yaml.ScalarNode):
            raise _error(key, "a key in a ROS parameter file is a plain name")
        out[str(key.value)] = loader.construct_object(value, deep=True)
    return out


def _construct_any(loader: ParameterYamlLoader, node: yaml.Node) -> Any:
    """Any other tag: rcl ignores it and reads the node by its kind and style."""
    if isinstance(node, yaml.SequenceNode):
        return _construct_sequence(loader, node)
    if isinstance(node, yaml.MappingNode):
        return _construct_mapping(loader, node)
    return _construct_scalar(loader, node)  # type: ignore[arg-type]


ParameterYamlLoader.add_constructor(_STR_TAG, _construct_str)
ParameterYamlLoader.add_constructor(_RCL_SCALAR, _construct_scalar)
ParameterYamlLoader.add_constructor(_SEQ_TAG, _construct_sequence)
ParameterYamlLoader.add_constructor(_MAP_TAG, _construct_mapping)
ParameterYamlLoader.add_constructor(None, _construct_any)


def load_parameter_yaml(text: str, source: str = "params_file") -> Any:
    """Parse a ROS 2 parameter file's text as rcl does.

    Raises:
        ParameterError: The text is not valid YAML or breaks one of rcl's rules (named with ``source``).
    """
    try:
        return yaml.load(text, Loader=ParameterYamlLoader)  # a SafeLoader subclass: no arbitrary objects
    except yaml.YAMLError as err:
        raise ParameterError("params_file", source, f"a ROS 2 parameter file ({' '.join(str(err).split())})") \
            from None


class _ParameterYamlDumper(yaml.SafeDumper):
    """Writes a scalar plain only if rcl reads the plain text back as the same type, and no alias (rcl has none)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True

    def resolve(self, kind: type[yaml.Node], value: str, implicit: tuple[bool, bool]) -> str:
        if kind is not yaml.ScalarNode:
            return _SEQ_TAG if kind is yaml.SequenceNode else _MAP_TAG
        if not implicit[0]:  # quoted: a string to rcl
            return _STR_TAG
        typed = ros_scalar(value) if value else None
        return {bool: "tag:yaml.org,2002:bool", int: "tag:yaml.org,2002:int",
                float: "tag:yaml.org,2002:float", str: _STR_TAG}.get(type(typed), "tag:yaml.org,2002:null")


def dump_parameter_yaml(document: Any) -> str:
    """YAML text of ``document`` that rcl (and :func:`load_parameter_yaml`) reads back as written.

    Raises:
        ParameterError: A value rcl cannot hold: not a bool, an int64, a float, a string, a
            list of one of them or a map with string keys.
    """
    _check_dumpable(document, "")
    return yaml.dump(document, Dumper=_ParameterYamlDumper, sort_keys=False, allow_unicode=True)


def _check_dumpable(value: object, name: str) -> None:
    if isinstance(value, dict):
        for key, item in value.items():
            if not isinstance(key, str):
                raise ParameterError(f"{name}{key!r}", key, "a string parameter name")
            _check_dumpable(item, f"{name}{key}.")
        return
    allowed = "a bool, an int64, a float, a string or a list of one of them"
    items = value if isinstance(value, list) else [value]
    if len({type(item) for item in items}) > 1:
        raise ParameterError(name.rstrip("."), value, allowed)
    for item in items:
        if isinstance(item, int) and not isinstance(item, bool) and not _INT64[0] <= item <= _INT64[1]:
            raise ParameterError(name.rstrip("."), value, allowed)
        if not isinstance(item, (bool, int, float, str)):
            raise ParameterError(name.rstrip("."), value, allowed)
