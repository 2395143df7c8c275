"""The YAML launch subset: every construct, and every way a file is rejected."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from rz_bringup.launch_yaml import LaunchError, NodeSpec, parse_launch


@pytest.fixture
def share(tmp_path: Path):
    """A fake ``find-pkg-share``: packages live in tmp_path/share/<pkg>; 'missing_pkg' is unknown."""

    def find(pkg: str) -> Path:
        if pkg == "missing_pkg":
            raise LaunchError(f"package {pkg!r} not found")
        return tmp_path / "share" / pkg

    return find


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def parse(path: Path, share, arguments: dict[str, str] | None = None,
          environ: dict[str, str] | None = None) -> list[NodeSpec]:
    return parse_launch(path, arguments or {}, share, environ=environ or {})


def error(path: Path, share, arguments: dict[str, str] | None = None,
          environ: dict[str, str] | None = None) -> str:
    with pytest.raises(LaunchError) as err:
        parse(path, share, arguments, environ)
    return str(err.value)


# --------------------------------------------------------------------------- the reference example


def test_research_example_parses_to_exact_specs(tmp_path: Path, share) -> None:
    params = write(tmp_path / "share" / "my_pkg" / "config" / "params.yaml", "/**:\n  ros__parameters: {}\n")
    launch = write(tmp_path / "example.launch.yaml", """\
        launch:
        - arg:
            name: "robot_ns"
            default: "robot1"
        - arg:
            name: "params_file"
            default: "$(find-pkg-share my_pkg)/config/params.yaml"
        - let:
            name: "rate"
            value: "50.0"

        - node:
            pkg: "my_pkg"
            exec: "recorder"
            name: "recorder"
            namespace: "$(var robot_ns)"
            output: "screen"
            args: "--verbose"
            ros_args: "--log-level info"
            param:
            - from: "$(var params_file)"
            - name: "rate_hz"
              value: "$(var rate)"
            - name: "topics"
              value: ["/joint_states", "/diagnostics"]
            remap:
            - from: "input"
              to: "/joint_states"

        - group:
          - push-ros-namespace:
              namespace: "$(var robot_ns)/sim"
          - node:
              pkg: "turtlesim"
              exec: "turtlesim_node"
              name: "sim"
              param:
              - name: "background_r"
                value: 0
        """)
    assert parse(launch, share) == [
        NodeSpec(
            pkg="my_pkg", executable="recorder", name="recorder", namespace="/robot1",
            args=("--verbose",), params_files=(params,),
            params={"rate_hz": 50.0, "topics": ["/joint_states", "/diagnostics"]},
            remaps=(("input", "/joint_states"),), ros_args=("--log-level", "info"), output="screen",
        ),
        NodeSpec(pkg="turtlesim", executable="turtlesim_node", name="sim", namespace="/robot1/sim",
                 params={"background_r": 0}),
    ]
    assert type(parse(launch, share)[0].params["rate_hz"]) is float


def test_minimal_node_has_defaults_and_fqn(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", "launch:\n- node: {pkg: p, exec: e}\n")
    [spec] = parse(launch, share)
    assert spec == NodeSpec(pkg="p", executable="e")
    assert (spec.name, spec.namespace, spec.output, spec.fqn) == (None, None, "log", "/e")
    assert NodeSpec(pkg="p", executable="e", name="n", namespace="/fl/sim").fqn == "/fl/sim/n"


def test_empty_launch_list_starts_nothing(tmp_path: Path, share) -> None:
    assert parse(write(tmp_path / "a.launch.yaml", "launch: []\n"), share) == []


# --------------------------------------------------------------------------- arg and let


def test_caller_arguments_override_defaults_and_reach_undeclared_vars(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: ns, default: fl, description: corner}
        - node: {pkg: p, exec: e, name: $(var extra), namespace: $(var ns)}
        """)
    assert parse(launch, share, {"ns": "rr", "extra": "x"}) == [NodeSpec("p", "e", name="x", namespace="/rr")]
    assert parse(launch, share, {"extra": "y"}) == [NodeSpec("p", "e", name="y", namespace="/fl")]


