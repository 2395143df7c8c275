"""ROS 2 launch files in the YAML frontend format, parsed into node specifications.

``ros2 launch`` is not installable everywhere this project runs, so the ``rz``
runner reads the same files itself.  It accepts a subset of the format, and
everything it accepts is valid for ``ros2 launch`` on a full ROS 2 Jazzy install
with the same meaning.  Everything outside the subset raises :class:`LaunchError`
naming the file, the entity and what is allowed, so a file never silently means
something else here than there.

The subset::

    launch:                                   # root: a list of entities
    - arg: {name: ns, default: fl, description: corner}
    - let: {name: rate, value: "50.0"}
    - node:
        pkg: rz_observer                      # required here (the runner maps pkg/exec to a module)
        exec: observer                        # required
        name: observer
        namespace: $(var ns)
        output: screen                        # screen | log | both (default log)
        args: --verbose                       # split like a command line
        ros_args: --log-level info            # placed after --ros-args
        param:
        - from: $(find-pkg-share rz_bringup)/config/observer.yaml
        - {name: rate_hz, value: $(var rate)}  # substituted strings are typed by YAML rules
        - {name: topics, value: [/a, /b]}
        - name: gains                         # nested names become gains.kp
          param: [{name: kp, value: 1.5}]
        remap: [{from: travel, to: /fl/travel}]
        if: $(var observe)                    # if / unless on every entity: true|false|1|0
    - group:                                  # a list of children, or {if|unless, children}
      - push-ros-namespace: {namespace: sim}  # also push_ros_namespace
      - node: ...
    - include:
        file: $(find-pkg-share rz_bringup)/launch/corner.launch.yaml
        arg: [{name: ns, value: fr}]

Substitutions, nestable and concatenable inside any string: ``$(var name)``,
``$(var name default)``, ``$(env NAME)``, ``$(env NAME default)``,
``$(find-pkg-share pkg)`` and ``$(dirname)`` (directory of the current file).

Semantics follow ``launch`` / ``launch_ros`` (Jazzy):

* The caller's arguments and an include's ``arg`` list become launch
  configurations; ``arg`` applies its default only when the name is not set yet.
  An ``arg`` without default must be given explicitly to its file (by the caller
  for the root file, by the include's ``arg`` list for an included file).
* ``group`` scopes configurations and the pushed namespace; ``include`` does not
  (what an included file sets stays visible after it, as in ``ros2 launch``).
* Namespaces compose like ``launch_ros``: ``/fl`` then ``sim`` gives ``/fl/sim``;
  an absolute namespace replaces the pushed one.
* A parameter value written as a plain string stays a string; a string holding a
  substitution is evaluated and then typed by YAML rules (``"50.0"`` -> 50.0,
  ``"true"`` -> True, ``"[a, b]"`` -> ``["a", "b"]``).  Literal lists must be uniform.
* The whole file is checked when it is loaded, including branches whose condition
  turns out false; an included file is loaded when its ``include`` runs.
* Relative ``include`` files and parameter files are relative to the current
  working directory, as in ``ros2 launch``; prefer ``$(find-pkg-share ...)`` or
  ``$(dirname)``.

Known deviation: ``ros2 launch`` applies parameter files and ``name``/``value``
parameters in the order written; a :class:`NodeSpec` keeps files and values apart
and the runner passes the values last, so a value given *before* a file that sets
the same parameter wins here but loses under ``ros2 launch``.  Write values after
files (the usual style) and the two agree.
"""

from __future__ import annotations

import os
import re
import shlex
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Union

import yaml

__all__ = ["LaunchError", "NodeSpec", "ParamValue", "parse_launch"]

ParamValue = Union[bool, int, float, str, list[bool], list[int], list[float], list[str]]
"""A ROS parameter value: a scalar or a uniform, non-empty list of scalars."""

