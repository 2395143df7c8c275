"""Build rz_interfaces (ament_cmake + rosidl) into the running Python's virtualenv, from the ROS wheels on PyPI.

Usage: ``python ros_pkgs/rz_interfaces/venv_build.py [--build-dir DIR]`` with the venv's python
(``make`` does this after installing the project). In a ROS workspace, colcon builds the package
as any ament_cmake package instead, and this script is not used.

Steps:

1. The wheels' exported CMake files name the wheel builder's Python and numpy include directories
   (under ``/opt/python/cp311-cp311/``); cmake refuses a target whose include directory does not
   exist, so they are pointed at this interpreter's own (idempotent). Each changed file is replaced
   by a new one, never written through: uv hard-links a venv's files to its cache, and a file
   edited in place would point every later venv at this one's numpy. A file that already names
   another venv's (so edited, by an older version of this script) is pointed at ours as well.
2. cmake configures with the venv as ``CMAKE_PREFIX_PATH`` and ``CMAKE_INSTALL_PREFIX`` (ninja if
   found), builds and installs: the C and C++ type support libraries into ``<venv>/lib``, the
   Python message modules into the venv's site-packages, the .msg/.idl files and the ament index
   entries into ``<venv>/share``, as the ROS wheels themselves lay out.
3. Nothing is done when the last build is newer than every source file (unless ``--force``).

Exit status 0 on success; otherwise cmake's output and status 1.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCES = ("CMakeLists.txt", "package.xml", "msg")


# An include directory in an exported CMake file: a whole ";"- or quote-delimited absolute path that ends in a
# Python include directory or numpy's: the wheel builder's (/opt/python/cp311-cp311/...), or another venv's.
# (numpy 2's _core; a free-threaded python3.13t is not matched: the wheels are cp311.)
_INCLUDE = re.compile(r'(?<=[";])/[^";\n]*?(?P<kind>/include/python3\.\d+|/site-packages/numpy/_core/include)'
                      r'(?=[";])')


def fix_exported_cmake(prefix: Path) -> int:
    """Point the wheels' exported CMake files at this interpreter's include directories; return how many changed."""
    import numpy

    here = {"include": sysconfig.get_paths()["include"], "numpy": numpy.get_include()}

    def replace(match: re.Match[str]) -> str:
        return here["numpy"] if "numpy" in match["kind"] else here["include"]

    changed = 0
    for path in (prefix / "share").glob("*/cmake/*.cmake"):
        text = path.read_text()
        new = _INCLUDE.sub(replace, text)
        if new != text:
            handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            try:
                with os.fdopen(handle, "w") as fresh:
                    fresh.write(new)
                shutil.copymode(path, name)
                os.replace(name, path)  # a new inode: the file uv's cache shares with other venvs stays as it was
            finally:
                if os.path.exists(name):
                    os.unlink(name)
            changed += 1
    return changed


def _newest_source() -> float:
    files = [p for name in SOURCES for p in ([HERE / name] if (HERE / name).is_file() else (HERE / name).rglob("*"))]
    return max(p.stat().st_mtime for p in files if p.is_file())


def _installed(prefix: Path) -> bool:
    marker = prefix / "share" / "ament_index" / "resource_index" / "packages" / "rz_interfaces"
    python_module = Path(sysconfig.get_paths()["purelib"]) / "rz_interfaces" / "msg" / "__init__.py"
    return marker.exists() and python_module.exists()


def _stamp(prefix: Path) -> Path:
    return prefix / "share" / "rz_interfaces" / "venv_build.stamp"


def up_to_date(prefix: Path) -> bool:
    """Whether the package is installed and was built after its sources last changed."""
    stamp = _stamp(prefix)
    return _installed(prefix) and stamp.exists() and stamp.stat().st_mtime >= _newest_source()


def build(prefix: Path, build_dir: Path) -> int:
    """Configure, build and install; return the exit status."""
    fix_exported_cmake(prefix)
    generator = ["-G", "Ninja"] if shutil.which("ninja") else []
    steps = [
        ["cmake", "-S", str(HERE), "-B", str(build_dir), *generator,
         f"-DCMAKE_PREFIX_PATH={prefix}", f"-DCMAKE_INSTALL_PREFIX={prefix}",
         f"-DPython3_EXECUTABLE={sys.executable}", "-DBUILD_TESTING=OFF", "-DCMAKE_BUILD_TYPE=Release"],
        ["cmake", "--build", str(build_dir)],
        ["cmake", "--install", str(build_dir)],
    ]
    for step in steps:
        done = subprocess.run(step, capture_output=True, text=True)
        if done.returncode != 0:
            sys.stderr.write(f"error: {' '.join(step)} failed (exit {done.returncode}):\n{done.stdout}{done.stderr}")
            return 1
    if not _installed(prefix):
        sys.stderr.write("error: rz_interfaces installed, but its index entry or Python module is missing\n")
        return 1
    _stamp(prefix).write_text("built by venv_build.py\n")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", type=Path, default=Path(sys.prefix) / "build" / "rz_interfaces")
    parser.add_argument("--force", action="store_true", help="rebuild even when up to date")
    args = parser.parse_args(argv)
    prefix = Path(sys.prefix)
    if prefix == Path(sys.base_prefix):
        sys.stderr.write("error: run this with a virtualenv's python: it installs into sys.prefix\n")
        return 1
    if not args.force and up_to_date(prefix):
        return 0
    return build(prefix, args.build_dir)


if __name__ == "__main__":
    raise SystemExit(main())