def test_required_arg_without_value_is_an_error_naming_it(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: corner, description: which wheel}
        - node: {pkg: p, exec: e, name: $(var corner)}
        """)
    assert error(launch, share, {"other": "1"}) == (
        f"{launch}: launch[0].arg: missing required argument 'corner' (description: 'which wheel'), given: [other]")
    assert parse(launch, share, {"corner": "fl"}) == [NodeSpec("p", "e", name="fl")]


def test_required_arg_inside_conditional_group_fails_only_when_unset(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - let: {name: corner, value: fl}
        - group:
            if: "true"
            children:
            - arg: {name: corner}
            - arg: {name: side}
        """)
    assert error(launch, share) == (
        f"{launch}: launch[1].group[1].arg: required argument 'side' (description: 'no description given') "
        "was not provided")


def test_let_sets_and_overrides_configurations_in_order(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: a, default: one}
        - let: {name: b, value: "$(var a)-two"}
        - let: {name: a, value: three}
        - node: {pkg: p, exec: e, name: n, args: "$(var a) $(var b)"}
        """)
    assert parse(launch, share) == [NodeSpec("p", "e", name="n", args=("three", "one-two"))]


def test_arg_default_does_not_replace_an_existing_value(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - let: {name: a, value: set}
        - arg: {name: a, default: default}
        - node: {pkg: p, exec: e, name: $(var a)}
        """)
    assert parse(launch, share) == [NodeSpec("p", "e", name="set")]


# --------------------------------------------------------------------------- substitutions


def test_substitutions_nest_and_concatenate(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "dir" / "a.launch.yaml", """\
        launch:
        - let: {name: which, value: inner}
        - let: {name: inner, value: deep}
        - node:
            pkg: p
            exec: e
            args: >-
              a$(var which)b$(env HOME_X)c
              $(var $(var which))
              $(env MISSING fallback)
              $(env MISSING 'two words')
              $(var unset "dflt $(var which)")
              \\$(dirname)
              $(find-pkg-share demo)/config
              $(dirname)
        """)
    [spec] = parse(launch, share, environ={"HOME_X": "H"})
    assert spec.args == ("ainnerbHc", "deep", "fallback", "two words", "dflt inner", "$(dirname)",
                         f"{tmp_path}/share/demo/config", str(tmp_path / "dir"))


def test_missing_var_and_env_are_errors(tmp_path: Path, share) -> None:
    var = write(tmp_path / "var.launch.yaml",
                "launch:\n- let: {name: a, value: x}\n- node: {pkg: p, exec: $(var nope)}\n")
    assert error(var, share) == (
        f"{var}: launch[1].node: $(var nope): launch configuration 'nope' does not exist; set here: a")
    env = write(tmp_path / "env.launch.yaml", "launch:\n- node: {pkg: p, exec: $(env NOPE)}\n")
    assert error(env, share) == (
        f"{env}: launch[0].node: $(env NOPE): environment variable 'NOPE' is not set and has no default")


def test_unknown_package_is_reported_where_used(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", "launch:\n- node: {pkg: p, exec: $(find-pkg-share missing_pkg)}\n")
    assert error(launch, share) == (
        f"{launch}: launch[0].node: $(find-pkg-share missing_pkg): package 'missing_pkg' not found")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("$(anon x)", "in '$(anon x)': unsupported substitution '$(anon ...)'; supported: $(var ...), $(env ...), "
                      "$(find-pkg-share ...), $(dirname ...)"),
        ("$(find-pkg-share)", "in '$(find-pkg-share)': '$(find-pkg-share)' takes 1 argument(s), got 0"),
        ("$(var a b c)", "in '$(var a b c)': '$(var)' takes 1 or 2 argument(s), got 3"),
        ("$(dirname x)", "in '$(dirname x)': '$(dirname)' takes 0 argument(s), got 1"),
        ("cost $5", "in 'cost $5' at column 5: '$' must start a substitution '$(...)' or be escaped as '\\$'"),
        ("$(var", "in '$(var' at column 5: expected ')' closing '$(var' opened at column 0 "
                  "(arguments are separated by single spaces)"),
        ("$(var  a)", "in '$(var  a)' at column 6: empty substitution argument"),
        ("$(env X 'a b)", "in \"$(env X 'a b)\" at column 13: unterminated ' quote opened at column 8"),
        ("$(var a(b)", "in '$(var a(b)' at column 7: unexpected '(' in a substitution argument; "
                       "quote the argument or escape it with '\\'"),
        ("$(1x)", "in '$(1x)' at column 2: expected a substitution name after '$('"),
    ],
)
def test_bad_substitution_syntax(tmp_path: Path, share, text: str, message: str) -> None:
    launch = tmp_path / "a.launch.yaml"
    launch.write_text(f"launch:\n- let: {{name: x, value: {json.dumps(text)}}}\n")
    assert error(launch, share) == f"{launch}: launch[0].let: {message}"


