"""The import graph of every project package, read with ast: no cycles, public names only, one-way layers."""

from __future__ import annotations

from pathlib import Path

import pytest
from project_imports import REPO, Module, find_cycles, import_graph, is_ros, package_dirs, private_uses, project_modules

pytestmark = pytest.mark.offline

# The dependency picture of docs/index.md "Layout": imports go only to a lower layer, never sideways or up.
LAYERS = {
    "rz_model": 0, "rz_cdr": 0,  # pure: numpy / stdlib, no ROS
    "rz_ros": 1,  # the rclpy glue
    "rz_bag": 2, "rz_observer": 2, "rz_monitor": 2, "sim_publisher": 2,  # nodes (rz_bag: also the offline reader)
    "rz_bridge": 3,  # the Foxglove bridge node, over rz_bag's schemas and QoS
    "rz_bringup": 4,  # the `rz` command, launch files
}


def test_cycle_finder_finds_cycles_and_only_cycles() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": {"e"}, "e": {"d"}, "f": {"a"}, "g": set()}
    assert find_cycles(graph) == [["a", "b", "c"], ["d", "e"]]
    assert find_cycles({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


def test_the_graph_sees_module_level_function_level_and_type_checking_imports() -> None:
    modules = project_modules()
    assert {"rz_model", "rz_cdr", "rz_ros", "rz_bag", "rz_observer", "rz_monitor", "sim_publisher",
            "rz_bringup"} <= {m.package for m in modules.values()}
    refs = import_graph(modules)["rz_bringup.report"]["rz_bringup.report_figures"]
    assert any(r.in_function for r in refs)  # the deferred import in render_report counts
    refs = import_graph(modules)["rz_bringup.report_figures"]["rz_bringup.report_data"]
    assert all(r.type_checking for r in refs)  # and so does an import for types only


def test_no_import_cycles() -> None:
    """Every import counts (module level, in a function, under TYPE_CHECKING): a deferred import hides no cycle."""
    graph = import_graph(project_modules())
    cycles = find_cycles({name: set(targets) for name, targets in graph.items()})
    lines = []
    for cycle in cycles:
        members = set(cycle)
        lines.append(" <-> ".join(cycle) + ": " + "; ".join(
            f"{ref.where()} imports {ref.target}"
            for name in cycle for target, refs in sorted(graph[name].items()) if target in members for ref in refs))
    assert not cycles, "import cycles:\n" + "\n".join(lines)


def _loose_files() -> dict[str, Path]:
    """Tests and benchmarks (not packages), named by their path."""
    files = sorted([*REPO.glob("tests/**/*.py"), *REPO.glob("bench/**/*.py")])
    return {".".join(f.relative_to(REPO).with_suffix("").parts): f for f in files}


def test_private_name_finder(tmp_path: Path) -> None:
    sample = tmp_path / "sample.py"
    sample.write_text("from rz_model.parameters.params import Range, _fmt\nimport rz_model.parameters.params\n"
                      "from rz_bag import writer as w\nfrom rz_bag._version import __version__\n"
                      "x = (rz_model.parameters.params._fmt(1.0), w._library(), w.BagWriter,\n"
                      "     rz_model.parameters.params.__all__)\n")
    assert sorted(what for _, what in private_uses(sample, "sample")) == [
        "private module rz_bag._version", "rz_bag.writer._library", "rz_model.parameters.params._fmt",
        "rz_model.parameters.params._fmt"]
    assert list(private_uses(REPO / "ros_pkgs/rz_bag/rz_bag/writer.py", "rz_bag.writer")) == []  # its own package


def test_no_module_takes_a_private_name_from_another() -> None:
    """Across modules only public names: the packages, the tests and the benchmarks."""
    files = {name: module.path for name, module in project_modules().items()} | _loose_files()
    found = [f"{path.relative_to(REPO)}:{line}: {what}"
             for name, path in sorted(files.items()) for line, what in private_uses(path, name)]
    assert not found, "private names used across modules (make them public, with a docstring and in __all__):\n" \
        + "\n".join(found)


def test_every_package_has_a_layer() -> None:
    assert set(LAYERS) == set(package_dirs())


def test_imports_go_only_to_lower_layers() -> None:
    """rz_model and rz_cdr import no other rz package; nodes import neither each other nor rz_bringup."""
    wrong = [f"{ref.where()}: {module.package} (layer {LAYERS[module.package]}) imports {ref.target} "
             f"(layer {LAYERS[ref.top]})"
             for module in project_modules().values() for ref in module.imports
             if ref.top in LAYERS and ref.top != module.package and LAYERS[ref.top] >= LAYERS[module.package]]
    assert not wrong, "imports against the layers:\n" + "\n".join(wrong)


def test_nothing_below_rz_bringup_imports_it() -> None:
    wrong = [ref.where() for module in project_modules().values() if module.package != "rz_bringup"
             for ref in module.imports if ref.top == "rz_bringup"]
    assert not wrong, wrong


def test_the_pure_packages_import_no_ros() -> None:
    """rz_model and rz_cdr: no rclpy, no message package, nothing from a ROS wheel; not even for types."""
    wrong = [f"{ref.where()} imports {ref.target}" for module in project_modules().values()
             if module.package in ("rz_model", "rz_cdr") for ref in module.imports if is_ros(ref.target)]
    assert not wrong, wrong


def _reaches_ros(modules: dict[str, Module]) -> set[str]:
    """Modules that import ROS (or rz_ros), directly or through other project modules, by any import."""
    graph = import_graph(modules)
    direct = {name for name, m in modules.items() if any(is_ros(r.target) or r.top == "rz_ros" for r in m.imports)}
    reaching, changed = set(direct), True
    while changed:
        changed = False
        for name, targets in graph.items():
            if name not in reaching and reaching & set(targets):
                reaching.add(name)
                changed = True
    return reaching


def test_rz_bags_offline_modules_need_neither_rclpy_nor_rz_ros() -> None:
    """Only the nodes (``*_node``) and their rclpy conversions (``endpoints``) reach rclpy; the reader,
    writer, columns, repair, ... stay usable without ROS, as ``rz analyze`` and ``rz bag repair`` use them."""
    modules = project_modules()
    bag = {name for name, m in modules.items() if m.package == "rz_bag"}
    online = {name for name in bag if name.endswith("_node") or name == "rz_bag.endpoints"}
    assert len(online) >= 3 and len(bag - online) >= 8
    reaching = _reaches_ros(modules) & bag
    assert reaching - online == set(), f"offline rz_bag modules that reach rclpy or rz_ros: {sorted(reaching - online)}"
    assert online <= reaching  # the split is real: the node side does need ROS


# The rooms of rz_model, from the ground up (docs/api.md, rz_model/__init__.py): a module imports only from
# its own floor and the floors below it, so physics never imports estimation and estimation never monitoring.
FLOORS = {
    "rz_model.errors": 1, "rz_model.levels": 1,
    "rz_model.parameters": 2,
    "rz_model.soil": 3,
    "rz_model.physics": 4,
    "rz_model.estimation": 5, "rz_model.config": 5,
    "rz_model.monitoring": 6,
    "rz_model.pipelines": 7,
    "rz_model.reference": 8,
}


def _floor(module: str) -> int | None:
    parts = module.split(".")
    for n in (3, 2):
        room = ".".join(parts[:n])
        if room in FLOORS:
            return FLOORS[room]
    return None


def test_every_rz_model_module_is_in_a_room() -> None:
    model = [name for name, m in project_modules().items() if m.package == "rz_model" and name != "rz_model"]
    assert len(model) >= 40, model
    assert [name for name in model if _floor(name) is None] == []
    assert {name.split(".")[1] for name in model} >= {"parameters", "soil", "physics", "estimation", "monitoring",
                                                       "pipelines", "reference"}


def test_inside_rz_model_imports_go_only_down_the_floors() -> None:
    wrong = [f"{ref.where()}: {name} (floor {_floor(name)}) imports {ref.target} (floor {_floor(ref.target)})"
             for name, module in project_modules().items() if module.package == "rz_model" and name != "rz_model"
             for ref in module.imports if ref.top == "rz_model" and (_floor(ref.target) or 0) > (_floor(name) or 0)]
    assert not wrong, "imports up a floor inside rz_model:\n" + "\n".join(wrong)


def test_the_floor_check_catches_an_upward_import() -> None:
    assert _floor("rz_model.physics.dynamics") == 4 and _floor("rz_model.estimation.observer") == 5
    assert _floor("rz_model.levels") == 1 and _floor("rz_model.config") == 5
    assert _floor("rz_model.physics.dynamics") < _floor("rz_model.monitoring.alarms")  # physics may not import it
