"""Managed (lifecycle) nodes: what configure builds, what activate starts, and autostart.

The contract, the same for every managed rz node (``observer``, ``monitor``):

* **unconfigured**: parameters are declared (a change is validated and kept), nothing is built,
  nothing is subscribed or published.
* **configure** reads every parameter and builds the node's pipeline and publishers; a refused
  value fails the transition (the node stays unconfigured, the reason is logged).
  **cleanup** drops them, so cleanup + configure is a fresh start from the current parameters.
* **inactive**: built, but no subscription, no timer and silent data topics.
* **activate** subscribes, starts the timers and enables the publishers; **deactivate** undoes it
  and says so on ``/diagnostics`` once (every task STALE, "inactive"), then the node is silent.
* While configured (inactive or active), a parameter change is validated by rebuilding the
  pipeline and applied at once, as it always was for the running nodes.
* ``autostart`` (default true, read-only): :func:`rz_ros.spin.run_node` configures and activates
  the node before spinning, so ``rz graph``, ``ros2 launch`` and ``python -m`` get a running node
  as before. ``autostart:=false`` leaves it unconfigured for a lifecycle manager (Nav2's
  ``lifecycle_manager`` with its own ``autostart``) to drive through ``~/change_state``.
* **shutdown** (from any primary state) finalizes the node; its process ends once every node
  it hosts is finalized.
* **lockstep** (``lockstep.enabled``, read-only): activate also starts following the node's
  upstream progress (``lockstep.upstream``, :class:`rz_ros.lockstep.Follower`); the node judges
  time on that simulated clock (:meth:`ManagedNode.now`) and :meth:`ManagedNode.on_clock` runs
  whenever it moves on.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Generic, Protocol, Self, TypeVar

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.timer import Timer

from rz_model.errors import ModelError
from rz_ros import local_bus
from rz_ros.diagnostics import DiagnosticsPublisher, Reports
from rz_ros.local_bus import LocalPublisher, LocalSubscription
from rz_ros.lockstep import Follower, LockstepParams, declare_lockstep, inputs_matched, upstream_of
from rz_ros.parameters import declare_value, read_parameters, watch_parameters
from rz_ros.topics import corner_from_namespace

if TYPE_CHECKING:
    from rclpy.lifecycle import LifecyclePublisher
    from rclpy.qos import QoSProfile
    from rclpy.subscription import Subscription

__all__ = ["ManagedNode", "Pipeline"]


class Pipeline(Protocol):
    """What a managed node keeps: a per-sample object that can take over its predecessor's history."""

    def continue_from(self, previous: Self) -> None:
        """Carry the previous configuration's history over (called on a runtime parameter change)."""


P = TypeVar("P", bound=Pipeline)