# --------------------------------------------------------------------------- node attributes


def test_args_split_like_launch_keeping_substitutions_whole(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - let: {name: two, value: "a b"}
        - node:
            pkg: p
            exec: e
            args: "--name $(var two) --msg 'hello world' pre$(var two)post"
            ros_args: "--log-level   debug"
        """)
    [spec] = parse(launch, share)
    assert spec.args == ("--name", "a b", "--msg", "hello world", "prea bpost")
    assert spec.ros_args == ("--log-level", "debug")


def test_remaps_keep_order_and_substitute(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: corner, default: fl}
        - node:
            pkg: p
            exec: e
            remap:
            - {from: travel, to: /$(var corner)/travel}
            - {from: /diagnostics, to: diag}
        """)
    [spec] = parse(launch, share)
    assert spec.remaps == (("travel", "/fl/travel"), ("/diagnostics", "diag"))


@pytest.mark.parametrize("output", ["screen", "log", "both"])
def test_output_values(tmp_path: Path, share, output: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", f"launch:\n- node: {{pkg: p, exec: e, output: {output}}}\n")
    assert parse(launch, share)[0].output == output


def test_invalid_output_name_and_namespace(tmp_path: Path, share) -> None:
    out = write(tmp_path / "o.launch.yaml", "launch:\n- node: {pkg: p, exec: e, output: own_log}\n")
    assert error(out, share) == f"{out}: launch[0].node: output 'own_log' is not supported; allowed: screen, log, both"
    name = write(tmp_path / "n.launch.yaml", "launch:\n- node: {pkg: p, exec: e, name: 1bad}\n")
    assert error(name, share) == (
        f"{name}: launch[0].node: invalid node name '1bad': letters, digits and '_', not starting with a digit")
    ns = write(tmp_path / "s.launch.yaml", "launch:\n- node: {pkg: p, exec: e, namespace: a//b}\n")
    assert error(ns, share) == (
        f"{ns}: launch[0].node: invalid namespace '/a//b': tokens separated by single '/', each of letters, "
        "digits and '_' not starting with a digit, at most 255 characters")


# --------------------------------------------------------------------------- parameters


def test_param_values_keep_yaml_types_and_substitutions_are_inferred(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - let: {name: rate, value: "50.0"}
        - let: {name: flag, value: "true"}
        - let: {name: pair, value: "[a, b]"}
        - let: {name: count, value: "7"}
        - let: {name: word, value: "fl"}
        - node:
            pkg: p
            exec: e
            param:
            - {name: literal_str, value: "50.0"}
            - {name: literal_list_text, value: "[a, b]"}
            - {name: int, value: 5}
            - {name: float, value: 2.5}
            - {name: bool, value: false}
            - {name: floats, value: [1.0, 2.0]}
            - {name: rate, value: $(var rate)}
            - {name: flag, value: $(var flag)}
            - {name: pair, value: $(var pair)}
            - {name: count, value: $(var count)}
            - {name: word, value: $(var word)}
            - {name: topic, value: /$(var word)/travel}
            - {name: mixed_items, value: ["$(var count)", 8]}
        """)
    [spec] = parse(launch, share)
    assert spec.params == {
        "literal_str": "50.0", "literal_list_text": "[a, b]", "int": 5, "float": 2.5, "bool": False,
        "floats": [1.0, 2.0], "rate": 50.0, "flag": True, "pair": ["a", "b"], "count": 7, "word": "fl",
        "topic": "/fl/travel", "mixed_items": [7, 8],
    }
    assert {name: type(value) for name, value in spec.params.items()} == {
        "literal_str": str, "literal_list_text": str, "int": int, "float": float, "bool": bool, "floats": list,
        "rate": float, "flag": bool, "pair": list, "count": int, "word": str, "topic": str, "mixed_items": list,
    }


def test_nested_params_become_dotted_names_and_later_wins(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - let: {name: group, value: gains}
        - node:
            pkg: p
            exec: e
            param:
            - name: $(var group)
              param:
              - {name: kp, value: 1.5}
              - name: inner
                param: [{name: ki, value: 2}]
            - {name: gains.kp, value: 3.0}
        """)
    assert parse(launch, share)[0].params == {"gains.kp": 3.0, "gains.inner.ki": 2}


def test_param_files_resolve_against_cwd_and_must_exist(tmp_path: Path, share, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "config" / "a.yaml", "/**:\n  ros__parameters: {x: 1}\n")
    write(tmp_path / "share" / "demo" / "b.yaml", "/**:\n  ros__parameters: {y: 1}\n")
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - node:
            pkg: p
            exec: e
            param:
            - from: config/a.yaml
            - from: $(find-pkg-share demo)/b.yaml
        """)
    assert parse(launch, share)[0].params_files == (tmp_path / "config" / "a.yaml", tmp_path / "share/demo/b.yaml")
    missing = write(tmp_path / "m.launch.yaml", "launch:\n- node: {pkg: p, exec: e, param: [{from: nope.yaml}]}\n")
    assert error(missing, share) == (
        f"{missing}: launch[0].node.param[0]: parameter file '{tmp_path / 'nope.yaml'}' does not exist")


@pytest.mark.parametrize(
    ("param", "where", "message"),
    [
        ("{name: x, value: [1, 2.5]}", "param[0]",
         "list param values must be uniform, got a mix of float, int: [1, 2.5]"),
        ("{name: x, value: [true, 1]}", "param[0]", "list param values must be uniform, got a mix of bool, int: "
                                                    "[True, 1]"),
        ("{name: x, value: []}", "param[0]", "a param value cannot be an empty list (ROS cannot tell its type)"),
        ("{name: x, value: {a: 1}}", "param[0]",
         "a param value must be a string, integer, float, boolean or a list of them, got dict {'a': 1}"),
        ("{name: x}", "param[0]", "a named param needs exactly one of 'value' or nested 'param'"),
        ("{name: x, value: 1, param: [{name: y, value: 2}]}", "param[0]",
         "a named param needs exactly one of 'value' or nested 'param'"),
        ("{name: x, from: f.yaml}", "param[0]", "'name' and 'from' are mutually exclusive in a param"),
        ("{from: f.yaml, allow_substs: true}", "param[0]", "unknown key(s) 'allow_substs'; allowed keys: from"),
        ("{value: 1}", "param[0]", "a param needs 'name' (with 'value' or nested 'param') or 'from', got {'value': 1}"),
        ("{name: x, value: 1, type: int}", "param[0]", "unknown key(s) 'type'; allowed keys: name, param, value"),
        ("{name: x, param: [{from: f.yaml}]}", "param[0].param[0]",
         "unknown key(s) 'from'; allowed keys: name, param, value"),
    ],
)
def test_invalid_params(tmp_path: Path, share, param: str, where: str, message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", f"launch:\n- node: {{pkg: p, exec: e, param: [{param}]}}\n")
    assert error(launch, share) == f"{launch}: launch[0].node.{where}: {message}"


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("{a: 1}", "evaluates to {'a': 1}"),
        ("", "evaluates to None"),
        ("[1, a]", "evaluates to [1, 'a']"),
        ("[a, [b]]", "evaluates to ['a', ['b']]"),
        ("[a", "is not valid YAML"),
    ],
)
def test_substituted_values_must_infer_to_a_ros_type(tmp_path: Path, share, value: str, message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", f"""\
        launch:
        - let: {{name: v, value: {json.dumps(value)}}}
        - node: {{pkg: p, exec: e, param: [{{name: x, value: $(var v)}}]}}
        """)
    text = error(launch, share)
    assert text.startswith(f"{launch}: launch[1].node.param[0]: parameter 'x': value ")
    assert message in text


# --------------------------------------------------------------------------- groups and namespaces


def test_group_scopes_lets_args_and_namespace(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - let: {name: side, value: left}
        - group:
          - let: {name: side, value: right}
          - arg: {name: inner, default: only_here}
          - push-ros-namespace: {namespace: fl}
          - node: {pkg: p, exec: e, name: $(var side)_$(var inner)}
        - node: {pkg: p, exec: e, name: $(var side)}
        - node: {pkg: p, exec: e, name: x, args: $(var inner)}
        """)
    with pytest.raises(LaunchError) as err:
        parse(launch, share)
    assert str(err.value) == (
        f"{launch}: launch[3].node: $(var inner): launch configuration 'inner' does not exist; set here: side")
    launch.write_text(launch.read_text().rsplit("- node: {pkg: p, exec: e, name: x", 1)[0])
    assert parse(launch, share) == [NodeSpec("p", "e", name="right_only_here", namespace="/fl"),
                                    NodeSpec("p", "e", name="left")]


