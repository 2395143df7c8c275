"""The YAML launch subset: the shipped files parsed and run, every construct, every refusal."""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from graph_helpers import Peer, stamp_ns

from rz_bringup.launch_yaml import LaunchError, NodeSpec, parse_launch
from rz_bringup.packages import find_package_share
from rz_bringup.processes import ProcessGroup
from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction
from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.graph

LAUNCH = find_package_share("rz_bringup") / "launch"
DEFAULT_PARAMS = find_package_share("rz_bringup") / "config" / "default.yaml"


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


def error(path: Path, share, arguments: dict[str, str] | None = None) -> str:
    with pytest.raises(LaunchError) as err:
        parse_launch(path, arguments or {}, share)
    return str(err.value)


# --------------------------------------------------------------------------- the shipped files


def test_graph_launch_file_gives_the_nodes_rz_graph_starts(tmp_path: Path) -> None:
    params = write(tmp_path / "params.yaml", "/**:\n  ros__parameters: {}\n")
    topics = ["/fl/normal_reaction", "/fr/normal_reaction", "/diagnostics"]
    specs = parse_launch(LAUNCH / "graph.launch.yaml", {
        "bag": "/tmp/drive", "params_file": str(params), "record_topics": json.dumps(topics),
        "corners": "fl,fr", "max_bag_size": "65536", "max_bag_duration": "2.5"}, find_package_share)
    corners = ("--corners", "fl,fr")
    wait_for = ["suspension/travel:2", "ground_truth/normal_reaction:1", "ground_truth/state:1", "peak_friction:2",
                "normal_reaction:2", "margins:1", "limits:1"]
    clock = {"lockstep.enabled": False, "use_sim_time": False}  # real time unless asked (docs/commands.md "Lockstep")
    managed = {"autostart": True, **clock}  # configure and activate themselves (docs/nodes.md "Managed nodes")
    assert specs == [
        NodeSpec("rz_monitor", "monitor", name="monitor", args=corners, params_files=(params,), params=managed,
                 output="screen"),
        NodeSpec("rz_observer", "observer", name="observer", args=corners, params_files=(params,), params=managed,
                 output="screen"),
        NodeSpec("sim_publisher", "corner_sim", name="corner_sim", args=corners, params_files=(params,),
                 params={"wait_for": wait_for, **clock,
                         "lockstep.consumers": ["/fl/observer", "/fl/monitor", "/recorder"]}, output="screen"),
        NodeSpec("rz_bag", "recorder", name="recorder", params_files=(params,), output="screen",
                 params={"output": "/tmp/drive", "topics": topics, "max_bag_size": 65536, "max_bag_duration": 2.5,
                         "scenario_file": str(params),  # the recorder keeps the file every node reads
                         **clock, "lockstep.upstream": ["/clock", "/fl/observer/progress", "/fl/monitor/progress"]}),
    ]
    stepped = parse_launch(LAUNCH / "graph.launch.yaml", {"lockstep": "true", "use_sim_time": "true"},
                           find_package_share)
    assert {(s.params["lockstep.enabled"], s.params["use_sim_time"]) for s in stepped} == {(True, True)}
    assert type(specs[3].params["max_bag_size"]) is int and type(specs[3].params["max_bag_duration"]) is float
    defaults = parse_launch(LAUNCH / "graph.launch.yaml", {}, find_package_share)
    assert defaults[0].args == ("--corners", "fl") and defaults[0].params_files == (DEFAULT_PARAMS,)
    assert defaults[3].params["output"] == "rz_bag" and defaults[3].params["max_bag_size"] == 0
    manual = parse_launch(LAUNCH / "graph.launch.yaml", {"autostart": "false"}, find_package_share)
    assert [s.params.get("autostart") for s in manual[:2]] == [False, False]  # left to a lifecycle manager


def test_composed_launch_file_gives_one_process_the_parameters_of_every_role(tmp_path: Path) -> None:
    params = write(tmp_path / "params.yaml", "/**:\n  ros__parameters: {}\n")
    arguments = {"bag": "/tmp/drive", "params_file": str(params), "record_topics": '["/fl/margins"]',
                 "corners": "fl,fr", "max_bag_size": "65536", "max_bag_duration": "2.5"}
    [composed] = parse_launch(LAUNCH / "graph_composed.launch.yaml", arguments, find_package_share)
    processes = parse_launch(LAUNCH / "graph.launch.yaml", arguments, find_package_share)
    assert (composed.pkg, composed.executable, composed.name) == ("rz_bringup", "composed", None)
    assert composed.args == ("--roles", "corner_sim,observer,monitor,recorder", "--corners", "fl,fr")
    assert composed.params_files == (params,)
    # The union of what graph.launch.yaml gives its four processes: no role loses a parameter. The lockstep
    # topology (each role's own lockstep.consumers or lockstep.upstream) comes from params_file's sections
    # instead: a -p would reach every node of the process.
    union = {k: v for spec in processes for k, v in spec.params.items()}
    assert composed.params == {k: v for k, v in union.items() if k not in ("lockstep.consumers", "lockstep.upstream")}


