"""venv_build.py's fix of the ROS wheels' exported CMake files: this interpreter's include directories, and never
an edit through the hard link that uv's cache shares with every other venv."""

from __future__ import annotations

import importlib.util
import os
import sysconfig
from pathlib import Path
from types import ModuleType

import numpy
import pytest

pytestmark = pytest.mark.offline

SCRIPT = Path(__file__).resolve().parents[2] / "ros_pkgs" / "rz_interfaces" / "venv_build.py"
# As the wheels ship it (the manylinux builder's paths), and as an older venv_build.py left it in uv's cache
# (another venv's numpy); the ${_IMPORT_PREFIX} entry is the package's own and must stay.
EXPORT = ('set_target_properties(std_msgs::std_msgs__rosidl_generator_py PROPERTIES\n'
          '  INTERFACE_INCLUDE_DIRECTORIES "${_IMPORT_PREFIX}/include/std_msgs;{python};{numpy}"\n)\n'
          '# the two-entry form the wheels export for the generator_py target itself\n'
          'set_target_properties(std_msgs::x PROPERTIES\n  INTERFACE_INCLUDE_DIRECTORIES "{python};{numpy}"\n)\n')


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("venv_build", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _export(python: str, numpy_include: str) -> str:
    return EXPORT.replace("{python}", python).replace("{numpy}", numpy_include)


@pytest.mark.parametrize(("python", "numpy_include"), [
    ("/opt/python/cp311-cp311/include/python3.11",
     "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"),
    ("/opt/python/cp311-cp311/include/python3.11", "/tmp/gone/.venv/lib/python3.11/site-packages/numpy/_core/include"),
], ids=["as-shipped", "another-venvs"])
def test_exported_include_directories_become_this_interpreters(tmp_path: Path, python: str,
                                                                numpy_include: str) -> None:
    cache = tmp_path / "uv-cache" / "export_std_msgs__rosidl_generator_pyExport.cmake"
    cache.parent.mkdir()
    cache.write_text(_export(python, numpy_include))
    installed = tmp_path / "venv" / "share" / "std_msgs" / "cmake" / cache.name
    installed.parent.mkdir(parents=True)
    os.link(cache, installed)  # uv installs from its cache by hard link

    fix = _script().fix_exported_cmake
    assert fix(tmp_path / "venv") == 1
    assert installed.read_text() == _export(sysconfig.get_paths()["include"], numpy.get_include())
    assert cache.read_text() == _export(python, numpy_include)  # the cache's copy untouched
    assert installed.stat().st_nlink == 1 and cache.stat().st_nlink == 1
    assert [p.name for p in installed.parent.iterdir()] == [installed.name]  # no temporary file left
    assert fix(tmp_path / "venv") == 0  # idempotent