def test_nested_groups_compose_namespaces(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - group:
          - push-ros-namespace: {namespace: /fl}
          - node: {pkg: p, exec: a}
          - node: {pkg: p, exec: b, namespace: rel}
          - node: {pkg: p, exec: c, namespace: /abs}
          - group:
            - push_ros_namespace: {namespace: sim}
            - node: {pkg: p, exec: d}
            - group:
              - push-ros-namespace: {namespace: /other}
              - node: {pkg: p, exec: e}
          - node: {pkg: p, exec: f}
        - group:
          - push-ros-namespace: {namespace: /}
          - push-ros-namespace: {namespace: top/}
          - node: {pkg: p, exec: g}
        - node: {pkg: p, exec: h, namespace: plain}
        """)
    assert [(s.executable, s.namespace) for s in parse(launch, share)] == [
        ("a", "/fl"), ("b", "/fl/rel"), ("c", "/abs"), ("d", "/fl/sim"), ("e", "/other"), ("f", "/fl"),
        ("g", "/top"), ("h", "/plain"),
    ]


def test_push_ros_namespace_outside_a_group_stays_set(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - push-ros-namespace: {namespace: fl}
        - node: {pkg: p, exec: e, args: $(var ros_namespace)}
        """)
    assert parse(launch, share) == [NodeSpec("p", "e", namespace="/fl", args=("/fl",))]


