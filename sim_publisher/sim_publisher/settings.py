"""The simulator's parameters, declared once: the scenario, the true plant, the sensor, lockstep, and its own.

A running simulation cannot change its scenario, so every parameter is read-only. The plant
(``plant.*``) is the true corner, which the observer is never told.
"""

from __future__ import annotations

from rclpy.node import Node
from rclpy.parameter import Parameter

from rz_model.parameters.params import Range
from rz_model.physics.plant import PlantParams
from rz_model.physics.sensor import SensorParams
from rz_ros import topics
from rz_ros.lockstep import LockstepParams, declare_lockstep
from rz_ros.parameters import declare_dataclass, declare_scenario, declare_settings, declare_value

__all__ = ["declare_simulator"]


def declare_simulator(node: Node) -> LockstepParams:
    """Declare every parameter of ``corner_sim`` on ``node``; return its lockstep settings."""
    declare_scenario(node, read_only=True)
    declare_dataclass(node, SensorParams(), "sensor", read_only=True)
    declare_dataclass(node, PlantParams(), "plant", read_only=True)  # the true plant; the observer never sees it
    lockstep = declare_lockstep(node)
    declare_settings(node, (
        ("corner", topics.corner_from_namespace(node.get_namespace()), "corner name: fl, fr, rl or rr", None),
        ("wheelbase", 3.0, "front-to-rear axle distance [m]; rear corners run on the front track",
         Range(0.0, 20.0)),
        ("real_time_factor", 1.0, "simulated seconds per wall second; 0 = as fast as possible (in lockstep: "
         "as fast as the consumers allow)", Range(0.0, 100.0)),
        ("publish_clock", False, "publish /clock with the sample time (always in lockstep)", None),
        ("duration", 0.0, "stop after this many simulated seconds; 0 = run until stopped", Range(0.0, 1e7)),
        ("publish_period", 0.01, "wall seconds between wake-ups; the due samples go out together",
         Range(0.0, 1.0, low_open=True)),
        ("ground_truth_state_rate_hz", 100.0, "rate of ground_truth/state [Hz]", Range(0.0, 1e5, low_open=True)),
        ("friction_rate_hz", 100.0, "rate of peak_friction, each carrying its window's min/mean/max [Hz]",
         Range(0.0, 1e5, low_open=True)),
        ("start_delay", 0.3, "wall seconds to wait after wait_for is met", Range(0.0, 60.0)),
        ("streams", "corner", "'corner': each corner's topics in its namespace; 'vehicle': every corner in one "
         "message per stream (/joint_states, /vehicle/ground_truth/*, /vehicle/peak_friction)", None),
    ), read_only=True)
    for name, doc in (("wait_for", "'topic:count' entries; start once each topic has that many subscribers"),
                      ("lockstep.consumers", "fully qualified names of the nodes the simulator waits for in "
                       "lockstep, upstream first (each publishes <name>/progress)")):
        declare_value(node, name, Parameter.Type.STRING_ARRAY, doc)
    return lockstep