_OUTPUTS = ("screen", "log", "both")
_SUBSTITUTION_ARITY: dict[str, tuple[int, int]] = {
    "var": (1, 2),
    "env": (1, 2),
    "find-pkg-share": (1, 1),
    "dirname": (0, 0),
}
_ENTITIES = ("arg", "let", "node", "group", "include", "push-ros-namespace", "push_ros_namespace")
_CONDITION_KEYS = ("if", "unless")
_NODE_KEYS = ("pkg", "exec", "name", "namespace", "output", "args", "ros_args", "param", "remap", *_CONDITION_KEYS)
_ROS_NAMESPACE = "ros_namespace"  # the launch configuration push-ros-namespace sets, as in launch_ros
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_-]*")
_ESCAPED = re.compile(r"\\(.)")
_NODE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NAMESPACE_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class LaunchError(Exception):
    """A launch file uses something outside the supported subset, or is invalid.

    Attributes:
        message: What was wrong, with the offending value and what is allowed.
        file: The launch file, if the error belongs to one.
        entity: Where in the file, for example ``launch[2].group[0].node``.
    """

    def __init__(self, message: str, *, file: str | os.PathLike[str] | None = None, entity: str | None = None) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.entity = entity
        where = ": ".join(part for part in (self.file, entity) if part)
        super().__init__(f"{where}: {message}" if where else message)


@dataclass(frozen=True)
class NodeSpec:
    """One node to start, with every substitution resolved.

    Attributes:
        pkg: ROS package of the executable.
        executable: Executable name inside the package (``exec`` in the file).
        name: Node name (``__node`` remap), or None to keep the node's own default.
        namespace: Absolute namespace (``__ns`` remap), or None when neither the node
            nor an enclosing ``push-ros-namespace`` set one.
        args: Command-line arguments placed before ``--ros-args``.
        params_files: Absolute paths of ``--params-file`` files, in order.
        params: Parameter overrides, dotted name -> value, in order.
        remaps: ``(from, to)`` remapping rules, in order.
        ros_args: Extra arguments placed after ``--ros-args``.
        output: ``screen``, ``log`` or ``both``.
    """

    pkg: str
    executable: str
    name: str | None = None
    namespace: str | None = None
    args: tuple[str, ...] = ()
    params_files: tuple[Path, ...] = ()
    params: dict[str, ParamValue] = field(default_factory=dict)
    remaps: tuple[tuple[str, str], ...] = ()
    ros_args: tuple[str, ...] = ()
    output: str = "log"

    @property
    def fqn(self) -> str:
        """Fully qualified node name, ``<namespace>/<name>``; the executable stands in for a missing name."""
        base = self.name if self.name is not None else self.executable
        namespace = self.namespace or "/"
        return f"{namespace.rstrip('/')}/{base}"


# --------------------------------------------------------------------------- substitutions


@dataclass(frozen=True)
class _Text:
    text: str


@dataclass(frozen=True)
class _Subst:
    name: str
    args: tuple[tuple[_Text | _Subst, ...], ...]


_Part = Union[_Text, _Subst]
_Template = tuple[_Part, ...]


class _SyntaxProblem(Exception):
    def __init__(self, message: str, column: int | None = None) -> None:
        super().__init__(message)
        self.column = column


