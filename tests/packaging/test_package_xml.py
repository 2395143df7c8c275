"""Every package.xml declares what its code imports, as ``rosdep check`` would require, and nothing else.

exec_depend (``<depend>`` counts too) must equal the packages the package's own modules import
(at module level, in functions, optional ones in ``try``; not those only under ``TYPE_CHECKING``),
plus the packages whose nodes it starts (launch files' ``pkg:``, ``rz_bringup.packages.EXECUTABLES``).
test_depend must equal what the package's tests (``tests/<package>/`` and the helpers they import)
import beyond that, plus pytest.  Processes the tests start are not counted.

pytestmark = pytest.mark.offline
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import pytest
import yaml
from project_imports import REPO, ImportRef, file_imports, is_ros, is_stdlib, package_dirs, project_modules

from rz_bringup.packages import EXECUTABLES

pytestmark = pytest.mark.offline

# Top-level Python module -> rosdep key, from ros/rosdistro rosdep/python.yaml (checked 2026-08).
# A ROS package's key is its own name (found by project_imports.is_ros); ours are their names.
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "psutil": "python3-psutil",
    "rosbags": "python3-rosbags-pip",  # rosdistro's own key for rosbags is a pip key
    # No key in rosdistro for these: rosdep's pip convention, python3-<pip name>-pip (to be added upstream,
    # or in a local rosdep source, before `rosdep install` can resolve them).
    "mcap": "python3-mcap-pip",
    "zstandard": "python3-zstandard-pip",
    "lz4": "python3-lz4-pip",
    "distributed": "python3-distributed-pip",
    "foxglove": "python3-foxglove-sdk-pip",
    "selenium": "python3-selenium",
}
PACKAGES = sorted(package_dirs())


def rosdep_key(ref: ImportRef) -> str:
    if ref.top in package_dirs() or is_ros(ref.target):
        return ref.top
    if ref.top not in ROSDEP_KEYS:
        pytest.fail(f"{ref.where()} imports {ref.top}: add its rosdep key to ROSDEP_KEYS in {Path(__file__).name}")
    return ROSDEP_KEYS[ref.top]


def keys(refs: Iterable[ImportRef], local: Iterable[str] = ()) -> dict[str, list[str]]:
    """rosdep key -> where it is imported, for the imports that need something at run time.

    ``local``: top-level names of the tests' helper modules, which need no key.
    """
    out: dict[str, list[str]] = {}
    helpers = set(local)
    for ref in refs:
        if not ref.type_checking and not is_stdlib(ref.top) and ref.top not in helpers:
            out.setdefault(rosdep_key(ref), []).append(ref.where())
    return out


def started_packages(package: str) -> dict[str, list[str]]:
    """Packages whose nodes this package starts: its launch files' ``pkg:``, and rz_bringup's EXECUTABLES."""
    out: dict[str, list[str]] = {}
    share = package_dirs()[package].parent
    for launch in sorted(share.glob("launch/*.launch.yaml")):
        stack = [yaml.safe_load(launch.read_text())]
        while stack:
            item = stack.pop()
            if isinstance(item, dict):
                if isinstance(item.get("pkg"), str):
                    out.setdefault(item["pkg"], []).append(str(launch.relative_to(REPO)))
                stack.extend(item.values())
            elif isinstance(item, list):
                stack.extend(item)
    if package == "rz_bringup":
        for (pkg, _), module in EXECUTABLES.items():
            out.setdefault(module.split(".")[0], []).append("rz_bringup.packages.EXECUTABLES")
            assert module.split(".")[0] == pkg
    return out


def package_test_files(package: str) -> list[Path]:
    """``tests/<package>/*.py`` and the helper modules they import from there or from ``tests/``."""
    directory = REPO / "tests" / package
    todo, seen = sorted(directory.glob("*.py")), set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for ref in file_imports(path, path.stem):
            for helper in (directory / f"{ref.top}.py", REPO / "tests" / f"{ref.top}.py"):
                if helper.is_file():
                    todo.append(helper)
    return sorted(seen)


def declared(package: str) -> tuple[set[str], set[str]]:
    xml = package_dirs()[package].parent / "package.xml"
    root = ET.parse(xml).getroot()
    assert root.get("format") == "3" and root.findtext("name") == package, xml
    exec_ = {e.text.strip() for tag in ("exec_depend", "depend") for e in root.iter(tag) if e.text}
    test = {e.text.strip() for e in root.iter("test_depend") if e.text}
    return exec_, test


def diff(kind: str, wanted: dict[str, list[str]], have: set[str]) -> list[str]:
    lines = [f"  missing <{kind}>{key}</{kind}>  (needed by {', '.join(sorted(set(wanted[key]))[:3])})"
             for key in sorted(set(wanted) - have)]
    lines += [f"  extra   <{kind}>{key}</{kind}>  (nothing imports or starts it)" for key in sorted(have - set(wanted))]
    return lines


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_what_the_code_imports(package: str) -> None:
    modules = [m for m in project_modules().values() if m.package == package]
    needed = keys(ref for m in modules for ref in m.imports)
    for key, where in started_packages(package).items():
        needed.setdefault(key, []).extend(where)
    needed.pop(package, None)
    tests = package_test_files(package)
    test_refs = (ref for f in tests for ref in file_imports(f, f.stem))
    test_needed = {k: v for k, v in keys(test_refs, local=[f.stem for f in tests]).items()
                   if k not in needed and k != package}
    if tests:
        test_needed.setdefault("python3-pytest", [f"pytest, which runs tests/{package}/"])
    exec_, test = declared(package)
    problems = diff("exec_depend", needed, exec_) + diff("test_depend", test_needed, test)
    assert not problems, f"{package}/package.xml does not match its imports:\n" + "\n".join(problems)


def test_the_key_table_is_used_and_names_real_imports() -> None:
    """A stale entry in ROSDEP_KEYS would hide nothing, but would mislead: every one must be imported somewhere."""
    tops = {ref.top for m in project_modules().values() for ref in m.imports}
    tops |= {ref.top for package in PACKAGES for f in package_test_files(package) for ref in file_imports(f, f.stem)}
    assert set(ROSDEP_KEYS) <= tops, set(ROSDEP_KEYS) - tops
