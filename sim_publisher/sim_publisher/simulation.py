"""The corners one process simulates, driven together: one start, one wake-up, one ``/clock``, one lockstep gate.

``run_node(Simulation(CornerSim).corner, args)`` builds a :class:`~sim_publisher.corner_sim.CornerSim`
per corner of ``--corners``; the first hosts the wake-up timer, ``/clock`` and, in lockstep, the
consumers' progress subscriptions. Every wake-up publishes each corner's due samples, sample by
sample, so the corners share one stamp grid. What is due comes from :mod:`sim_publisher.schedule`.

Start: once every corner's ``wait_for`` is met, ``start_delay`` later (the allowance for the
readers to match); in lockstep, also once every consumer has answered the ``/clock`` stamped just
before the first sample. In lockstep the drive then runs at most ``lockstep.window`` ahead of the
slowest consumer, publishes ``/clock`` every half window, and after the last sample moves the
clock on by ``lockstep.tail`` and waits until every consumer has caught up with it. A consumer
that makes no progress for ``lockstep.timeout`` (``lockstep.start_timeout`` before the start)
stops the drive: one error line names it, and the process exits with status 1.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol

from rclpy.clock import Clock as RosClock
from rclpy.clock_type import ClockType
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock

from rz_model.errors import ParameterError
from rz_model.physics.scenario import Scenario
from rz_ros.lockstep import PROGRESS_QOS, LockstepParams
from rz_ros.qos import CLOCK_QOS
from rz_ros.stamps import set_stamp
from sim_publisher.corner_samples import BLOCK, CornerSamples
from sim_publisher.schedule import LockstepGate, Pace, sample_index, window_samples
from sim_publisher.vehicle_streams import VehicleStreams


class Corner(Protocol):
    """What the simulation asks of a corner's node (:class:`sim_publisher.corner_sim.CornerSim`)."""

    start_ns: int  # the stamp of sample 0, set by the simulation
    finished: bool  # set by the simulation: the process may end
    exit_code: int

    @property
    def values(self) -> Mapping[str, Any]:
        """Its parameters."""

    @property
    def scenario(self) -> Scenario:
        """Its scenario."""

    @property
    def lockstep(self) -> LockstepParams:
        """Its ``lockstep.*`` parameters."""

    @property
    def corner(self) -> str:
        """Its corner's name."""

    @property
    def wait_for(self) -> list[str]:
        """Its ``wait_for`` entries."""

    @property
    def log(self) -> RcutilsLogger:
        """Its logger."""

    @property
    def step_ns(self) -> int:
        """Nanoseconds between samples."""

    @property
    def streams(self) -> str:
        """``corner`` (its own topics) or ``vehicle`` (the simulation publishes every corner together)."""

    vehicle_publishers: list[Any]  # set by the simulation with streams: vehicle
    samples: CornerSamples  # its drive, sample by sample

    @property
    def with_effort(self) -> bool:
        """Whether its travel carries the applied damper force."""

    def sample_values(self, k: int) -> Any:
        """Sample ``k``'s values (``streams: vehicle``)."""

    def ready(self) -> bool:
        """Its ``wait_for`` is met."""

    def publish_sample(self, k: int) -> None:
        """Publish sample ``k``."""

    def create_publisher(self, msg_type: Any, topic: str, qos_profile: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_publisher`."""

    def create_subscription(self, msg_type: Any, topic: str, callback: Any, qos_profile: Any) -> Any:
        """As :meth:`rclpy.node.Node.create_subscription`."""

    def create_timer(self, timer_period_sec: float, callback: Any, callback_group: Any = None,
                     clock: Any = None) -> Any:
        """As :meth:`rclpy.node.Node.create_timer`."""

__all__ = ["Simulation"]

_LINGER = 0.3  # wall seconds between the last sample and the node's exit
# At most this many samples per corner per wake-up. A late wake-up catches up in bursts that stay
# well inside the sample topics' depth (1000, rz_ros.qos): a reader served in the same thread
# (rz graph --layout composed) takes nothing until the burst has been published, and a deeper
# burst would overwrite its own start in that reader's keep-last history.
_MAX_BURST = 200
_ASK_AGAIN = 0.5  # wall seconds without progress before the lockstep /clock is published again
_DEPTH = 1000  # the sample topics' history (rz_ros.qos.SAMPLE_QOS)
_PREFETCH = BLOCK // 2  # samples left in a corner's block from which its next one may be simulated ahead


class Simulation:
    """Drives the corners of one process; :meth:`corner` is the node factory for :func:`rz_ros.spin.run_node`.

    Args:
        factory: Builds a corner's simulator node (:class:`~sim_publisher.corner_sim.CornerSim`).
    """

    def __init__(self, factory: Callable[[str | None], Corner]) -> None:
        self._factory = factory
        self.corners: list[Corner] = []
        self.sent = 0
        self._host: Corner | None = None
        self._gate: LockstepGate | None = None
        self._clock_pub: Publisher | None = None
        self._clock = Clock()
        self._clock_ns: int | None = None  # the last /clock stamp published
        self._asked_at = 0.0
        self._matched_at: float | None = None
        self._start_wall: float | None = None
        self._done_at: float | None = None
        self._vehicle: VehicleStreams | None = None

    def corner(self, name: str | None) -> Any:
        """Build the simulator of corner ``name``; the first one hosts the wake-up, /clock and the lockstep gate."""
        node = self._factory(name)
        self.corners.append(node)
        if self._host is None:
            self._attach(node)
        return node

    def _attach(self, host: Corner) -> None:
        self._host = host
        values, lockstep = host.values, host.lockstep
        rate = host.scenario.rate_hz
        self.samples = round(float(values["duration"]) * rate) or None
        # In lockstep the clock runs on for lockstep.tail after the last sample, without data, paced like the drive.
        tail = round(lockstep.tail * rate) if lockstep.enabled and self.samples is not None else 0
        self.pace = Pace(rate, float(values["real_time_factor"]), None if self.samples is None else self.samples + tail,
                         _MAX_BURST)
        self._period = float(values["publish_period"])
        self._start_delay = float(values["start_delay"])
        self._created = time.monotonic()
        if lockstep.enabled:
            consumers = [str(c) for c in (values["lockstep.consumers"] or [])]
            if not consumers:
                raise ParameterError("lockstep.consumers", [], "the names of the nodes to wait for, when "
                                     "lockstep.enabled is true")
            window = window_samples(lockstep.window, rate, _DEPTH)
            self._gate = LockstepGate(consumers, window, lockstep.timeout, self._created)
            self._clock_every = max(1, window // 2)
            for consumer in consumers:
                host.create_subscription(Clock, f"{consumer.rstrip('/')}/progress",
                                         functools.partial(self._on_progress, consumer), PROGRESS_QOS)
        if lockstep.enabled or values["publish_clock"]:
            self._clock_pub = host.create_publisher(Clock, "/clock", PROGRESS_QOS if lockstep.enabled else CLOCK_QOS)
        # On the steady clock: the wake-up follows the wall even when the node follows /clock (rz_ros.timers).
        host.create_timer(self._period, self.tick, clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def _prefetch_one(self) -> None:
        """After a wake-up's samples: simulate one corner's next block if its current one is near its end.

        Every corner's blocks fall due at the same sample; simulated there, all at once, they held that
        wake-up's samples back by several milliseconds (4 corners, active: about 14 ms here). One corner
        per wake-up, ahead of time, spreads that work over as many wake-ups as there are corners.
        """
        if len(self.corners) < 2:
            return
        due = [n.samples for n in self.corners if not n.samples.prefetched and n.samples.remaining <= _PREFETCH]
        if due:
            min(due, key=lambda s: s.remaining).prefetch()

    # The consumers' progress (lockstep).

    def _on_progress(self, consumer: str, msg: Clock) -> None:
        if self._gate is None or self._host is None or self._matched_at is None:
            return
        index = sample_index(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec, self._host.start_ns,
                             self._host.step_ns)
        if self._gate.report(consumer, index, time.monotonic()) and self._start_wall is not None:
            self.tick()  # the slowest moved on: release the next samples now, not at the next wake-up

    def prepare(self) -> None:
        """With ``streams: vehicle``, the publishers of every corner's streams, once every corner's node is built.

        The first wake-up calls it; a composed process calls it before its other nodes subscribe, so that they
        find these publishers in process (:mod:`rz_ros.local_bus`).
        """
        if self._vehicle is None and self._host is not None and self._host.streams == "vehicle":
            self._vehicle = VehicleStreams(self._host, self.corners, self._host.with_effort)
            for node in self.corners:  # wait_for counts the readers matched to these writers
                node.vehicle_publishers = self._vehicle.publishers

    # The wake-up.

    def tick(self) -> None:
        """Publish what is due; start, end or stop the drive when it is time."""
        now = time.monotonic()
        self.prepare()  # at the first wake-up every corner's node exists
        if self._done_at is not None:
            # Linger a moment so the last /clock and the writers' last samples leave before the process does.
            if now - self._done_at >= _LINGER:
                for node in self.corners:
                    node.finished = True
            return
        if self._start_wall is None and not self._start(now):
            return
        count = self.pace.due(now - (self._start_wall or now), self.sent)
        gate = self._gate
        if gate is not None:
            count = min(count, gate.limit() - self.sent)
        for _ in range(max(0, count)):
            if self.samples is None or self.sent < self.samples:  # past the last sample: the tail, clock only
                if self._vehicle is not None:
                    self._vehicle.publish(self.sent)
                else:
                    for node in self.corners:
                        node.publish_sample(self.sent)
            self.sent += 1
            if gate is not None and self.sent % self._clock_every == 0:
                self._publish_clock(self.sent - 1)
        if count > 0 and (gate is None or self.sent % self._clock_every):
            self._publish_clock(self.sent - 1)  # once per wake-up (publish_clock), or the stretch's last (lockstep)
        self._prefetch_one()
        total = self.pace.total
        over = total is not None and self.sent >= total
        if gate is None:
            if over:
                self._finish(now, f"published {self.sent} samples; done")
            return
        if over and gate.caught_up(self.sent - 1):
            self._finish(now, f"published {self.samples} samples and {self.sent - (self.samples or 0)} of tail, "
                         "every consumer has caught up; done")
        elif gate.stalled(now):
            name, index = gate.waiting_on(self.sent - 1)
            done = "no sample" if index is None or index < 0 else f"sample {index}"
            self._stop(now, f"lockstep: {name} made no progress for {gate.waited(now):.1f} s (done with {done} of "
                       f"{self.sent} published): stopping the drive")
        elif gate.waited(now) > _ASK_AGAIN and now - self._asked_at > _ASK_AGAIN:
            self._ask_again(now)

    def _start(self, now: float) -> bool:
        """Whether the drive starts now (every corner's wait_for, the start delay and, in lockstep, the consumers)."""
        assert self._host is not None
        gate = self._gate
        if gate is not None and now - self._created > self._host.lockstep.start_timeout:
            name, _ = gate.waiting_on()
            self._stop(now, f"lockstep: {name} was not ready for the first sample within "
                       f"{self._host.lockstep.start_timeout:g} s: stopping")
            return False
        if not all(node.ready() for node in self.corners):
            return False
        if self._matched_at is None:
            self._matched_at = now
            self._set_start(time.time_ns())
        if gate is not None:
            self._publish_clock(-1)  # until each consumer answers: it is ready for the first sample
            if not gate.ready():
                return False
        if now - self._matched_at < (self._start_delay if any(n.wait_for for n in self.corners) else 0.0):
            return False
        if gate is None:  # in real time, the stamps are the wall clock's from the first sample on
            self._set_start(time.time_ns())
        self._start_wall = now
        lockstep = "in lockstep, " if gate is not None else ""
        for node in self.corners:
            node.log.info(f"publishing {node.corner} at {node.scenario.rate_hz:g} Hz, {lockstep}"
                          f"real-time factor {self.pace.real_time_factor:g}")
        return True

    def _set_start(self, start_ns: int) -> None:
        for node in self.corners:
            node.start_ns = start_ns

    def _publish_clock(self, index: int) -> None:
        if self._clock_pub is None or self._host is None:
            return
        self._clock_ns = self._host.start_ns + index * self._host.step_ns
        set_stamp(self._clock.clock, self._clock_ns)
        self._clock_pub.publish(self._clock)

    def _ask_again(self, now: float) -> None:
        """Publish the last /clock again: a consumer whose answer was lost (not yet matched) answers again."""
        self._asked_at = now
        if self._clock_pub is not None and self._clock_ns is not None:
            set_stamp(self._clock.clock, self._clock_ns)
            self._clock_pub.publish(self._clock)

    def _finish(self, now: float, message: str) -> None:
        assert self._host is not None
        wall = now - (self._start_wall or now)
        simulated = self.sent / self._host.scenario.rate_hz
        self._host.log.info(f"{message}: {simulated:g} s simulated in {wall:.2f} s of wall time")
        self._done_at = now

    def _stop(self, now: float, reason: str) -> None:
        assert self._host is not None
        self._host.log.error(reason)
        for node in self.corners:
            node.exit_code = 1
        self._done_at = now
