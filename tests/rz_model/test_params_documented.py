"""Every parameter the model's dataclasses declare is documented in the docs (the guide: every
parameter is), by its full dotted name in backticks, as the parameter tables write it."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

from rz_model import levels
from rz_model.parameters.params import ValidatedParams

pytestmark = pytest.mark.offline

DOCS = "\n".join(p.read_text(encoding="utf-8") for p in (Path(__file__).resolve().parents[2] / "docs").glob("*.md"))


def _parameter_classes() -> list[type[ValidatedParams]]:
    found: dict[str, type[ValidatedParams]] = {}
    library = str(Path(levels.__file__).parent)  # the library, not the tests' rz_model folder on pytest's path
    for module in pkgutil.walk_packages([library], "rz_model."):
        for _, cls in inspect.getmembers(importlib.import_module(module.name), inspect.isclass):
            if issubclass(cls, ValidatedParams) and cls is not ValidatedParams:
                found[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return list(found.values())


def test_every_model_parameter_is_in_the_readme() -> None:
    classes = _parameter_classes()
    assert len(classes) >= 10, [c.__name__ for c in classes]  # the walk found the parameter groups
    names = [f"{c.PREFIX}.{f.name}" if c.PREFIX else f.name for c in classes for f in dataclasses.fields(c)]
    assert "input.force_limit" in names and "fusion.accel_limit" in names
    missing = [n for n in names if f"`{n}`" not in DOCS]
    assert not missing, f"not in docs/: {missing}"