class _SubstitutionSyntax:
    """Recursive-descent reader of the launch frontend substitution grammar.

    Outside substitutions, ``$`` must start ``$(`` or be escaped as ``\\$``, and a
    backslash escapes the next character.  Inside ``$(name arg ...)`` arguments are
    separated by single spaces; an argument is either unquoted (no spaces, no
    unescaped quotes or parentheses) or a whole single- or double-quoted string.
    """

    def __init__(self, source: str) -> None:
        self.source = source
        self.pos = 0

    def template(self) -> _Template:
        if not self.source:
            return (_Text(""),)
        parts: list[_Part] = []
        start = 0
        while self.pos < len(self.source):
            if self._is_dollar():
                self._flush(parts, start)
                parts.append(self._substitution(None))
                start = self.pos
            else:
                self.pos += 1
        self._flush(parts, start)
        return tuple(parts)

    def _escaped(self, pos: int) -> bool:
        return pos > 0 and self.source[pos - 1] == "\\"

    def _is_dollar(self) -> bool:
        """True at an unescaped ``$(``; raises at an unescaped ``$`` that starts nothing."""
        if self.source[self.pos] != "$" or self._escaped(self.pos):
            return False
        if self.source.startswith("$(", self.pos):
            return True
        raise _SyntaxProblem("'$' must start a substitution '$(...)' or be escaped as '\\$'", self.pos)

    def _flush(self, parts: list[_Part], start: int) -> None:
        if self.pos > start:
            parts.append(_Text(_ESCAPED.sub(r"\1", self.source[start : self.pos])))

    def _peek(self) -> str:
        return self.source[self.pos] if self.pos < len(self.source) else ""

    def _substitution(self, quote: str | None) -> _Subst:
        opened = self.pos
        self.pos += 2
        match = _IDENTIFIER.match(self.source, self.pos)
        if match is None:
            raise _SyntaxProblem("expected a substitution name after '$('", self.pos)
        name = match.group()
        self.pos = match.end()
        args: list[_Template] = []
        while self._peek() == " ":
            self.pos += 1
            args.append(self._argument(quote))
        if self._peek() != ")":
            raise _SyntaxProblem(
                f"expected ')' closing '$({name}' opened at column {opened} (arguments are separated by single spaces)",
                self.pos,
            )
        self.pos += 1
        return _Subst(name, tuple(args))

    def _argument(self, quote: str | None) -> _Template:
        if quote is None and self._peek() in ("'", '"'):
            return self._quoted(self._peek())
        special = "()'\"" if quote is None else f"(){quote}"
        parts: list[_Part] = []
        start = self.pos
        while self.pos < len(self.source):
            char = self.source[self.pos]
            if char == " " or (char == ")" and not self._escaped(self.pos)):
                break
            if self._is_dollar():
                self._flush(parts, start)
                parts.append(self._substitution(quote))
                start = self.pos
                continue
            if char in special and not self._escaped(self.pos):
                raise _SyntaxProblem(
                    f"unexpected {char!r} in a substitution argument; quote the argument or escape it with '\\'",
                    self.pos,
                )
            self.pos += 1
        self._flush(parts, start)
        if not parts:
            raise _SyntaxProblem("empty substitution argument", self.pos)
        return tuple(parts)

    def _quoted(self, quote: str) -> _Template:
        opened = self.pos
        self.pos += 1
        parts: list[_Part] = []
        start = self.pos
        while True:
            if self.pos >= len(self.source):
                raise _SyntaxProblem(f"unterminated {quote} quote opened at column {opened}", self.pos)
            char = self.source[self.pos]
            if char == quote and not self._escaped(self.pos):
                break
            if self._is_dollar():
                self._flush(parts, start)
                parts.append(self._substitution(quote))
                start = self.pos
                continue
            self.pos += 1
        self._flush(parts, start)
        self.pos += 1
        return tuple(parts) if parts else (_Text(""),)


def _is_literal(template: _Template) -> bool:
    return len(template) == 1 and isinstance(template[0], _Text)


def _check_substitutions(template: _Template) -> None:
    for part in template:
        if isinstance(part, _Subst):
            if part.name not in _SUBSTITUTION_ARITY:
                supported = ", ".join(f"$({n} ...)" for n in _SUBSTITUTION_ARITY)
                raise _SyntaxProblem(f"unsupported substitution '$({part.name} ...)'; supported: {supported}")
            low, high = _SUBSTITUTION_ARITY[part.name]
            if not low <= len(part.args) <= high:
                expected = str(low) if low == high else f"{low} or {high}"
                raise _SyntaxProblem(f"'$({part.name})' takes {expected} argument(s), got {len(part.args)}")
            for arg in part.args:
                _check_substitutions(arg)


# --------------------------------------------------------------------------- the loaded file


@dataclass(frozen=True)
class _Condition:
    unless: bool
    expression: _Template
    text: str


@dataclass(frozen=True)
class _Arg:
    where: str
    condition: _Condition | None
    name: str
    default: _Template | None
    description: str


@dataclass(frozen=True)
class _Let:
    where: str
    condition: _Condition | None
    name: _Template
    value: _Template


@dataclass(frozen=True)
class _PushNamespace:
    where: str
    condition: _Condition | None
    namespace: _Template


@dataclass(frozen=True)
class _Deferred:
    """A parameter value holding substitutions: evaluated, then typed by YAML rules."""

    template: _Template
    text: str


_LiteralScalar = Union[bool, int, float, str]
_ValueItem = Union[_LiteralScalar, _Deferred]


@dataclass(frozen=True)
class _ParamFile:
    where: str
    path: _Template


@dataclass(frozen=True)
class _Param:
    where: str
    name: tuple[_Template, ...]
    value: _ValueItem | tuple[_ValueItem, ...]


@dataclass(frozen=True)
class _Node:
    where: str
    condition: _Condition | None
    pkg: _Template
    executable: _Template
    name: _Template | None
    namespace: _Template | None
    output: _Template | None
    args: tuple[_Template, ...]
    ros_args: tuple[_Template, ...]
    params: tuple[_ParamFile | _Param, ...]
    remaps: tuple[tuple[_Template, _Template], ...]


