"""The import graph of every project package, read with ast: no cycles, public names only, one-way layers."""

from __future__ import annotations

from project_imports import find_cycles, import_graph, project_modules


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
