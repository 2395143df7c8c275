"""The ``recorder`` node: raw CDR messages of the requested topics into a rosbag2 MCAP bag.

Each topic is subscribed once its first publisher shows up in the graph (polled every
0.1 s), with the QoS of :func:`rz_bag.endpoints.subscription_qos`, and registered with the
publishers' offered QoS and type hash. The bag is finalized on SIGINT, SIGTERM and rclpy
shutdown, and split as ``ros2 bag record`` does with ``max_bag_size`` / ``max_bag_duration``
(:mod:`rz_bag.writer`). If the bag cannot be created, the node logs why and exits with status 1.

``scenario_file`` names the parameter file the graph runs with (``rz graph`` and
``graph.launch.yaml`` pass the one every node reads): it is in the bag, as ``params.yaml`` and
in every MCAP file, before the first message (:mod:`rz_bag.scenario`), with the code version.
Without it (a standalone recorder) the bag carries no scenario.

In lockstep (``lockstep.enabled``) the recorder follows the progress of every node whose topics
it records (``lockstep.upstream``, :mod:`rz_ros.lockstep`) and publishes its own once it has
written what came before; it is ready for the first sample once every topic that has a
publisher is subscribed and matched.

Under ``use_sim_time`` a message's log time is its receive time on the node's (simulated) clock,
as ``ros2 bag record --use-sim-time`` records it; what arrives before the first ``/clock`` is held
(:mod:`rz_bag.recording`). If writing fails later (disk full, file size limit), the node reports
ERROR ``recorder: bag`` on ``/diagnostics`` at once and every ``diagnostic_updater.period``, and
keeps running so that nothing else in the graph is disturbed; it exits with status 1, leaving the
bag for ``rz bag repair``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from functools import partial

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.subscription import Subscription
from rclpy.validate_full_topic_name import validate_full_topic_name

from rz_bag.endpoints import message_class, offered_profile, subscription_qos
from rz_bag.errors import BagError
from rz_bag.metadata import TopicInfo
from rz_bag.recording import Recording
from rz_bag.scenario import code_version, read_scenario_file
from rz_bag.writer import DEFAULT_CHUNK_SIZE, MAX_BAG_SIZE, MIN_BAG_SIZE, BagWriter
from rz_ros import local_bus
from rz_ros.diagnostics import DiagnosticsPublisher, StatusReport
from rz_ros.lockstep import Follower, declare_lockstep, inputs_matched, upstream_of
from rz_ros.parameters import declare_value
from rz_ros.spin import run_node
from rz_ros.timers import steady_timer

_OK, _ERROR = int.from_bytes(DiagnosticStatus.OK), int.from_bytes(DiagnosticStatus.ERROR)


class Recorder(Node):
    """Records ``topics`` into the bag directory ``output``."""

    def __init__(self) -> None:
        super().__init__("recorder")
        output = declare_value(self, "output", Parameter.Type.STRING,
                               "Bag directory to create; must not exist or be empty")
        topics = declare_value(self, "topics", Parameter.Type.STRING_ARRAY, "Absolute names of the topics to record")
        compression = declare_value(self, "compression", "zstd", "MCAP chunk compression: 'zstd' or 'none'")
        chunk_size = declare_value(self, "chunk_size", DEFAULT_CHUNK_SIZE,
                                   "MCAP chunk size in bytes; a killed recorder loses at most one chunk",
                                   (4096, 67_108_864))
        max_size = declare_value(self, "max_bag_size", 0, "split the bag when a file reaches this many bytes; "
                                 f"0 = no splitting, else at least {MIN_BAG_SIZE}", (0, MAX_BAG_SIZE))
        max_duration = declare_value(self, "max_bag_duration", 0.0, "split the bag when a file spans more than this "
                                     "many seconds; 0 = no splitting", (0.0, 1e9))
        scenario_file = declare_value(self, "scenario_file", "", "parameter file the graph runs with, kept in the "
                                      "bag as params.yaml (directory and MCAP); '' = none")
        if max_size and max_size < MIN_BAG_SIZE:
            raise BagError(f"max_bag_size must be 0 (no splitting) or in [{MIN_BAG_SIZE}, {MAX_BAG_SIZE}] bytes, "
                           f"got {max_size}")
        if not output:
            raise BagError("parameter 'output' is required: the bag directory to create")
        if not topics:
            raise BagError("parameter 'topics' is required: the absolute names of the topics to record")
        for topic in topics:
            try:
                validate_full_topic_name(topic)
            except NameValidationException as err:
                raise BagError(f"parameter 'topics': {topic!r} is not an absolute topic name: {err}") from None
        scenario = read_scenario_file(str(scenario_file)) if scenario_file else None
        self._writer = BagWriter(str(output), chunk_size=int(chunk_size), compression=str(compression),
                                 max_bag_size=int(max_size), max_bag_duration_ns=round(float(max_duration) * 1e9),
                                 scenario=scenario, code_version=code_version() if scenario is not None else "")
        self._diagnostics = DiagnosticsPublisher(self, "", self._report)
        self._pending: list[str] = sorted(set(topics))
        self._recorded: list[Subscription | local_bus.LocalSubscription] = []
        # Node.get_logger, not self.get_logger: mypy's untyped_calls_exclude misses inherited methods.
        self._log: RcutilsLogger = Node.get_logger(self)
        self._log.info(f"recording {', '.join(self._pending)} to {self._writer.directory}")
        self._timer = steady_timer(self, 0.1, self._discover)
        # lockstep.upstream: the progress topics of the nodes whose topics are recorded
        lockstep = declare_lockstep(self, ["/clock"])
        self._follower = Follower(self, upstream_of(self), self._ready, lambda _now: None) if lockstep.enabled else None
        clock = self.get_clock()
        # Receive time on the node's clock: simulated under use_sim_time, else the system clock, as rosbag2.
        now_ns: Callable[[], int] = ((lambda: clock.now().nanoseconds) if self.get_parameter("use_sim_time").value
                                     else time.time_ns)
        self._recording = Recording(self._writer, now_ns, self._log, self._diagnostics.publish)

    def _discover(self) -> None:
        self._recording.check_clock()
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
                self._log.error(f"not recording {topic}: {err}")
                continue
            qos = subscription_qos(offered)
            record = partial(self._recording.record, channel)
            # In a composed process its own data topics come straight from their publishers (rz_ros.local_bus).
            self._recorded.append(local_bus.subscription(self, topic, record)
                                  or self.create_subscription(cls, topic, record, qos, raw=True))
            self._log.debug(f"subscribed to {topic} [{type_name}], {qos.reliability.name.lower()}")
        if not self._pending:
            self._timer.cancel()

    def _ready(self) -> bool:
        """In lockstep, ready for the first sample: every topic with a publisher is subscribed, and matched."""
        if any(self.count_publishers(topic) for topic in self._pending):
            return False
        return inputs_matched(self, self._recorded)

    def _report(self) -> dict[str, StatusReport]:
        # Values are bare numbers (counts here); the bag's directory is text, so it is in the message.
        if self._recording.failure is not None:
            return {"bag": (_ERROR, f"recording to {self._writer.directory} stopped: {self._recording.failure}", {})}
        return {"bag": (_OK, f"recording to {self._writer.directory}", {
            "messages": self._writer.message_count, "files": len(self._writer.info().files)})}

    @property
    def exit_code(self) -> int:
        """1 once the bag could not be written or finalized, else 0."""
        return self._recording.exit_code

    def close(self) -> None:
        """Finalize the bag (idempotent); a bag that cannot be finalized sets exit code 1."""
        self._recording.close()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_bag recorder``; exit status 1 if the bag cannot be created or closed."""
    return run_node(lambda _corner: Recorder(), args, startup_errors=(BagError, ParameterException), startup_status=1)


if __name__ == "__main__":
    sys.exit(main())
