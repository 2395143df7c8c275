"""Every public name of ``rz_model`` has a docstring, and the API reference (docs/api.md) renders every module."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

from rz_model import levels

pytestmark = pytest.mark.offline

API_PAGE = Path(__file__).resolve().parents[2] / "docs" / "api.md"


def _modules() -> list[str]:
    library = str(Path(levels.__file__).parent)  # the library, not the tests' rz_model folder on pytest's path
    return sorted(m.name for m in pkgutil.walk_packages([library], "rz_model.") if not m.ispkg)


def _undocumented(module_name: str) -> list[str]:
    module = importlib.import_module(module_name)
    missing = [] if module.__doc__ else [module_name]
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if not obj.__doc__:
            missing.append(f"{module_name}.{name}")
        if inspect.isclass(obj):
            for member_name, member in vars(obj).items():
                function = member.fget if isinstance(member, property) else getattr(member, "__func__", member)
                if not member_name.startswith("_") and inspect.isfunction(function) and not function.__doc__:
                    missing.append(f"{module_name}.{name}.{member_name}")
    return missing


def test_every_public_name_has_a_docstring() -> None:
    modules = _modules()
    assert len(modules) >= 30, modules  # the walk found the library
    missing = [name for module in modules for name in _undocumented(module)]
    assert not missing, f"no docstring: {missing}"


def test_the_api_reference_renders_every_module() -> None:
    rendered = set(re.findall(r"^::: (rz_model\.[\w.]+)$", API_PAGE.read_text(encoding="utf-8"), re.M))
    assert set(_modules()) <= rendered, sorted(set(_modules()) - rendered)