@dataclass(frozen=True)
class _Group:
    where: str
    condition: _Condition | None
    children: tuple[_Action, ...]


@dataclass(frozen=True)
class _Include:
    where: str
    condition: _Condition | None
    file: _Template
    args: tuple[tuple[_Template, _Template], ...]


_Action = Union[_Arg, _Let, _PushNamespace, _Node, _Group, _Include]


def _describe(value: object) -> str:
    return f"{type(value).__name__} {value!r}"


class _Loader:
    """Reads one file into actions, checking everything that does not need the context."""

    def __init__(self, file: Path) -> None:
        self.file = file

    def error(self, where: str, message: str) -> LaunchError:
        return LaunchError(message, file=self.file, entity=where)

    def load(self) -> tuple[_Action, ...]:
        try:
            text = self.file.read_text(encoding="utf-8")
        except OSError as exc:
            raise LaunchError(f"cannot read the launch file: {exc.strerror or exc}", file=self.file) from exc
        try:
            tree = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise LaunchError(f"not valid YAML: {exc}", file=self.file) from exc
        if not isinstance(tree, dict) or list(tree) != ["launch"]:
            found = sorted(tree) if isinstance(tree, dict) else type(tree).__name__
            raise LaunchError(f"the root must be a mapping with the single key 'launch', got {found}", file=self.file)
        return self.children(tree["launch"], "launch")

    def children(self, value: object, where: str) -> tuple[_Action, ...]:
        if not isinstance(value, list):
            raise self.error(where, f"expected a list of entities, got {_describe(value)}")
        return tuple(self.entity(item, f"{where}[{index}]") for index, item in enumerate(value))

    def entity(self, item: object, where: str) -> _Action:
        if not isinstance(item, dict) or len(item) != 1:
            raise self.error(where, f"each entity must be a mapping with exactly one key (its type), got {item!r}")
        (kind, body), = item.items()
        where = f"{where}.{kind}"
        if kind == "group":
            return self.group(body, where)
        if kind not in _ENTITIES:
            raise self.error(where, f"unsupported entity {kind!r}; supported: {', '.join(_ENTITIES)}")
        if kind == "node":
            return self.node(body, where)
        if kind == "arg":
            attrs = self.attrs(body, where, ("name", "default", "description", *_CONDITION_KEYS))
            default = self.string(attrs, "default", where)
            return _Arg(where, self.condition(attrs, where), self.required(attrs, "name", where),
                        None if default is None else self.template(default, where),
                        self.string(attrs, "description", where) or "no description given")
        if kind == "let":
            attrs = self.attrs(body, where, ("name", "value", *_CONDITION_KEYS))
            return _Let(where, self.condition(attrs, where), self.template(self.required(attrs, "name", where), where),
                        self.template(self.required(attrs, "value", where), where))
        if kind == "include":
            attrs = self.attrs(body, where, ("file", "arg", *_CONDITION_KEYS))
            pairs = self.pairs(attrs, "arg", ("name", "value"), where)
            return _Include(where, self.condition(attrs, where),
                            self.template(self.required(attrs, "file", where), where), pairs)
        attrs = self.attrs(body, where, ("namespace", *_CONDITION_KEYS))
        return _PushNamespace(where, self.condition(attrs, where),
                              self.template(self.required(attrs, "namespace", where), where))

    def group(self, body: object, where: str) -> _Group:
        if isinstance(body, list):
            return _Group(where, None, self.children(body, where))
        attrs = self.attrs(body, where, ("children", *_CONDITION_KEYS))
        if "children" not in attrs:
            raise self.error(where, "a group is a list of entities, or a mapping with 'children' (and 'if'/'unless')")
        return _Group(where, self.condition(attrs, where), self.children(attrs["children"], where))

    def node(self, body: object, where: str) -> _Node:
        attrs = self.attrs(body, where, _NODE_KEYS)
        optional = {key: self.string(attrs, key, where) for key in ("name", "namespace", "output", "args", "ros_args")}
        return _Node(
            where=where,
            condition=self.condition(attrs, where),
            pkg=self.template(self.required(attrs, "pkg", where), where),
            executable=self.template(self.required(attrs, "exec", where), where),
            name=None if optional["name"] is None else self.template(optional["name"], where),
            namespace=None if optional["namespace"] is None else self.template(optional["namespace"], where),
            output=None if optional["output"] is None else self.template(optional["output"], where),
            args=self.cmdline(optional["args"], where),
            ros_args=self.cmdline(optional["ros_args"], where),
            params=self.params(attrs, where),
            remaps=self.pairs(attrs, "remap", ("from", "to"), where),
        )

    def params(self, attrs: dict[str, object], where: str) -> tuple[_ParamFile | _Param, ...]:
        out: list[_ParamFile | _Param] = []
        for index, item in enumerate(self.entity_list(attrs, "param", where)):
            at = f"{where}.param[{index}]"
            if "from" in item:
                if "name" in item:
                    raise self.error(at, "'name' and 'from' are mutually exclusive in a param")
                self.attrs(item, at, ("from",))
                out.append(_ParamFile(at, self.template(self.required(item, "from", at), at)))
            elif "name" in item:
                out.extend(self.named_params(item, at, ()))
            else:
                raise self.error(at, f"a param needs 'name' (with 'value' or nested 'param') or 'from', got {item!r}")
        return tuple(out)

    def named_params(self, item: dict[str, object], where: str, prefix: tuple[_Template, ...]) -> list[_Param]:
        attrs = self.attrs(item, where, ("name", "value", "param"))
        name = (*prefix, self.template(self.required(attrs, "name", where), where))
        has_value, has_nested = attrs.get("value") is not None, "param" in attrs
        if has_value == has_nested:
            raise self.error(where, "a named param needs exactly one of 'value' or nested 'param'")
        if has_value:
            return [_Param(where, name, self.param_value(attrs["value"], where))]
        out: list[_Param] = []
        for index, nested in enumerate(self.entity_list(attrs, "param", where)):
            out.extend(self.named_params(nested, f"{where}.param[{index}]", name))
        return out

    def param_value(self, raw: object, where: str) -> _ValueItem | tuple[_ValueItem, ...]:
        if isinstance(raw, list):
            if not raw:
                raise self.error(where, "a param value cannot be an empty list (ROS cannot tell its type)")
            items = tuple(self.scalar_value(item, where) for item in raw)
            literal_types = {type(item) for item in items if not isinstance(item, _Deferred)}
            if len(literal_types) > 1:
                names = ", ".join(sorted(t.__name__ for t in literal_types))
                raise self.error(where, f"list param values must be uniform, got a mix of {names}: {raw!r}")
            return items
        return self.scalar_value(raw, where)

    def scalar_value(self, raw: object, where: str) -> _ValueItem:
        if isinstance(raw, str):
            template = self.template(raw, where)
            return template[0].text if _is_literal(template) else _Deferred(template, raw)  # type: ignore[union-attr]
        if isinstance(raw, (bool, int, float)):
            return raw
        raise self.error(where, f"a param value must be a string, integer, float, boolean or a list of them, "
                                f"got {_describe(raw)}")

    # ---- attribute helpers

    def attrs(self, body: object, where: str, allowed: Sequence[str]) -> dict[str, object]:
        if not isinstance(body, dict):
            raise self.error(where, f"expected a mapping of attributes, got {_describe(body)}")
        unknown = sorted(str(key) for key in body if key not in allowed)
        if unknown:
            raise self.error(where, f"unknown key(s) {', '.join(repr(k) for k in unknown)}; "
                                    f"allowed keys: {', '.join(sorted(allowed))}")
        return body

    def string(self, attrs: dict[str, object], key: str, where: str) -> str | None:
        if key not in attrs:
            return None
        value = attrs[key]
        if not isinstance(value, str):
            raise self.error(where, f"attribute {key!r} must be a string, got {_describe(value)}; "
                                    f"quote it in the YAML, e.g. {key}: \"{value}\"")
        return value

    def required(self, attrs: dict[str, object], key: str, where: str) -> str:
        value = self.string(attrs, key, where)
        if value is None:
            raise self.error(where, f"missing required key {key!r}")
        return value

    def entity_list(self, attrs: dict[str, object], key: str, where: str) -> list[dict[str, object]]:
        if key not in attrs:
            return []
        value = attrs[key]
        if not isinstance(value, list) or not value or not all(isinstance(item, dict) for item in value):
            raise self.error(where, f"{key!r} must be a non-empty list of mappings, got {value!r}")
        return value

    def pairs(self, attrs: dict[str, object], key: str, fields: tuple[str, str],
              where: str) -> tuple[tuple[_Template, _Template], ...]:
        out = []
        for index, item in enumerate(self.entity_list(attrs, key, where)):
            at = f"{where}.{key}[{index}]"
            self.attrs(item, at, fields)
            out.append((self.template(self.required(item, fields[0], at), at),
                        self.template(self.required(item, fields[1], at), at)))
        return tuple(out)

    def condition(self, attrs: dict[str, object], where: str) -> _Condition | None:
        if_text, unless_text = self.string(attrs, "if", where), self.string(attrs, "unless", where)
        if if_text is not None and unless_text is not None:
            raise self.error(where, "'if' and 'unless' cannot be used together")
        if if_text is not None:
            return _Condition(False, self.template(if_text, where), if_text)
        if unless_text is not None:
            return _Condition(True, self.template(unless_text, where), unless_text)
        return None

    def template(self, text: str, where: str) -> _Template:
        try:
            template = _SubstitutionSyntax(text).template()
            _check_substitutions(template)
        except _SyntaxProblem as exc:
            at = "" if exc.column is None else f" at column {exc.column}"
            raise self.error(where, f"in {text!r}{at}: {exc}") from None
        return template

    def cmdline(self, text: str | None, where: str) -> tuple[_Template, ...]:
        """Split a command line the way launch's ExecuteProcess does: only literal text is split."""
        if text is None:
            return ()
        result: list[_Template] = []
        current: list[_Part] = []

        def close() -> None:
            nonlocal current
            result.append(tuple(current))
            current = []

        for part in self.template(text, where):
            if isinstance(part, _Subst):
                current.append(part)
                continue
            try:
                tokens = shlex.split(part.text)
            except ValueError as exc:
                raise self.error(where, f"cannot split {text!r} like a command line: {exc}") from None
            if not tokens:
                close()
                continue
            if part.text[0].isspace() and current:
                close()
            current.append(_Text(tokens[0]))
            if len(tokens) > 1:
                close()
                current.append(_Text(tokens[-1]))
            if len(tokens) > 2:
                result.extend((_Text(token),) for token in tokens[1:-1])
            if part.text[-1].isspace():
                close()
        if current:
            result.append(tuple(current))
        return tuple(result)