def test_corner_launch_file_puts_the_three_nodes_in_the_corner_namespace() -> None:
    clock = {"lockstep.enabled": False, "use_sim_time": False}
    sim = {"wait_for": ["suspension/travel:1", "peak_friction:1", "normal_reaction:1"], **clock,
           "lockstep.consumers": ["observer", "monitor"]}
    assert parse_launch(LAUNCH / "corner.launch.yaml", {}, find_package_share) == [
        NodeSpec("rz_monitor", "monitor", name="monitor", namespace="/fl", params_files=(DEFAULT_PARAMS,),
                 params={"autostart": True, **clock}, output="screen"),
        NodeSpec("rz_observer", "observer", name="observer", namespace="/fl", params_files=(DEFAULT_PARAMS,),
                 params={"autostart": True, **clock}, output="screen"),
        NodeSpec("sim_publisher", "corner_sim", name="corner_sim", namespace="/fl", params_files=(DEFAULT_PARAMS,),
                 params=sim, output="screen"),
    ]
    rear = parse_launch(LAUNCH / "corner.launch.yaml", {"corner": "rr"}, find_package_share)
    assert [s.fqn for s in rear] == ["/rr/monitor", "/rr/observer", "/rr/corner_sim"]


def test_corner_launch_file_runs_a_short_drive_that_publishes_r_z(tmp_path: Path, peer: Peer) -> None:
    """corner.launch.yaml with lockstep:=true, this test's node one of the consumers: every R_z arrives."""
    seconds = 3.0
    params = tmp_path / "params.yaml"
    tree = yaml.safe_load(DEFAULT_PARAMS.read_text())
    tree["/**"]["ros__parameters"].update(duration=seconds, real_time_factor=0.0)
    params.write_text(yaml.safe_dump(tree))
    specs = parse_launch(LAUNCH / "corner.launch.yaml", {  # the simulator waits for this test's node too
        "params_file": str(params), "lockstep": "true", "use_sim_time": "true",
        "wait_for": '["suspension/travel:1", "peak_friction:1", "normal_reaction:2"]',
        "lockstep_consumers": '["observer", "monitor", "/test_peer"]'}, find_package_share)
    peer.keep("/fl/normal_reaction", WrenchStamped, SAMPLE_QOS)
    peer.follow(["/fl/observer/progress"])
    with ProcessGroup(tmp_path / "logs", env=peer.env) as group:
        group.start(specs)
        names: set[tuple[str, str]] = set()

        def over() -> bool:
            names.update(peer.node.get_node_names_and_namespaces())
            return any(code is not None for code in group.poll().values())

        peer.spin_until(over, 120.0)
        status = group.poll()
        logs = {name: group.log_path(name).read_text(errors="replace")[-2000:] for name in group.names}  # type: ignore[union-attr]
    assert status == {"/fl/monitor": None, "/fl/observer": None, "/fl/corner_sim": 0}, logs
    assert {("monitor", "/fl"), ("observer", "/fl"), ("corner_sim", "/fl")} <= names
    received = [(stamp_ns(m.header.stamp), m.wrench.force.z) for m in peer.messages("/fl/normal_reaction")]
    samples = int(seconds * 1000)
    assert samples - 200 <= len(received) < samples, logs  # every sample once the estimate has settled
    print(f"corner.launch.yaml: {len(received)} R_z samples on /fl/normal_reaction, nodes {sorted(names)}")
    stamps = [s for s, _ in received]
    assert stamps == sorted(set(stamps)) and len(set(np.diff(stamps))) == 1  # in order, no gap
    values = [v for _, v in received]
    assert all(math.isfinite(v) for v in values)
    assert sum(values) / len(values) == pytest.approx(static_normal_reaction(CornerParams()), rel=0.05)


# --------------------------------------------------------------------------- every construct


