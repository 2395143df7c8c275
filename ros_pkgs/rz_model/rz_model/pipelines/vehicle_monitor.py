"""Every corner's margins and alarms from one WheelLoads per sample, and the vehicle's load balance in the same step.

:class:`VehicleMonitor` takes what :class:`~rz_model.pipelines.vehicle_observer.VehicleObserver` gives (R_z,
1-sigma and state bits per corner at one stamp) and steps the
:class:`~rz_model.pipelines.monitor_pipeline.MonitorPipeline` of each corner that holds a value, with that
corner's own sigma (a corner without one takes the fixed fallback, counted, as the per-corner
monitor does). With four corners (fl, fr, rl, rr) the :class:`~rz_model.monitoring.load_balance.LoadBalance`
check takes the same samples in the same call: no separate process or subscription.

Windows: every ``every`` vehicle samples that carry a value for some corner (``margins_rate_hz``),
every corner's worst case since the last window goes out at once, stamped with the sample that
closed it, as one ``rz_interfaces/msg/WheelMargins``; a corner with no value in the window is
marked not valid. With every corner valid at the same samples (they settle together) these are
each corner's own windows, stamp for stamp.

Peak friction: one window for all corners (``WheelFriction``); each corner's minimum goes to its
pipeline. Staleness is each corner's own: a corner without a value for ``alarm.stale_timeout`` is
STALE while the others go on.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from rz_model.config import build_for_corner, corner_values
from rz_model.levels import Level
from rz_model.monitoring.load_balance import CORNERS as BALANCE_CORNERS
from rz_model.monitoring.load_balance import GEOMETRY, LoadBalance, geometry_from_static
from rz_model.monitoring.load_balance import TASK as BALANCE_TASK
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.vehicle_observer import CornerState

__all__ = ["VehicleMonitor", "VehicleMonitorStep", "VehicleWindow"]

_NS = 1_000_000_000
_VALID, _HAS_SIGMA = int(CornerState.VALID), int(CornerState.HAS_SIGMA)


class VehicleWindow(NamedTuple):
    """Every corner's worst case over one window."""

    sec: int
    nanosec: int
    valid: np.ndarray  # [N] bool: the corner had a value in the window
    margins: np.ndarray  # (3, N): bearing, traction, steering [N]; 0 where not valid
    limits: np.ndarray  # (3, N): W_s, R_z^min, steering limit at the worst samples [N]; 0 where not valid


class VehicleMonitorStep(NamedTuple):
    """What one vehicle sample gives (:meth:`VehicleMonitor.step`): ``window``, every corner's publishing
    window it closed (margins and limits [N], stamped with this sample), or None; and ``status_due``, whether
    the diagnostics must be published now (some corner's level, or the load balance's, changed)."""

    window: VehicleWindow | None
    status_due: bool