def test_group_mapping_form_needs_children(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", "launch:\n- group: {if: 'true'}\n")
    assert error(launch, share) == (
        f"{launch}: launch[0].group: a group is a list of entities, or a mapping with 'children' (and 'if'/'unless')")
    scoped = write(tmp_path / "s.launch.yaml", "launch:\n- group: {scoped: 'false', children: []}\n")
    assert error(scoped, share) == (
        f"{scoped}: launch[0].group: unknown key(s) 'scoped'; allowed keys: children, if, unless")


# --------------------------------------------------------------------------- include


def test_include_passes_args_and_contributes_nodes_in_order(tmp_path: Path, share) -> None:
    write(tmp_path / "share" / "demo" / "launch" / "corner.launch.yaml", """\
        launch:
        - arg: {name: corner}
        - arg: {name: rate, default: "100"}
        - node:
            pkg: p
            exec: sim
            name: sim_$(var corner)
            param: [{name: rate_hz, value: $(var rate)}]
        """)
    launch = write(tmp_path / "top.launch.yaml", """\
        launch:
        - node: {pkg: p, exec: first}
        - group:
          - push-ros-namespace: {namespace: fl}
          - include:
              file: $(find-pkg-share demo)/launch/corner.launch.yaml
              arg: [{name: corner, value: fl}, {name: rate, value: "50.0"}]
        - include:
            file: $(find-pkg-share demo)/launch/corner.launch.yaml
            arg: [{name: corner, value: rr}]
        - node: {pkg: p, exec: last}
        """)
    assert parse(launch, share) == [
        NodeSpec("p", "first"),
        NodeSpec("p", "sim", name="sim_fl", namespace="/fl", params={"rate_hz": 50.0}),
        NodeSpec("p", "sim", name="sim_rr", params={"rate_hz": 100}),
        NodeSpec("p", "last"),
    ]


def test_included_file_requires_its_args_from_the_include(tmp_path: Path, share) -> None:
    inner = write(tmp_path / "inner.launch.yaml", "launch:\n- arg: {name: corner}\n")
    launch = write(tmp_path / "top.launch.yaml", """\
        launch:
        - let: {name: corner, value: fl}
        - include: {file: $(dirname)/inner.launch.yaml}
        """)
    assert error(launch, share) == (
        f"{inner}: launch[0].arg: missing required argument 'corner' (description: 'no description given'), given: []")


def test_include_is_not_scoped_like_ros2_launch(tmp_path: Path, share) -> None:
    write(tmp_path / "inner.launch.yaml", """\
        launch:
        - let: {name: from_inner, value: leaked}
        - push-ros-namespace: {namespace: inner_ns}
        """)
    launch = write(tmp_path / "top.launch.yaml", """\
        launch:
        - include: {file: $(dirname)/inner.launch.yaml, arg: [{name: given, value: too}]}
        - node: {pkg: p, exec: e, args: $(var from_inner) $(var given)}
        """)
    assert parse(launch, share) == [NodeSpec("p", "e", namespace="/inner_ns", args=("leaked", "too"))]


def test_relative_include_is_relative_to_cwd(tmp_path: Path, share, monkeypatch) -> None:
    write(tmp_path / "sub" / "inner.launch.yaml", "launch:\n- node: {pkg: p, exec: inner}\n")
    launch = write(tmp_path / "sub" / "top.launch.yaml", "launch:\n- include: {file: sub/inner.launch.yaml}\n")
    monkeypatch.chdir(tmp_path)
    assert parse(launch, share) == [NodeSpec("p", "inner")]
    monkeypatch.chdir(tmp_path / "sub")
    assert "cannot read the launch file" in error(launch, share)


def test_include_errors(tmp_path: Path, share) -> None:
    cycle = write(tmp_path / "cycle.launch.yaml", "launch:\n- include: {file: $(dirname)/cycle.launch.yaml}\n")
    assert error(cycle, share) == f"{cycle}: launch[0].include: include cycle: {cycle} -> {cycle}"
    python = write(tmp_path / "py.launch.yaml", "launch:\n- include: {file: $(dirname)/x.launch.py}\n")
    assert error(python, share) == (
        f"{python}: launch[0].include: cannot include '{tmp_path / 'x.launch.py'}': "
        "only YAML launch files are supported")
    bad_arg = write(tmp_path / "arg.launch.yaml", "launch:\n- include: {file: x.yaml, arg: [{name: a}]}\n")
    assert error(bad_arg, share) == f"{bad_arg}: launch[0].include.arg[0]: missing required key 'value'"


# --------------------------------------------------------------------------- if / unless


def test_if_and_unless_on_node_group_include_let(tmp_path: Path, share) -> None:
    write(tmp_path / "inner.launch.yaml", "launch:\n- node: {pkg: p, exec: included}\n")
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: "on", default: "True"}
        - arg: {name: "off", default: "0"}
        - node: {pkg: p, exec: a, if: $(var on)}
        - node: {pkg: p, exec: b, if: $(var off)}
        - node: {pkg: p, exec: c, unless: $(var off)}
        - node: {pkg: p, exec: d, unless: " TRUE "}
        - group:
            if: "1"
            children: [node: {pkg: p, exec: e}]
        - group:
            unless: $(var on)
            children: [node: {pkg: p, exec: f}]
        - include: {file: $(dirname)/inner.launch.yaml, if: "FALSE"}
        - include: {file: $(dirname)/missing.launch.yaml, if: "false"}
        - include: {file: $(dirname)/inner.launch.yaml, unless: "false"}
        - let: {name: picked, value: yes_branch, if: $(var on)}
        - let: {name: picked, value: no_branch, if: $(var off)}
        - node: {pkg: p, exec: g, name: $(var picked)}
        """)
    assert [s.executable for s in parse(launch, share)] == ["a", "c", "e", "included", "g"]
    assert parse(launch, share)[-1].name == "yes_branch"
    flipped = parse(launch, share, {"on": "false", "off": "true"})
    assert [s.executable for s in flipped] == ["b", "e", "f", "included", "g"]
    assert flipped[-1].name == "no_branch"


def test_condition_errors(tmp_path: Path, share) -> None:
    word = write(tmp_path / "w.launch.yaml", "launch:\n- node: {pkg: p, exec: e, if: 'yes'}\n")
    assert error(word, share) == (
        f"{word}: launch[0].node: if 'yes' evaluated to 'yes'; allowed: true, false, 1, 0 (case-insensitive)")
    both = write(tmp_path / "b.launch.yaml", "launch:\n- node: {pkg: p, exec: e, if: 'true', unless: 'true'}\n")
    assert error(both, share) == f"{both}: launch[0].node: 'if' and 'unless' cannot be used together"
    native = write(tmp_path / "n.launch.yaml", "launch:\n- group: {if: true, children: []}\n")
    assert error(native, share) == (
        f"{native}: launch[0].group: attribute 'if' must be a string, got bool True; "
        "quote it in the YAML, e.g. if: \"True\"")


def test_errors_in_a_disabled_branch_are_still_reported(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - group:
            if: "false"
            children:
            - node: {pkg: p, exec: e, respawn: "true"}
        """)
    assert error(launch, share).startswith(f"{launch}: launch[0].group[0].node: unknown key(s) 'respawn'")


