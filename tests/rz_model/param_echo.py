"""Print, as one JSON line, every parameter that rcl read from this process's --params-file.

Usage: python param_echo.py --ros-args --params-file FILE. Each parameter maps to
[ParameterType name, value]; non-finite doubles are written as repr strings ("inf", "nan").
"""

from __future__ import annotations

import json
import math
import sys

import rclpy
from rclpy.node import Node


def _plain(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return [_plain(item) for item in value]  # type: ignore[union-attr]
    return value


def main() -> None:
    rclpy.init(args=sys.argv)
    node = Node("param_echo", automatically_declare_parameters_from_overrides=True)
    builtin = ("use_sim_time", "start_type_description_service")
    names = [n for n in node.get_parameters_by_prefix("") if n not in builtin]
    values = node.get_parameters(names)
    print(json.dumps({name: [p.type_.name, _plain(p.value)] for name, p in zip(names, values, strict=True)}))
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
