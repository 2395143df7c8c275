"""The import graph of every project package, read with ast: no cycles, public names only, one-way layers."""

from __future__ import annotations

from pathlib import Path

from project_imports import REPO, find_cycles, import_graph, private_uses, project_modules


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
    sample.write_text("from rz_model.params import Range, _fmt\nimport rz_model.params\nfrom rz_bag import writer as w\n"
                      "from rz_bag._version import __version__\n"
                      "x = rz_model.params._fmt(1.0), w._library(), w.BagWriter, rz_model.params.__all__\n")
    assert sorted(what for _, what in private_uses(sample, "sample")) == [
        "private module rz_bag._version", "rz_bag.writer._library", "rz_model.params._fmt", "rz_model.params._fmt"]
    assert list(private_uses(REPO / "ros_pkgs/rz_bag/rz_bag/writer.py", "rz_bag.writer")) == []  # its own package


def test_no_module_takes_a_private_name_from_another() -> None:
    """Across modules only public names: the packages, the tests and the benchmarks."""
    files = {name: module.path for name, module in project_modules().items()} | _loose_files()
    found = [f"{path.relative_to(REPO)}:{line}: {what}"
             for name, path in sorted(files.items()) for line, what in private_uses(path, name)]
    assert not found, "private names used across modules (make them public, with a docstring and in __all__):\n" \
        + "\n".join(found)