# --------------------------------------------------------------------------- structural errors


@pytest.mark.parametrize(
    ("body", "where", "message"),
    [
        ("- executable: {cmd: ls}", "launch[0].executable",
         "unsupported entity 'executable'; supported: arg, let, node, group, include, push-ros-namespace, "
         "push_ros_namespace"),
        ("- node: {pkg: p, exec: e, respawn: 'true', exec_name: x}", "launch[0].node",
         "unknown key(s) 'exec_name', 'respawn'; allowed keys: args, exec, if, name, namespace, output, param, "
         "pkg, remap, ros_args, unless"),
        ("- node: {pkg: p}", "launch[0].node", "missing required key 'exec'"),
        ("- node: {exec: e}", "launch[0].node", "missing required key 'pkg'"),
        ("- node: [pkg, p]", "launch[0].node", "expected a mapping of attributes, got list ['pkg', 'p']"),
        ("- node: {pkg: p, exec: e, args: [a, b]}", "launch[0].node",
         "attribute 'args' must be a string, got list ['a', 'b']; quote it in the YAML, e.g. args: \"['a', 'b']\""),
        ("- arg: {name: rate, default: 5}", "launch[0].arg",
         "attribute 'default' must be a string, got int 5; quote it in the YAML, e.g. default: \"5\""),
        ("- arg: {name: a, choices: [x]}", "launch[0].arg",
         "unknown key(s) 'choices'; allowed keys: default, description, if, name, unless"),
        ("- let: {name: a}", "launch[0].let", "missing required key 'value'"),
        ("- push-ros-namespace: {ns: a}", "launch[0].push-ros-namespace",
         "unknown key(s) 'ns'; allowed keys: if, namespace, unless"),
        ("- node: {pkg: p, exec: e, param: []}", "launch[0].node",
         "'param' must be a non-empty list of mappings, got []"),
        ("- node: {pkg: p, exec: e, remap: [{from: a, to: b, x: c}]}", "launch[0].node.remap[0]",
         "unknown key(s) 'x'; allowed keys: from, to"),
        ("- {node: {pkg: p, exec: e}, let: {name: a, value: b}}", "launch[0]",
         "each entity must be a mapping with exactly one key (its type), "
         "got {'node': {'pkg': 'p', 'exec': 'e'}, 'let': {'name': 'a', 'value': 'b'}}"),
        ("- group: {children: {node: {}}}", "launch[0].group", "expected a list of entities, got dict {'node': {}}"),
    ],
)
def test_structural_errors_name_file_entity_and_allowed(tmp_path: Path, share, body: str, where: str,
                                                        message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", f"launch:\n{body}\n")
    assert error(launch, share) == f"{launch}: {where}: {message}"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("nodes: []\n", "the root must be a mapping with the single key 'launch', got ['nodes']"),
        ("launch: []\nextra: 1\n", "the root must be a mapping with the single key 'launch', got ['extra', 'launch']"),
        ("- node: {}\n", "the root must be a mapping with the single key 'launch', got list"),
    ],
)
def test_root_must_be_launch(tmp_path: Path, share, text: str, message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", text)
    assert error(launch, share) == f"{launch}: {message}"


def test_root_value_must_be_a_list(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", "launch: {node: {}}\n")
    assert error(launch, share) == f"{launch}: launch: expected a list of entities, got dict {{'node': {{}}}}"


def test_unreadable_and_invalid_yaml(tmp_path: Path, share) -> None:
    assert error(tmp_path / "none.launch.yaml", share).startswith(
        f"{tmp_path / 'none.launch.yaml'}: cannot read the launch file: ")
    broken = write(tmp_path / "b.launch.yaml", "launch: [\n")
    assert error(broken, share).startswith(f"{broken}: not valid YAML: ")


def test_non_string_caller_argument_is_rejected(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", "launch: []\n")
    with pytest.raises(LaunchError, match=r"^launch argument 'rate' must be a string, got int 5$"):
        parse_launch(launch, {"rate": 5}, share)  # type: ignore[dict-item]