# --------------------------------------------------------------------------- evaluation


@dataclass
class _Context:
    configurations: dict[str, str]
    environ: Mapping[str, str]
    find_package_share: Callable[[str], Path]
    file: Path
    given: frozenset[str]
    includes: tuple[Path, ...]
    conditional: bool = False

    def error(self, where: str, message: str) -> LaunchError:
        return LaunchError(message, file=self.file, entity=where)

    def scoped(self) -> _Context:
        return _Context(dict(self.configurations), self.environ, self.find_package_share, self.file,
                        self.given, self.includes, self.conditional)


def _perform(template: _Template, ctx: _Context, where: str) -> str:
    return "".join(_perform_part(part, ctx, where) for part in template)


def _perform_part(part: _Part, ctx: _Context, where: str) -> str:
    if isinstance(part, _Text):
        return part.text
    args = [_perform(arg, ctx, where) for arg in part.args]
    if part.name == "var":
        if args[0] in ctx.configurations:
            return ctx.configurations[args[0]]
        if len(args) == 2:
            return args[1]
        known = ", ".join(sorted(ctx.configurations)) or "none"
        raise ctx.error(where, f"$(var {args[0]}): launch configuration {args[0]!r} does not exist; set here: {known}")
    if part.name == "env":
        if args[0] in ctx.environ:
            return ctx.environ[args[0]]
        if len(args) == 2:
            return args[1]
        raise ctx.error(where, f"$(env {args[0]}): environment variable {args[0]!r} is not set and has no default")
    if part.name == "find-pkg-share":
        try:
            return str(ctx.find_package_share(args[0]))
        except (LaunchError, LookupError, OSError) as exc:
            raise ctx.error(where, f"$(find-pkg-share {args[0]}): {exc}") from exc
    return str(ctx.file.parent)  # dirname


