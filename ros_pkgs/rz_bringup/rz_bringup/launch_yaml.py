"""ROS 2 launch files in the YAML frontend format, parsed into node specifications.

``ros2 launch`` is not installable everywhere this project runs, so the ``rz``
runner reads the shipped files (``graph.launch.yaml``, ``corner.launch.yaml``)
itself.  It accepts what those files use, with the meaning ``ros2 launch`` (Jazzy)
gives it, and refuses everything else with :class:`LaunchError` naming the file,
the entity and what is allowed, so a file never silently means something else
here than there.  The subset::

    launch:                                      # root: a list of entities
    - arg: {name: corner, default: fl, description: corner}  # top level only; no default: required
    - group:                                     # a list of entities; scopes the pushed namespace
      - push-ros-namespace: {namespace: $(var corner)}
      - node:
          pkg: rz_observer                       # required (the runner maps pkg/exec to a module)
          exec: observer                         # required
          name: observer
          args: --corners $(var corners)         # split at spaces; a substitution's value stays one word
          output: screen                         # screen | log | both (default log)
          if: $(var record)                      # or unless: started only if true (false); true/false/1/0
          param:                                 # files first, then name/value
          - from: $(find-pkg-share rz_bringup)/config/default.yaml
          - {name: wait_for, value: $(var wait_for)}

Substitutions: ``$(var NAME)`` (an argument declared above the use) and
``$(find-pkg-share PKG)``, anywhere in a string, not nested.  As in launch_ros, a
parameter value holding a substitution is evaluated and then typed by YAML rules
(``"0.0"`` -> 0.0, ``'["a:1"]'`` -> ``["a:1"]``), and a literal keeps its YAML type.
Namespaces compose like launch_ros: ``/fl`` then ``sim`` gives ``/fl/sim``; an
absolute namespace replaces the pushed one.  A relative parameter file is relative
to the working directory.  Every launch argument the caller gives must be declared
by the file (a misspelt name is an error, not a silent default).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml

__all__ = ["LaunchError", "NodeSpec", "ParamValue", "parse_launch"]

ParamValue = bool | int | float | str | list[bool] | list[int] | list[float] | list[str]
"""A ROS parameter value: a scalar or a uniform, non-empty list of scalars."""

_TOP_LEVEL = ("arg", "group", "node", "push-ros-namespace")
_IN_GROUP = ("group", "node", "push-ros-namespace")
_NODE_KEYS = ("pkg", "exec", "name", "args", "output", "param", "if", "unless")
_CONDITIONS = {"true": True, "1": True, "false": False, "0": False}  # launch's evaluate_condition_expression
_OUTPUTS = ("screen", "log", "both")
_SUPPORTED = "$(var NAME), $(find-pkg-share PKG)"
_SUBSTITUTION = re.compile(r"\$\(([^()]*)\)")
_HELD = re.compile(r"\0(\d+)\0")
_NODE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NAMESPACE = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")


class LaunchError(Exception):
    """A launch file uses something outside the supported subset, or is invalid.

    Attributes:
        message: What was wrong, with the offending value and what is allowed.
        file: The launch file, if the error belongs to one.
        entity: Where in the file, for example ``launch[4].group[0].node``.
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
        namespace: Absolute namespace (``__ns`` remap), or None when no enclosing
            ``push-ros-namespace`` set one.
        args: Command-line arguments placed before ``--ros-args``.
        params_files: Absolute paths of ``--params-file`` files, in order.
        params: Parameter values, name -> value, in order; they come after the files.
        output: ``screen``, ``log`` or ``both``.
    """

    pkg: str
    executable: str
    name: str | None = None
    namespace: str | None = None
    args: tuple[str, ...] = ()
    params_files: tuple[Path, ...] = ()
    params: dict[str, ParamValue] = field(default_factory=dict)
    output: str = "log"

    @property
    def fqn(self) -> str:
        """Fully qualified node name, ``<namespace>/<name>``; the executable stands in for a missing name."""
        base = self.name if self.name is not None else self.executable
        namespace = self.namespace or "/"
        return f"{namespace.rstrip('/')}/{base}"


def _describe(value: object) -> str:
    return f"{type(value).__name__} {value!r}"


class _Reader:
    """One pass over a file: each entity is checked and evaluated in the order written."""

    def __init__(self, file: Path, arguments: Mapping[str, str], find_package_share: Callable[[str], Path]) -> None:
        self.file = file
        self.given = dict(arguments)
        self.find_package_share = find_package_share
        self.values: dict[str, str] = {}  # declared arguments -> value
        self.nodes: list[NodeSpec] = []

    def error(self, where: str, message: str) -> LaunchError:
        return LaunchError(message, file=self.file, entity=where)

    def read(self) -> list[NodeSpec]:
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
        self.entities(tree["launch"], "launch", None, _TOP_LEVEL)
        undeclared = sorted(set(self.given) - set(self.values))
        if undeclared:
            raise LaunchError(f"launch argument(s) {', '.join(map(repr, undeclared))} not declared by the file; "
                              f"declared: {', '.join(self.values) or 'none'}", file=self.file)
        return self.nodes

    def entities(self, items: object, where: str, namespace: str | None, allowed: tuple[str, ...]) -> None:
        if not isinstance(items, list):
            raise self.error(where, f"expected a list of entities, got {_describe(items)}")
        for index, item in enumerate(items):
            at = f"{where}[{index}]"
            if not isinstance(item, dict) or len(item) != 1:
                raise self.error(at, f"each entity must be a mapping with exactly one key (its type), got {item!r}")
            (kind, body), = item.items()
            at = f"{at}.{kind}"
            if kind not in allowed:
                only = " ('arg' only at the top level)" if kind == "arg" else ""
                raise self.error(at, f"unsupported entity {kind!r}{only}; supported here: {', '.join(allowed)}")
            if kind == "arg":
                self.arg(body, at)
            elif kind == "group":  # the group's pushes end with it
                self.entities(body, at, namespace, _IN_GROUP)
            elif kind == "push-ros-namespace":
                attrs = self.attrs(body, at, ("namespace",))
                namespace = self.push(namespace, self.substitute(self.required(attrs, "namespace", at), at), at)
            else:
                spec = self.node(body, at, namespace)
                if self.condition(self.attrs(body, at, _NODE_KEYS), at):
                    self.nodes.append(spec)

    def arg(self, body: object, where: str) -> None:
        attrs = self.attrs(body, where, ("name", "default", "description"))
        name = self.required(attrs, "name", where)
        default = self.string(attrs, "default", where)
        description = self.string(attrs, "description", where) or "no description given"
        if name in self.values:
            raise self.error(where, f"argument {name!r} is declared twice")
        if name in self.given:
            self.values[name] = self.given[name]
        elif default is not None:
            self.values[name] = self.substitute(default, where)
        else:
            raise self.error(where, f"missing required argument {name!r} (description: {description!r}), "
                                    f"given: [{', '.join(sorted(self.given))}]")

    def push(self, base: str | None, pushed: str, where: str) -> str:
        """launch_ros composition: a relative namespace goes under the base, an absolute one replaces it."""
        combined = pushed if pushed.startswith("/") else f"{(base or '').rstrip('/')}/{pushed}"
        if combined != "/":
            combined = combined.rstrip("/")
        if combined != "/" and not (_NAMESPACE.fullmatch(combined) and len(combined) <= 255):
            raise self.error(where, f"invalid namespace {combined!r}: tokens separated by single '/', each of "
                                    "letters, digits and '_' not starting with a digit, at most 255 characters")
        return combined

    def node(self, body: object, where: str, namespace: str | None) -> NodeSpec:
        attrs = self.attrs(body, where, _NODE_KEYS)
        name = self.string(attrs, "name", where)
        name = None if name is None else self.substitute(name, where)
        if name is not None and not (_NODE_NAME.fullmatch(name) and len(name) <= 255):
            raise self.error(where, f"invalid node name {name!r}: letters, digits and '_', not starting with a digit")
        output = self.substitute(self.string(attrs, "output", where) or "log", where)
        if output not in _OUTPUTS:
            raise self.error(where, f"output {output!r} is not supported; allowed: {', '.join(_OUTPUTS)}")
        args = self.string(attrs, "args", where)
        files, params = self.params(attrs, where)
        return NodeSpec(
            pkg=self.substitute(self.required(attrs, "pkg", where), where),
            executable=self.substitute(self.required(attrs, "exec", where), where),
            name=name,
            namespace=namespace,
            args=() if args is None else self.command_line(args, where),
            params_files=files,
            params=params,
            output=output,
        )

    def condition(self, attrs: dict[str, object], where: str) -> bool:
        """A node's ``if`` / ``unless``: as launch's IfCondition, ``true``/``1`` or ``false``/``0``, any case."""
        started = True
        for key, wanted in (("if", True), ("unless", False)):
            text = self.string(attrs, key, where)
            if text is None:
                continue
            value = self.substitute(text, where)
            if value.lower() not in _CONDITIONS:
                raise self.error(where, f"{key}: {value!r} is not a condition; allowed: true, false, 1, 0 (any case)")
            started = started and _CONDITIONS[value.lower()] is wanted
        return started

    def params(self, attrs: dict[str, object], where: str) -> tuple[tuple[Path, ...], dict[str, ParamValue]]:
        items = attrs.get("param", [])
        # No 'param' key gives the empty list; a 'param' key must hold a non-empty list of mappings.
        if (not isinstance(items, list) or ("param" in attrs and not items)
                or not all(isinstance(i, dict) for i in items)):
            raise self.error(where, f"'param' must be a non-empty list of mappings, got {items!r}")
        files: list[Path] = []
        values: dict[str, ParamValue] = {}
        for index, item in enumerate(items):
            at = f"{where}.param[{index}]"
            if "from" in item:
                self.attrs(item, at, ("from",))
                if values:  # ros2 launch applies files and values in the order written; the runner passes files first
                    raise self.error(at, "a parameter file after a name/value parameter; write the files first")
                path = Path(self.substitute(self.required(item, "from", at), at))
                path = path if path.is_absolute() else Path.cwd() / path
                if not path.is_file():
                    raise self.error(at, f"parameter file {str(path)!r} does not exist")
                files.append(path)
                continue
            self.attrs(item, at, ("name", "value"))
            name = self.substitute(self.required(item, "name", at), at)
            if not all(name.split(".")):
                raise self.error(at, f"invalid parameter name {name!r}")
            if "value" not in item:
                raise self.error(at, "missing required key 'value'")
            values[name] = self.value(item["value"], name, at)
        return tuple(files), values

    def value(self, raw: object, name: str, where: str) -> ParamValue:
        if isinstance(raw, (bool, int, float)):
            return raw
        if not isinstance(raw, str):
            raise self.error(where, f"parameter {name!r}: a value must be a string, integer, float or boolean "
                                    f"(a list only through a substitution), got {_describe(raw)}")
        text = self.substitute(raw, where)
        if not _SUBSTITUTION.search(raw):
            return text  # a literal string stays a string
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise self.error(where, f"parameter {name!r}: value {text!r} is not valid YAML") from None
        scalar = (bool, int, float, str)
        if type(value) in scalar or (isinstance(value, list) and value and type(value[0]) in scalar
                                     and all(type(item) is type(value[0]) for item in value)):
            return value  # type: ignore[no-any-return]
        raise self.error(where, f"parameter {name!r}: value {text!r} evaluates to {value!r}; allowed: a string, "
                                "integer, float, boolean or a non-empty uniform list of them")

    def substitute(self, text: str, where: str) -> str:
        """Evaluate every substitution in ``text``; a value is never scanned again."""
        if "$" in _SUBSTITUTION.sub("", text):
            raise self.error(where, f"in {text!r}: '$' outside a substitution, or a nested substitution; "
                                    f"supported: {_SUPPORTED}")

        def evaluate(match: re.Match[str]) -> str:
            words = match[1].split(" ")
            if len(words) != 2 or words[0] not in ("var", "find-pkg-share") or not words[1]:
                raise self.error(where, f"in {text!r}: unsupported substitution {match[0]!r}; supported: {_SUPPORTED}")
            kind, argument = words
            if kind == "var":
                if argument not in self.values:
                    raise self.error(where, f"$(var {argument}): no argument {argument!r} is declared above; "
                                            f"declared: {', '.join(self.values) or 'none'}")
                return self.values[argument]
            try:
                return str(self.find_package_share(argument))
            except (LaunchError, LookupError, OSError) as exc:
                raise self.error(where, f"$(find-pkg-share {argument}): {exc}") from exc

        return _SUBSTITUTION.sub(evaluate, text)

    def command_line(self, text: str, where: str) -> tuple[str, ...]:
        """Split at spaces like launch's ExecuteProcess: only literal text is split, never a substituted value."""
        if any(char in text for char in "'\"\\"):
            raise self.error(where, f"args {text!r}: quotes and backslashes are not supported; words are "
                                    "separated by spaces")
        self.substitute(text, where)  # checks the syntax
        held: list[str] = []

        def hold(match: re.Match[str]) -> str:
            held.append(self.substitute(match[0], where))
            return f"\0{len(held) - 1}\0"

        words = _SUBSTITUTION.sub(hold, text).split()
        return tuple(_HELD.sub(lambda m: held[int(m[1])], word) for word in words)

    # ---- attribute helpers

    def attrs(self, body: object, where: str, allowed: tuple[str, ...]) -> dict[str, object]:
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


def parse_launch(
    path: str | os.PathLike[str],
    arguments: Mapping[str, str],
    find_package_share: Callable[[str], Path],
) -> list[NodeSpec]:
    """Parse a YAML launch file into the nodes it starts.

    Args:
        path: The launch file (relative paths are relative to the working directory).
        arguments: Launch arguments, as ``name:=value`` on the ``ros2 launch`` command line;
            each must be declared by the file.
        find_package_share: Resolves ``$(find-pkg-share pkg)`` to the package's share directory;
            may raise :class:`LaunchError` or :class:`LookupError` for an unknown package.

    Returns:
        The node specifications, in the order the file starts them.

    Raises:
        LaunchError: The file is unreadable, invalid, or uses something outside the supported subset.
    """
    for name, value in arguments.items():
        if not isinstance(value, str):
            raise LaunchError(f"launch argument {name!r} must be a string, got {_describe(value)}")
    return _Reader(Path(os.path.abspath(path)), arguments, find_package_share).read()