class ManagedNode(LifecycleNode, Generic[P]):
    """A lifecycle node holding one pipeline, built in configure from the node's parameters.

    Subclasses declare their parameters in ``__init__`` and end it with :meth:`watch`; they give
    :meth:`build` (values -> pipeline), :meth:`report` (the /diagnostics tasks),
    :meth:`on_configured` (publishers, with :meth:`create_data_publisher`) and :meth:`on_activated`
    (subscriptions and timers, with :meth:`while_active`).

    Args:
        name: The node name.
        corner: The corner (namespace), or None.
        upstream: The progress topics the node follows in lockstep, by default (``lockstep.upstream``).

    Attributes:
        corner: The corner, from the namespace; the ``hardware_id`` of every status.
        diagnostics: The node's /diagnostics publisher, periodic while active.
        lockstep: The ``lockstep.*`` parameters.
    """

    def __init__(self, name: str, corner: str | None, upstream: Sequence[str] = ("/clock",)) -> None:
        super().__init__(name, namespace=f"/{corner}" if corner else None)
        self.autostart = bool(declare_value(self, "autostart", True, "configure and activate at start-up; false waits "
                                            "unconfigured for a lifecycle manager"))
        self.lockstep: LockstepParams = declare_lockstep(self, upstream)
        self._follower: Follower | None = None
        self._inputs: list[Subscription | LocalSubscription] = []
        self._required: list[Subscription | LocalSubscription] = []
        self._pipeline: P | None = None
        self.corner = corner_from_namespace(self.get_namespace())
        self.diagnostics = DiagnosticsPublisher(self, self.corner, self.report, periodic=False)
        self._configured: list[LifecyclePublisher | LocalPublisher] = []  # the data publishers
        self._active: list[Subscription | LocalSubscription | Timer] = []
        self.configure_error: str | None = None
        self._starting = False
        self._finalized = False

    # What a subclass provides.

    def build(self, values: Mapping[str, Any]) -> P:
        """The pipeline for these parameter values; raises ModelError for a value it refuses."""
        raise NotImplementedError

    def report(self) -> Reports:
        """``{task: (level, message, values)}`` for /diagnostics (called only while configured)."""
        raise NotImplementedError

    def on_configured(self) -> None:
        """Create the publishers (with :meth:`create_data_publisher`)."""

    def on_activated(self) -> None:
        """Create the subscriptions and timers (registered with :meth:`while_active`)."""

    def on_clock(self, now: float) -> None:
        """In lockstep, the simulated clock moved on to ``now`` [s]: judge staleness (publish what changed)."""

    def now(self) -> float:
        """The clock every judgement of time uses [s]: the simulated one followed in lockstep, else the steady one."""
        return time.monotonic() if self._follower is None else self._follower.now()

    # Helpers for subclasses.

    @property
    def pipeline(self) -> P:
        """The configured pipeline (only the callbacks of an active node use it)."""
        if self._pipeline is None:
            raise RuntimeError(f"{self.get_fully_qualified_name()} is not configured")
        return self._pipeline

    @property
    def configured(self) -> bool:
        """True while inactive or active (a pipeline is built)."""
        return self._pipeline is not None

    @property
    def finished(self) -> bool:
        """Shut down (finalized): :func:`rz_ros.spin.run_node` ends once every node of the process is."""
        return bool(self._finalized)

    def watch(self) -> None:
        """Validate runtime parameter changes in every state; apply them while configured."""
        watch_parameters(self, self.build, self._apply)

    def create_data_publisher(self, msg_type: type, topic: str, qos: QoSProfile) -> LifecyclePublisher | LocalPublisher:
        """A lifecycle publisher (silent unless active), destroyed on cleanup and shutdown; in a composed process
        it also serves that process's subscriptions directly (:mod:`rz_ros.local_bus`)."""
        publisher: LifecyclePublisher | LocalPublisher = local_bus.wrap(
            self.create_lifecycle_publisher(msg_type, topic, qos))  # type: ignore[no-untyped-call]
        self._configured.append(publisher)
        return publisher

    def create_subscription(self, msg_type: Any, topic: str, callback: Any, qos_profile: Any,
                            **kwargs: Any) -> Any:
        """As rclpy's; in a composed process a raw subscription to that process's own data topic is served in
        process (:func:`rz_ros.local_bus.subscription`), with no DDS reader."""
        if kwargs.get("raw"):
            local = local_bus.subscription(self, topic, callback)
            if local is not None:
                return local
        return super().create_subscription(msg_type, topic, callback, qos_profile, **kwargs)

    def while_active(self, entity: Subscription | LocalSubscription | Timer, required: bool = False) -> None:
        """Destroy ``entity`` (a subscription or a timer) on deactivate and shutdown.

        A subscription is a data input: in lockstep the node is ready for the first sample once
        each is matched to the publishers the graph shows (a ``required`` one to one at least).
        """
        self._active.append(entity)
        if not isinstance(entity, Timer):
            self._inputs.append(entity)
            if required:
                self._required.append(entity)

    def start(self) -> bool:
        """Configure and activate if ``autostart``; False (reason in ``configure_error``) if configure failed."""
        if not self.autostart:
            return True
        self._starting = True  # run_node prints the reason; no second line in the log
        try:
            result = self.trigger_configure()  # type: ignore[no-untyped-call]
            configured = bool(result == TransitionCallbackReturn.SUCCESS)
        finally:
            self._starting = False
        if not configured:
            return False
        return bool(self.trigger_activate() == TransitionCallbackReturn.SUCCESS)  # type: ignore[no-untyped-call]

    # The transitions.

    def _apply(self, pipeline: P) -> None:
        if self._pipeline is not None:  # unconfigured: the next configure reads the values
            pipeline.continue_from(self._pipeline)
            self._pipeline = pipeline

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self._pipeline = self.build(read_parameters(self))
        except ModelError as err:
            self.configure_error = str(err)
            if not self._starting:
                self.get_logger().error(f"configure refused: {err}")  # type: ignore[no-untyped-call]
            return TransitionCallbackReturn.FAILURE
        self.configure_error = None
        self.on_configured()
        return super().on_configure(state)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        result = super().on_activate(state)  # enables the lifecycle publishers
        self.on_activated()
        self.while_active(self.diagnostics.start())
        if self.lockstep.enabled:
            self._follower = Follower(self, upstream_of(self),
                                      lambda: inputs_matched(self, self._inputs, self._required), self.on_clock)
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._unbuild()
        return super().on_cleanup(state)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._stop()
        self._unbuild()
        self._finalized = True
        return super().on_shutdown(state)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """An exception in a transition: drop everything and go back to unconfigured."""
        self._stop()
        self._unbuild()
        return TransitionCallbackReturn.SUCCESS

    def _stop(self) -> None:
        """Unsubscribe and stop the timers; tell /diagnostics once that the node is inactive."""
        if self._follower is not None:
            self._follower.destroy()
            self._follower = None
        if not self._active:
            return
        for entity in self._active:
            if isinstance(entity, Timer):
                self.destroy_timer(entity)
            elif isinstance(entity, LocalSubscription):
                entity.destroy()
            else:
                self.destroy_subscription(entity)
        self._active.clear()
        self._inputs.clear()
        self._required.clear()
        if self._pipeline is not None:
            self.diagnostics.publish_inactive()

    def _unbuild(self) -> None:
        for publisher in self._configured:
            if isinstance(publisher, LocalPublisher):
                publisher.release()
                publisher = publisher.inner
            self.destroy_lifecycle_publisher(publisher)
        self._configured.clear()
        self._pipeline = None
