"""The ``recorder`` node: raw CDR messages of the requested topics into a rosbag2 MCAP bag.

Each topic is subscribed once its first publisher shows up in the graph (polled every
0.1 s), with the QoS of :func:`rz_bag.endpoints.subscription_qos`, and registered with the
publishers' offered QoS and type hash. The bag is finalized on SIGINT, SIGTERM and rclpy
shutdown. If the bag cannot be created, the node logs why and exits with status 1.
"""

from __future__ import annotations

import sys
import time
from functools import partial
from typing import Any

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.validate_full_topic_name import validate_full_topic_name

from rz_bag.endpoints import message_class, offered_profile, subscription_qos
from rz_bag.errors import BagError
from rz_bag.metadata import TopicInfo
from rz_bag.writer import DEFAULT_CHUNK_SIZE, BagWriter
from rz_ros.spin import run_node


class Recorder(Node):
    """Records ``topics`` into the bag directory ``output``."""

    def __init__(self) -> None:
        super().__init__("recorder")
        output = self._declare("output", Parameter.Type.STRING, "Bag directory to create; must not exist or be empty")
        topics = self._declare("topics", Parameter.Type.STRING_ARRAY, "Absolute names of the topics to record")
        compression = self._declare("compression", "zstd", "MCAP chunk compression: 'zstd' or 'none'")
        chunk_size = self._declare(
            "chunk_size",
            DEFAULT_CHUNK_SIZE,
            "MCAP chunk size in bytes; a killed recorder loses at most one chunk",
            IntegerRange(from_value=4096, to_value=67_108_864, step=1),
        )
        if not output:
            raise BagError("parameter 'output' is required: the bag directory to create")
        if not topics:
            raise BagError("parameter 'topics' is required: the absolute names of the topics to record")
        for topic in topics:
            try:
                validate_full_topic_name(topic)
            except NameValidationException as err:
                raise BagError(f"parameter 'topics': {topic!r} is not an absolute topic name: {err}") from None
        self._writer = BagWriter(str(output), chunk_size=int(chunk_size), compression=str(compression))
        self._pending: list[str] = sorted(set(topics))
        self.get_logger().info(f"recording {', '.join(self._pending)} to {self._writer.directory}")
        self._timer = self.create_timer(0.1, self._discover)

    def _declare(self, name: str, default: object, description: str, int_range: IntegerRange | None = None) -> Any:
        descriptor = ParameterDescriptor(description=description, read_only=True)
        if int_range is not None:
            descriptor.integer_range = [int_range]
        return self.declare_parameter(name, default, descriptor).value

    def _discover(self) -> None:
        for topic in list(self._pending):
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            self._pending.remove(topic)
            type_name = publishers[0].topic_type
            offers = [p for p in publishers if p.topic_type == type_name]
            offered = [offered_profile(p.qos_profile) for p in offers]
            type_hash = str(offers[0].topic_type_hash)  # "INVALID" if the RMW did not fill it in; then
            type_hash = "" if type_hash == "INVALID" else type_hash  # the writer looks it up
            info = TopicInfo(topic, type_name, offered_qos_profiles=offered, type_description_hash=type_hash)
            try:
                channel = self._writer.add_topic(info)
                cls = message_class(type_name)
            except BagError as err:
                self.get_logger().error(f"not recording {topic}: {err}")
                continue
            qos = subscription_qos(offered)
            self.create_subscription(cls, topic, partial(self._record, channel), qos, raw=True)
            self.get_logger().debug(f"subscribed to {topic} [{type_name}], {qos.reliability.name.lower()}")
        if not self._pending:
            self._timer.cancel()

    def _record(self, channel: int, data: bytes) -> None:
        self._writer.write(channel, time.time_ns(), data)  # receive time on the system clock, as rosbag2

    def close(self) -> None:
        """Finalize the bag (idempotent); a bag that cannot be finalized sets exit code 1."""
        try:
            info = self._writer.close()
        except BagError as err:
            self.get_logger().error(str(err))
            self.exit_code = 1
            return
        self.get_logger().info(f"closed {self._writer.directory}: {info.message_count} messages")


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_bag recorder``; exit status 1 if the bag cannot be created or closed."""
    return run_node(lambda _corner: Recorder(), args, startup_errors=(BagError, ParameterException), startup_status=1)


if __name__ == "__main__":
    sys.exit(main())