def _test_condition(condition: _Condition | None, ctx: _Context, where: str) -> bool:
    if condition is None:
        return True
    value = _perform(condition.expression, ctx, where).strip().lower()
    if value in ("true", "1"):
        result = True
    elif value in ("false", "0"):
        result = False
    else:
        key = "unless" if condition.unless else "if"
        raise ctx.error(where, f"{key} {condition.text!r} evaluated to {value!r}; "
                               f"allowed: true, false, 1, 0 (case-insensitive)")
    return result != condition.unless


def _prefix_namespace(base: str | None, namespace: str | None) -> str | None:
    """launch_ros composition: a relative namespace goes under the base, an absolute one replaces it."""
    if base is None and namespace is None:
        return None
    if namespace is None:
        combined = base or ""
    elif not base or namespace.startswith("/"):
        combined = namespace
    else:
        combined = ("" if base == "/" else base) + "/" + namespace
    if combined != "/":
        combined = combined.rstrip("/")
    return combined if combined.startswith("/") else "/" + combined


def _check_namespace(namespace: str, ctx: _Context, where: str) -> None:
    tokens = namespace[1:].split("/") if namespace != "/" else []
    if any(not _NAMESPACE_TOKEN.fullmatch(token) for token in tokens) or len(namespace) > 255:
        raise ctx.error(where, f"invalid namespace {namespace!r}: tokens separated by single '/', each of letters, "
                               "digits and '_' not starting with a digit, at most 255 characters")