class VehicleMonitor:
    """The monitors of a vehicle's corners, stepped together from one WheelLoads per sample.

    Args:
        corners: The corner names, in the order of the WheelLoads it takes.
        pipelines: Each corner's monitor (their own window closing is turned off here).
        every: Vehicle samples per margins window.
        balance: The load-balance check (four corners fl, fr, rl, rr), or None.
    """

    def __init__(self, corners: Sequence[str], pipelines: Sequence[MonitorPipeline], every: int,
                 balance: LoadBalance | None = None) -> None:
        if len(corners) != len(pipelines) or not corners:
            raise ValueError(f"{len(corners)} corners for {len(pipelines)} pipelines")
        self.corners = tuple(corners)
        self.pipelines = tuple(pipelines)
        for p in self.pipelines:
            p.closes_windows = False
        self.every = max(1, every)
        self.balance = balance
        self._count = 0
        self._balance_index = [BALANCE_CORNERS.index(c) if c in BALANCE_CORNERS else -1 for c in self.corners]

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], corners: Sequence[str], now: float = 0.0) -> VehicleMonitor:
        """Build from a vehicle monitor's dotted parameters: shared, with ``<corner>.corner.*`` and
        ``<corner>.suspension.*`` overrides; the load balance when the corners are exactly fl, fr, rl, rr,
        its expected shares each corner's own R_z,s unless ``balance.vehicle_mass`` or a fraction is given."""
        pipelines = [build_for_corner(values, c, lambda v: MonitorPipeline.from_parameters(v, now)) for c in corners]
        every = pipelines[0].every
        balance = None
        if sorted(corners) == sorted(BALANCE_CORNERS):
            given = {k: values[k] for k in GEOMETRY if values.get(k)}
            if not given:  # corners of their own masses: each expected share is its own R_z,s
                static = {c: p.monitor.table.static_reaction for c, p in zip(corners, pipelines, strict=True)}
                gravity = float(corner_values(values, BALANCE_CORNERS[0]).get("corner.gravity", 9.81))
                given = geometry_from_static([static[c] for c in BALANCE_CORNERS], gravity)
            balance = LoadBalance.from_parameters({**values, **given}, now)
        return cls(corners, pipelines, every, balance)

    def continue_from(self, previous: VehicleMonitor) -> None:
        """After a reconfiguration: each corner's mu_px, open window and silence; the balance's window."""
        before = dict(zip(previous.corners, previous.pipelines, strict=True))
        for corner, pipeline in zip(self.corners, self.pipelines, strict=True):
            if corner in before:
                pipeline.continue_from(before[corner])
        if self.balance is not None and previous.balance is not None:
            self.balance.continue_from(previous.balance)
        self._count = previous._count

    def friction(self, sec: int, nanosec: int, minimum: np.ndarray) -> None:
        """A peak-friction window for every corner: each corner's minimum mu_px [-]."""
        for pipeline, mu in zip(self.pipelines, minimum.tolist(), strict=True):
            pipeline.friction(sec, nanosec, mu)

    def step(self, sec: int, nanosec: int, r_z: np.ndarray, sigma: np.ndarray, state: np.ndarray,
             now: float) -> VehicleMonitorStep:
        """One vehicle sample; returns the window to publish now, or None, and whether to publish the diagnostics."""
        changed = False
        stamp = sec * _NS + nanosec
        values, sigmas, states = r_z.tolist(), sigma.tolist(), state.tolist()
        counted = False
        for c, pipeline in enumerate(self.pipelines):
            bits = states[c]
            if not bits & _VALID:
                continue
            counted = True
            changed |= pipeline.step(sec, nanosec, values[c], now, sigmas[c] if bits & _HAS_SIGMA else None).status_due
            if self.balance is not None and self._balance_index[c] >= 0:
                changed |= self.balance.step(self._balance_index[c], stamp, values[c], now)
        if not counted:  # no corner has a value (every estimate settling): no window counts this sample
            return VehicleMonitorStep(None, changed)
        self._count += 1
        if self._count < self.every:
            return VehicleMonitorStep(None, changed)
        self._count = 0
        return VehicleMonitorStep(self.take_window(sec, nanosec), changed)

    def take_window(self, sec: int, nanosec: int) -> VehicleWindow:
        """Close every corner's window now."""
        n = len(self.pipelines)
        valid = np.zeros(n, dtype=bool)
        margins, limits = np.zeros((3, n)), np.zeros((3, n))
        for c, pipeline in enumerate(self.pipelines):
            window = pipeline.take_window(sec, nanosec)
            if window is not None:
                valid[c] = True
                margins[:, c], limits[:, c] = window.margins, window.limits
        return VehicleWindow(sec, nanosec, valid, margins, limits)

    def check_stale(self, now: float) -> bool:
        """Whether any corner (or the balance) fell silent just now."""
        stale = [p.check_stale(now) for p in self.pipelines]
        if self.balance is not None and self.balance.check_stale(now):
            return True
        return any(stale)

    def release_latches(self) -> int:
        """Release every corner's latched ERRORs; return how many were latched."""
        return sum(p.release_latches() for p in self.pipelines)

    def report(self, now: float) -> dict[tuple[str, str], tuple[Level, str, Mapping[str, float | int]]]:
        """``{(task, hardware_id): status}``: each corner's boundaries, and the vehicle's load balance."""
        out: dict[tuple[str, str], tuple[Level, str, Mapping[str, float | int]]] = {}
        for corner, pipeline in zip(self.corners, self.pipelines, strict=True):
            for task, status in pipeline.report(now).items():
                out[(task, corner)] = status
        if self.balance is not None:
            out[(BALANCE_TASK, "vehicle")] = self.balance.report(now)
        return out