def test_every_construct_of_the_subset(tmp_path: Path, share, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    local = write(tmp_path / "local.yaml", "/**:\n  ros__parameters: {x: 1}\n")
    shared = write(tmp_path / "share" / "demo" / "config" / "p.yaml", "/**:\n  ros__parameters: {y: 1}\n")
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: corner, default: fl, description: which wheel}
        - arg: {name: words, default: "two words"}
        - arg: {name: rate, default: "50.0"}
        - arg: {name: topics, default: '["/a", "/b"]'}
        - arg: {name: given}
        - arg: {name: config, default: $(find-pkg-share demo)/config}
        - node:
            pkg: p
            exec: e
            name: first
            output: screen
            args: "--corner $(var corner)   --say $(var words) pre$(var words)post"
            param:
            - from: local.yaml
            - from: $(var config)/p.yaml
            - {name: rate, value: $(var rate)}
            - {name: topics, value: $(var topics)}
            - {name: topic, value: /$(var corner)/travel}
            - {name: text, value: "50.0"}
            - {name: count, value: 5}
            - {name: gains.kp, value: 1.5}
            - {name: enabled, value: false}
        - group:
          - push-ros-namespace: {namespace: $(var corner)}
          - node: {pkg: p, exec: a}
          - group:
            - push-ros-namespace: {namespace: sim/}
            - node: {pkg: p, exec: b, name: $(var given)}
          - group:
            - push-ros-namespace: {namespace: /abs}
            - node: {pkg: p, exec: c, output: log}
          - node: {pkg: p, exec: d, output: both}
        - node: {pkg: p, exec: e}
        """)
    specs = parse_launch(launch, {"given": "g", "corner": "rr"}, share)
    assert specs[0] == NodeSpec(
        "p", "e", name="first", output="screen", args=("--corner", "rr", "--say", "two words", "pretwo wordspost"),
        params_files=(local, shared),
        params={"rate": 50.0, "topics": ["/a", "/b"], "topic": "/rr/travel", "text": "50.0", "count": 5,
                "gains.kp": 1.5, "enabled": False})
    assert [type(v) for v in specs[0].params.values()] == [float, list, str, str, int, float, bool]
    assert [(s.fqn, s.namespace, s.output) for s in specs[1:]] == [
        ("/rr/a", "/rr", "log"), ("/rr/sim/g", "/rr/sim", "log"), ("/abs/c", "/abs", "log"), ("/rr/d", "/rr", "both"),
        ("/e", None, "log")]  # a group's pushes end with the group


@pytest.mark.parametrize(("record", "started"), [("true", ["a", "c"]), ("True", ["a", "c"]), ("1", ["a", "c"]),
                                                 ("false", ["a", "b"]), ("FALSE", ["a", "b"]), ("0", ["a", "b"])])
def test_if_and_unless_start_a_node_as_launch_evaluates_them(tmp_path: Path, share, record: str,
                                                            started: list[str]) -> None:
    launch = write(tmp_path / "c.launch.yaml", """\
        launch:
        - arg: {name: record, default: "false"}
        - node: {pkg: p, exec: a}
        - node: {pkg: p, exec: b, unless: $(var record)}
        - node: {pkg: p, exec: c, if: $(var record)}
        """)
    assert [s.executable for s in parse_launch(launch, {"record": record}, share)] == started
    message = error(launch, share, {"record": "yes"})
    assert "launch[2].node: unless: 'yes' is not a condition; allowed: true, false, 1, 0 (any case)" in message


def test_minimal_node_and_empty_file(tmp_path: Path, share) -> None:
    [spec] = parse_launch(write(tmp_path / "a.launch.yaml", "launch:\n- node: {pkg: p, exec: e}\n"), {}, share)
    assert spec == NodeSpec(pkg="p", executable="e")
    assert (spec.name, spec.namespace, spec.output, spec.fqn) == (None, None, "log", "/e")
    assert parse_launch(write(tmp_path / "b.launch.yaml", "launch: []\n"), {}, share) == []


# --------------------------------------------------------------------------- refusals


@pytest.mark.parametrize(
    ("body", "where", "message"),
    [
        # entities the shipped files do not use
        ("- let: {name: a, value: b}", "launch[0].let",
         "unsupported entity 'let'; supported here: arg, group, node, push-ros-namespace"),
        ("- include: {file: x.launch.yaml}", "launch[0].include",
         "unsupported entity 'include'; supported here: arg, group, node, push-ros-namespace"),
        ("- executable: {cmd: ls}", "launch[0].executable",
         "unsupported entity 'executable'; supported here: arg, group, node, push-ros-namespace"),
        ("- push_ros_namespace: {namespace: a}", "launch[0].push_ros_namespace",
         "unsupported entity 'push_ros_namespace'; supported here: arg, group, node, push-ros-namespace"),
        ("- group: [arg: {name: a, default: b}]", "launch[0].group[0].arg",
         "unsupported entity 'arg' ('arg' only at the top level); supported here: group, node, push-ros-namespace"),
        ("- group: {if: 'true', children: []}", "launch[0].group",
         "expected a list of entities, got dict {'if': 'true', 'children': []}"),
        # keys
        ("- node: {pkg: p, exec: e, if: 'maybe'}", "launch[0].node",
         "if: 'maybe' is not a condition; allowed: true, false, 1, 0 (any case)"),
        ("- node: {pkg: p, exec: e, namespace: a, remap: [], ros_args: x, unless: 'false'}", "launch[0].node",
         "unknown key(s) 'namespace', 'remap', 'ros_args'; allowed keys: args, exec, if, name, output, param, "
         "pkg, unless"),
        ("- arg: {name: a, default: b, choices: [b]}", "launch[0].arg",
         "unknown key(s) 'choices'; allowed keys: default, description, name"),
        ("- push-ros-namespace: {ns: a}", "launch[0].push-ros-namespace",
         "unknown key(s) 'ns'; allowed keys: namespace"),
        ("- node: {pkg: p}", "launch[0].node", "missing required key 'exec'"),
        ("- node: {exec: e}", "launch[0].node", "missing required key 'pkg'"),
        ("- node: [pkg, p]", "launch[0].node", "expected a mapping of attributes, got list ['pkg', 'p']"),
        ("- arg: {name: rate, default: 5}", "launch[0].arg",
         "attribute 'default' must be a string, got int 5; quote it in the YAML, e.g. default: \"5\""),
        ("- arg: {name: a, default: x}\n- arg: {name: a, default: y}", "launch[1].arg",
         "argument 'a' is declared twice"),
        ("- {node: {pkg: p, exec: e}, arg: {name: a}}", "launch[0]",
         "each entity must be a mapping with exactly one key (its type), "
         "got {'node': {'pkg': 'p', 'exec': 'e'}, 'arg': {'name': 'a'}}"),
        # substitutions
        ("- node: {pkg: p, exec: $(env HOME)}", "launch[0].node",
         "in '$(env HOME)': unsupported substitution '$(env HOME)'; supported: $(var NAME), $(find-pkg-share PKG)"),
        ("- node: {pkg: p, exec: $(dirname)/x}", "launch[0].node",
         "in '$(dirname)/x': unsupported substitution '$(dirname)'; supported: $(var NAME), $(find-pkg-share PKG)"),
        ("- arg: {name: a, default: $(var b c)}", "launch[0].arg",
         "in '$(var b c)': unsupported substitution '$(var b c)'; supported: $(var NAME), $(find-pkg-share PKG)"),
        ("- arg: {name: a, default: x}\n- node: {pkg: p, exec: $(var $(var a))}", "launch[1].node",
         "in '$(var $(var a))': '$' outside a substitution, or a nested substitution; "
         "supported: $(var NAME), $(find-pkg-share PKG)"),
        ("- node: {pkg: p, exec: cost $5}", "launch[0].node",
         "in 'cost $5': '$' outside a substitution, or a nested substitution; "
         "supported: $(var NAME), $(find-pkg-share PKG)"),
        ("- node: {pkg: p, exec: $(var nope)}", "launch[0].node",
         "$(var nope): no argument 'nope' is declared above; declared: none"),
        ("- node: {pkg: p, exec: $(var late)}\n- arg: {name: late, default: x}", "launch[0].node",
         "$(var late): no argument 'late' is declared above; declared: none"),
        ("- node: {pkg: p, exec: $(find-pkg-share missing_pkg)}", "launch[0].node",
         "$(find-pkg-share missing_pkg): package 'missing_pkg' not found"),
        # node attributes
        ("- node: {pkg: p, exec: e, output: own_log}", "launch[0].node",
         "output 'own_log' is not supported; allowed: screen, log, both"),
        ("- node: {pkg: p, exec: e, name: 1bad}", "launch[0].node",
         "invalid node name '1bad': letters, digits and '_', not starting with a digit"),
        ("- push-ros-namespace: {namespace: a//b}", "launch[0].push-ros-namespace",
         "invalid namespace '/a//b': tokens separated by single '/', each of letters, digits and '_' not starting "
         "with a digit, at most 255 characters"),
        ("- node: {pkg: p, exec: e, args: \"--msg 'hello world'\"}", "launch[0].node",
         "args \"--msg 'hello world'\": quotes and backslashes are not supported; words are separated by spaces"),
        ("- node: {pkg: p, exec: e, args: [a, b]}", "launch[0].node",
         "attribute 'args' must be a string, got list ['a', 'b']; quote it in the YAML, e.g. args: \"['a', 'b']\""),
        # parameters
        ("- node: {pkg: p, exec: e, param: []}", "launch[0].node",
         "'param' must be a non-empty list of mappings, got []"),
        ("- node: {pkg: p, exec: e, param: [{name: x, value: [1, 2]}]}", "launch[0].node.param[0]",
         "parameter 'x': a value must be a string, integer, float or boolean (a list only through a substitution), "
         "got list [1, 2]"),
        ("- node: {pkg: p, exec: e, param: [{name: x, param: [{name: y, value: 1}]}]}", "launch[0].node.param[0]",
         "unknown key(s) 'param'; allowed keys: name, value"),
        ("- node: {pkg: p, exec: e, param: [{name: x}]}", "launch[0].node.param[0]", "missing required key 'value'"),
        ("- node: {pkg: p, exec: e, param: [{name: a..b, value: 1}]}", "launch[0].node.param[0]",
         "invalid parameter name 'a..b'"),
        ("- node: {pkg: p, exec: e, param: [{from: f.yaml, allow_substs: 'true'}]}", "launch[0].node.param[0]",
         "unknown key(s) 'allow_substs'; allowed keys: from"),
        ("- node: {pkg: p, exec: e, param: [{name: x, value: 1}, {from: f.yaml}]}", "launch[0].node.param[1]",
         "a parameter file after a name/value parameter; write the files first"),
    ],
)
def test_refusals_name_the_file_the_entity_and_what_is_allowed(tmp_path: Path, share, body: str, where: str,
                                                                message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", f"launch:\n{body}\n")
    assert error(launch, share) == f"{launch}: {where}: {message}"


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
def test_substituted_values_must_type_as_a_ros_parameter(tmp_path: Path, share, value: str, message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", f"""\
        launch:
        - arg: {{name: v, default: {json.dumps(value)}}}
        - node: {{pkg: p, exec: e, param: [{{name: x, value: $(var v)}}]}}
        """)
    text = error(launch, share)
    assert text.startswith(f"{launch}: launch[1].node.param[0]: parameter 'x': value ")
    assert message in text


def test_arguments_from_the_caller(tmp_path: Path, share) -> None:
    launch = write(tmp_path / "a.launch.yaml", """\
        launch:
        - arg: {name: corner, description: which wheel}
        - node: {pkg: p, exec: e, name: $(var corner)}
        """)
    assert parse_launch(launch, {"corner": "fl"}, share) == [NodeSpec("p", "e", name="fl")]
    assert error(launch, share, {"other": "1"}) == (
        f"{launch}: launch[0].arg: missing required argument 'corner' (description: 'which wheel'), given: [other]")
    assert error(launch, share, {"corner": "fl", "cornr": "fr"}) == (
        f"{launch}: launch argument(s) 'cornr' not declared by the file; declared: corner")
    with pytest.raises(LaunchError, match=r"^launch argument 'rate' must be a string, got int 5$"):
        parse_launch(launch, {"rate": 5}, share)  # type: ignore[dict-item]


def test_parameter_files_must_exist(tmp_path: Path, share, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    launch = write(tmp_path / "a.launch.yaml", "launch:\n- node: {pkg: p, exec: e, param: [{from: nope.yaml}]}\n")
    assert error(launch, share) == (
        f"{launch}: launch[0].node.param[0]: parameter file '{tmp_path / 'nope.yaml'}' does not exist")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("nodes: []\n", "the root must be a mapping with the single key 'launch', got ['nodes']"),
        ("launch: []\nextra: 1\n", "the root must be a mapping with the single key 'launch', got ['extra', 'launch']"),
        ("- node: {}\n", "the root must be a mapping with the single key 'launch', got list"),
        ("launch: {node: {}}\n", "launch: expected a list of entities, got dict {'node': {}}"),
    ],
)
def test_root_must_be_a_launch_list(tmp_path: Path, share, text: str, message: str) -> None:
    launch = write(tmp_path / "a.launch.yaml", text)
    assert error(launch, share) == f"{launch}: {message}"


def test_unreadable_and_invalid_yaml(tmp_path: Path, share) -> None:
    assert error(tmp_path / "none.launch.yaml", share).startswith(
        f"{tmp_path / 'none.launch.yaml'}: cannot read the launch file: ")
    broken = write(tmp_path / "b.launch.yaml", "launch: [\n")
    assert error(broken, share).startswith(f"{broken}: not valid YAML: ")