def _infer(text: str, name: str, ctx: _Context, where: str) -> ParamValue:
    """Type a substituted parameter value by YAML rules, as launch_ros does."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ctx.error(where, f"parameter {name!r}: value {text!r} is not valid YAML") from None
    if type(value) in (bool, int, float, str):
        return value  # type: ignore[no-any-return]
    if isinstance(value, list) and value and len({type(item) for item in value}) == 1 \
            and type(value[0]) in (bool, int, float, str):
        return value
    raise ctx.error(where, f"parameter {name!r}: value {text!r} evaluates to {value!r}; allowed: a string, "
                           "integer, float, boolean or a non-empty uniform list of them")


def _evaluate_value(value: _ValueItem | tuple[_ValueItem, ...], name: str, ctx: _Context, where: str) -> ParamValue:
    if not isinstance(value, tuple):
        return _evaluate_item(value, name, ctx, where)
    items = [_evaluate_item(item, name, ctx, where) for item in value]
    if any(isinstance(item, list) for item in items) or len({type(item) for item in items}) != 1:
        raise ctx.error(where, f"parameter {name!r}: list {items!r} must hold scalars of one type")
    return items  # type: ignore[return-value]


def _evaluate_item(item: _ValueItem, name: str, ctx: _Context, where: str) -> ParamValue:
    if isinstance(item, _Deferred):
        return _infer(_perform(item.template, ctx, where), name, ctx, where)
    return item


def _build_node(node: _Node, ctx: _Context) -> NodeSpec:
    where = node.where
    name = None if node.name is None else _perform(node.name, ctx, where)
    if name is not None and not (_NODE_NAME.fullmatch(name) and len(name) <= 255):
        raise ctx.error(where, f"invalid node name {name!r}: letters, digits and '_', not starting with a digit")
    own_namespace = None if node.namespace is None else _perform(node.namespace, ctx, where)
    namespace = _prefix_namespace(ctx.configurations.get(_ROS_NAMESPACE), own_namespace)
    if namespace is not None:
        _check_namespace(namespace, ctx, where)
    output = "log" if node.output is None else _perform(node.output, ctx, where)
    if output not in _OUTPUTS:
        raise ctx.error(where, f"output {output!r} is not supported; allowed: {', '.join(_OUTPUTS)}")
    files: list[Path] = []
    params: dict[str, ParamValue] = {}
    for param in node.params:
        if isinstance(param, _ParamFile):
            path = Path(_perform(param.path, ctx, param.where))
            path = path if path.is_absolute() else Path.cwd() / path
            if not path.is_file():
                raise ctx.error(param.where, f"parameter file {str(path)!r} does not exist")
            files.append(path)
        else:
            dotted = ".".join(_perform(part, ctx, param.where) for part in param.name)
            if not dotted or any(not piece for piece in dotted.split(".")):
                raise ctx.error(param.where, f"invalid parameter name {dotted!r}")
            params[dotted] = _evaluate_value(param.value, dotted, ctx, param.where)
    return NodeSpec(
        pkg=_perform(node.pkg, ctx, where),
        executable=_perform(node.executable, ctx, where),
        name=name,
        namespace=namespace,
        args=tuple(_perform(arg, ctx, where) for arg in node.args),
        params_files=tuple(files),
        params=params,
        remaps=tuple((_perform(src, ctx, where), _perform(dst, ctx, where)) for src, dst in node.remaps),
        ros_args=tuple(_perform(arg, ctx, where) for arg in node.ros_args),
        output=output,
    )


def _run(actions: Sequence[_Action], ctx: _Context, out: list[NodeSpec]) -> None:
    for action in actions:
        if not _test_condition(action.condition, ctx, action.where):
            continue
        if isinstance(action, _Node):
            out.append(_build_node(action, ctx))
        elif isinstance(action, _Arg):
            _declare(action, ctx)
        elif isinstance(action, _Let):
            ctx.configurations[_perform(action.name, ctx, action.where)] = _perform(action.value, ctx, action.where)
        elif isinstance(action, _PushNamespace):
            pushed = _perform(action.namespace, ctx, action.where)
            combined = _prefix_namespace(ctx.configurations.get(_ROS_NAMESPACE), pushed)
            assert combined is not None  # pushed is never None
            _check_namespace(combined, ctx, action.where)
            ctx.configurations[_ROS_NAMESPACE] = combined
        elif isinstance(action, _Group):
            inner = ctx.scoped()
            inner.conditional = ctx.conditional or action.condition is not None
            _run(action.children, inner, out)
        else:
            _include(action, ctx, out)


def _declare(arg: _Arg, ctx: _Context) -> None:
    if arg.default is None:
        conditional = ctx.conditional or arg.condition is not None
        if not conditional and arg.name not in ctx.given:
            given = ", ".join(sorted(ctx.given))
            raise ctx.error(arg.where, f"missing required argument {arg.name!r} (description: {arg.description!r}), "
                                       f"given: [{given}]")
        if arg.name not in ctx.configurations:
            raise ctx.error(arg.where, f"required argument {arg.name!r} (description: {arg.description!r}) "
                                       "was not provided")
    elif arg.name not in ctx.configurations:
        ctx.configurations[arg.name] = _perform(arg.default, ctx, arg.where)


def _include(include: _Include, ctx: _Context, out: list[NodeSpec]) -> None:
    where = include.where
    path = Path(os.path.abspath(_perform(include.file, ctx, where)))
    if path.suffix in (".py", ".xml"):
        raise ctx.error(where, f"cannot include {str(path)!r}: only YAML launch files are supported")
    if path in ctx.includes:
        chain = " -> ".join(str(p) for p in (*ctx.includes, path))
        raise ctx.error(where, f"include cycle: {chain}")
    names = [_perform(name, ctx, where) for name, _ in include.args]
    for name, (_, value) in zip(names, include.args):
        ctx.configurations[name] = _perform(value, ctx, where)
    actions = _Loader(path).load()
    # Unscoped, as IncludeLaunchDescription: the included file shares the configurations.
    inner = _Context(ctx.configurations, ctx.environ, ctx.find_package_share, path, frozenset(names),
                     (*ctx.includes, path))
    _run(actions, inner, out)


def parse_launch(
    path: str | os.PathLike[str],
    arguments: Mapping[str, str],
    find_package_share: Callable[[str], Path],
    *,
    environ: Mapping[str, str] | None = None,
) -> list[NodeSpec]:
    """Parse a YAML launch file into the nodes it starts.

    Args:
        path: The launch file (relative paths are relative to the working directory).
        arguments: Launch arguments, as ``name:=value`` on the ``ros2 launch`` command line.
        find_package_share: Resolves ``$(find-pkg-share pkg)`` to the package's share directory;
            may raise :class:`LaunchError` or :class:`LookupError` for an unknown package.
        environ: Environment for ``$(env ...)``; defaults to ``os.environ``.

    Returns:
        The node specifications, in the order the file starts them.

    Raises:
        LaunchError: The file is unreadable, invalid, or uses something outside the supported subset.
    """
    for name, value in arguments.items():
        if not isinstance(value, str):
            raise LaunchError(f"launch argument {name!r} must be a string, got {_describe(value)}")
    root = Path(os.path.abspath(path))
    ctx = _Context(dict(arguments), os.environ if environ is None else environ, find_package_share, root,
                   frozenset(arguments), (root,))
    out: list[NodeSpec] = []
    _run(_Loader(root).load(), ctx, out)
    return out
