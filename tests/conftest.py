"""Shared test set-up: an isolated ROS domain per test run, localhost-only discovery."""

from __future__ import annotations

import os

# Before any rclpy import: every test process and every child it starts inherits these.
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 130))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
