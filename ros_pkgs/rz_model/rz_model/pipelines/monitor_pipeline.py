"""The monitor's whole per-sample path, in one object.

The live node, ``rz analyze``, the sweeps and the benchmarks call it.

For each R_z sample :class:`MonitorPipeline` evaluates the margins to W_s, R_z^min and the
steering limit with the latest mu_px (:class:`~rz_model.monitoring.monitor.MarginMonitor`), folds the
sample into the publishing window (:class:`~rz_model.monitoring.monitor.WorstCase`) and returns the
window's worst case once it is full, with the stamp of the sample that closed it; and it
says when ``/diagnostics`` must go out at once: on the first sample after silence, and on
any change of level.  With no R_z for ``alarm.stale_timeout`` (judged on the caller's
clock, passed in as ``now``) every status is STALE and the alarms restart from OK (a
latched ERROR stays latched).

The uncertainty sigma of R_z behind the alarms' confidence band is ``alarm.reaction_sigma``
if set; otherwise each sample's own 1-sigma, as the observer publishes it on
``normal_reaction_sigma`` with the same stamp (:meth:`MonitorPipeline.sigma_sample` holds the
latest few by stamp and :meth:`MonitorPipeline.step` joins them); for a sample whose
sigma has not arrived, the fixed fallback :func:`reaction_sigma` (the kalman filter's
steady-state sigma for the same corner, mode, rate and ``estimator.*`` tuning, with the
model-error allowance added in quadrature), counted in the report (``sigma_fallbacks``).

mu_px comes from the ``peak_friction`` topic once a window has arrived, each window holding from
its stamp on: it is held until the first R_z sample stamped at or after it (so which mu_px an R_z
sample meets depends on the stamps only, not on which message arrived first); until then from the
``peak_friction_default`` parameter, else ``terrain.friction_mean``, else the soil's
Mohr-Coulomb value at R_z,s. :attr:`MonitorPipeline.friction_source` says which (one of
:data:`FRICTION_SOURCES`), and the traction status's message carries it, so a vehicle without a
friction estimator shows on ``/diagnostics`` what its traction limit rests on.

The limits that scale with R_z,s (the steering limit, the contact load under both lower limits,
the grade and inertia terms of R_mSigma) follow the static load as the R_z estimates show it:
their forgotten mean (:class:`~rz_model.estimation.static_load.StaticLoadEstimator` over R_z - R_z,s, the
observer's ``estimator.static_load_*`` and ``payload_sigma``), which by the vertical momentum
balance is the wheel's true static load, payload included; before enough samples, the nominal.
The static-load value in use is in every boundary's status.  It is computed from the R_z samples
the monitor takes, in order, so a lockstep run, a real-time run and ``rz analyze`` agree.

:meth:`MonitorPipeline.run` evaluates a whole recorded series, where a stamp step above
``stale_timeout`` is the silence that restarts the alarms: the same levels as feeding the
samples one at a time with ``now`` = the stamp.
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict, deque
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from rz_model.config import build_group, scenario_from_parameters
from rz_model.errors import ParameterError
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.estimation.static_load import StaticLoadEstimator
from rz_model.levels import Level, is_stale, silence
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams, describe
from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.monitoring.monitor import MarginMonitor, MonitorSample, WorstCase
from rz_model.parameters.params import Range
from rz_model.physics.scenario import Scenario, static_peak_friction

__all__ = ["FRICTION_SOURCES", "PEAK_FRICTION_RANGE", "TASKS", "MonitorPipeline", "MonitorStep", "Window",
           "reaction_sigma"]

#: The diagnostics task of each boundary.
TASKS = {"bearing": "bearing capacity", "traction": "traction", "steering": "steering"}
#: Where mu_px comes from: the topic, a parameter (``peak_friction_default`` or ``terrain.friction_mean``),
#: or the soil's Mohr-Coulomb value at R_z,s.
FRICTION_SOURCES = ("topic", "parameter", "soil")
#: The allowed ``peak_friction_default`` (0 = the soil's value).
PEAK_FRICTION_RANGE = Range(0.0, 3.0)
_SOURCE_TEXT = {"topic": "mu_px from the peak_friction topic", "parameter": "mu_px from a parameter, no "
                "peak_friction topic yet", "soil": "mu_px from the soil (Mohr-Coulomb at R_z,s), no peak_friction "
                "topic yet"}
_NS = 1_000_000_000
_SIGMA_HOLD = 64  # per-sample sigmas held for the join by stamp (a sigma is published just before its R_z)
_FRICTION_HOLD = 64  # peak-friction windows held until the R_z sample they precede (the oldest is applied beyond)


class Window(NamedTuple):
    """The worst case of one publishing window, stamped with the sample that closed it."""

    sec: int
    nanosec: int
    margins: list[float]  # bearing, traction, steering [N]
    limits: list[float]  # W_s, R_z^min, steering limit at the worst samples [N]


class MonitorStep(NamedTuple):
    """What one R_z sample gives (:meth:`MonitorPipeline.step`): ``window``, the publishing window it closed
    (margins and limits [N], stamped with this sample), or None; and ``status_due``, whether the diagnostics
    must be published now (the first sample after silence, or a change of level)."""

    window: Window | None
    status_due: bool


def reaction_sigma(scenario: Scenario, alarm: AlarmParams, estimator: EstimatorParams | None = None) -> float:
    """The 1-sigma uncertainty of the estimated R_z [N] the alarms allow for.

    ``alarm.reaction_sigma`` if set; otherwise the steady-state sigma of F in the observer's
    kalman filter (:attr:`~rz_model.estimation.observer.NormalReactionObserver.force_sigma`, from
    ``estimator``, by default the default tuning) and ``alarm.model_error_fraction`` x R_z,s
    in quadrature.  With a non-kalman estimator only the allowance remains.
    """
    if alarm.reaction_sigma > 0.0:
        return alarm.reaction_sigma
    observer = NormalReactionObserver(scenario.corner, scenario.suspension.mode, estimator or EstimatorParams(),
                                      scenario.rate_hz)
    model = alarm.model_error_fraction * observer.static_reaction
    return math.hypot(observer.force_sigma or 0.0, model)


class MonitorPipeline:
    """One corner's monitor: margins, alarm levels, publishing windows and staleness.

    Args:
        scenario: Corner, tire, soil, traction and rate.
        alarm: Alarm thresholds (``stale_timeout`` included).
        margins_rate_hz: Rate of the margins and limits windows [Hz], in (0, rate_hz].
        peak_friction_default: mu_px until a measured one arrives; 0 = the soil's Mohr-Coulomb value.
        now: The caller's clock at start [s]: silence is counted from here until the first sample.
        estimator: The observer's estimator tuning, for :func:`reaction_sigma` (default: the default tuning).
    """

    def __init__(self, scenario: Scenario, alarm: AlarmParams, margins_rate_hz: float = 50.0,
                 peak_friction_default: float = 0.0, now: float = 0.0,
                 estimator: EstimatorParams | None = None) -> None:
        table = BoundaryTable(scenario.corner, scenario.tire, scenario.soil, scenario.traction)
        self.sigma = reaction_sigma(scenario, alarm, estimator)
        tuning = estimator or EstimatorParams()
        #: The static load found from the R_z estimates (their forgotten mean), which the boundaries that
        #: scale with R_z,s follow; None with ``estimator.static_load_window`` 0 (the nominal R_z,s).
        self.static_load = (StaticLoadEstimator(scenario.corner, scenario.rate_hz, tuning.static_load_window,
                                                tuning.static_load_settle, tuning.payload_sigma,
                                                tuning.model_error_floor * table.static_reaction,
                                                tuning.static_load_converged)
                            if tuning.static_load_window > 0.0 else None)
        self.monitor = MarginMonitor(table, alarm, scenario.rate_hz, self.sigma)
        if not 0.0 < margins_rate_hz <= scenario.rate_hz:
            raise ParameterError("margins_rate_hz", margins_rate_hz, f"in (0, rate_hz = {scenario.rate_hz:g}]")
        self.every = max(1, round(scenario.rate_hz / margins_rate_hz))
        self.peak_friction = float(peak_friction_default) or static_peak_friction(scenario)
        self.friction_seen = False
        self._frictions: deque[tuple[int, float]] = deque()  # (stamp [ns], mu_px) not yet reached by an R_z sample
        self._default_source = "parameter" if peak_friction_default or scenario.terrain.friction_mean else "soil"
        self.last: MonitorSample | None = None
        self.stale = True  # no input yet
        self._window = WorstCase()
        self._last_input = now
        self.fixed_sigma = alarm.reaction_sigma > 0.0  # a set alarm.reaction_sigma overrides the per-sample one
        self._sigmas: OrderedDict[tuple[int, int], float] = OrderedDict()
        self.sigma_fallbacks = 0  # samples that took the fixed sigma because none arrived with their stamp
        self.last_sigma: float | None = None  # the per-sample sigma of the last sample, None if it fell back
        #: Whether :meth:`step` closes the window after ``every`` samples; a vehicle monitor, which
        #: closes every corner's at once on its own count, sets it False and calls :meth:`take_window`.
        self.closes_windows = True

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], now: float = 0.0) -> MonitorPipeline:
        """Build from the node's dotted parameters (the scenario groups, ``alarm.*``, ``margins_rate_hz``,
        ``peak_friction_default``, and ``estimator.*`` where given)."""
        return cls(scenario_from_parameters(values), build_group(AlarmParams, "alarm", values),
                   float(values.get("margins_rate_hz", 50.0)), float(values.get("peak_friction_default", 0.0)), now,
                   build_group(EstimatorParams, "estimator", values))

    def continue_from(self, previous: MonitorPipeline) -> None:
        """Take over after a reconfiguration: a measured mu_px, the open window, the last sample and the silence.

        The alarm levels start from OK under the new boundaries.
        """
        if previous.friction_seen:
            self.peak_friction, self.friction_seen = previous.peak_friction, True
        self._frictions = previous._frictions
        self.last, self.stale = previous.last, previous.stale
        self._window, self._last_input = previous._window, previous._last_input

    @property
    def friction_source(self) -> str:
        """Where the mu_px in use comes from: ``topic``, ``parameter`` or ``soil`` (:data:`FRICTION_SOURCES`)."""
        return "topic" if self.friction_seen else self._default_source

    def friction(self, sec: int, nanosec: int, mu_min: float) -> None:
        """A peak-friction window stamped (sec, nanosec) arrived: its minimum, the conservative choice, holds from
        the first R_z sample stamped at or after it. A non-finite or non-positive one is ignored."""
        if not (math.isfinite(mu_min) and mu_min > 0.0):
            return
        self._frictions.append((sec * _NS + nanosec, mu_min))
        if len(self._frictions) > _FRICTION_HOLD:
            self._use_friction(self._frictions[0][0])

    def _use_friction(self, stamp_ns: int) -> None:
        """Apply the held peak-friction windows stamped at or before ``stamp_ns``."""
        while self._frictions and self._frictions[0][0] <= stamp_ns:
            _, mu = self._frictions.popleft()
            self.peak_friction, self.friction_seen = mu, True

    def sigma_sample(self, sec: int, nanosec: int, sigma: float) -> None:
        """Take the 1-sigma [N] of the R_z stamped (sec, nanosec), for :meth:`step` to join by stamp.

        A non-finite or negative sigma is ignored; only the latest few are held.
        """
        if not (math.isfinite(sigma) and sigma >= 0.0):
            return
        self._sigmas[(sec, nanosec)] = sigma
        while len(self._sigmas) > _SIGMA_HOLD:
            self._sigmas.popitem(last=False)

    def _joined_sigma(self, sec: int, nanosec: int, sigma: float | None) -> float | None:
        if sigma is None:
            sigma = self._sigmas.pop((sec, nanosec), None)
        if self.fixed_sigma:
            return None
        if sigma is None or not (math.isfinite(sigma) and sigma >= 0.0):
            self.sigma_fallbacks += 1
            self.last_sigma = None
            return None
        self.last_sigma = sigma
        return sigma

    def step(self, sec: int, nanosec: int, r_z: float, now: float, sigma: float | None = None) -> MonitorStep:
        """Take one R_z sample [N] at ``now``, with its 1-sigma [N] (None: the one held for its stamp, if any).

        Returns:
            The window to publish now, or None, and whether to publish the diagnostics now.
            A non-finite R_z is ignored.
        """
        if not math.isfinite(r_z):
            return MonitorStep(None, False)
        self._last_input = now
        if self._frictions:
            self._use_friction(sec * _NS + nanosec)
        before = self.last.levels if self.last is not None else None
        if self.static_load is not None:
            self.static_load.step_force(r_z - self.static_load.nominal)
            self.monitor.table.set_static_load(self.static_load.static_reaction)
        sample = self.monitor.step(r_z, self.peak_friction, self._joined_sigma(sec, nanosec, sigma))
        self.last = sample
        self._window.add(sample)
        window = None
        if self.closes_windows and self._window.count >= self.every:
            window = self.take_window(sec, nanosec)
        changed = self.stale or sample.levels != before
        self.stale = False
        return MonitorStep(window, changed)

    def take_window(self, sec: int, nanosec: int) -> Window | None:
        """Close the window now, stamped (sec, nanosec); None if no sample fell in it."""
        if self._window.count == 0:
            return None
        margins, limits = self._window.take()
        return Window(sec, nanosec, margins, limits)

    def check_stale(self, now: float) -> bool:
        """Whether the input fell silent just now (more than ``stale_timeout``): then publish the diagnostics."""
        if self.stale or not is_stale(self._last_input, now, self.monitor.alarm_params.stale_timeout):
            return False
        self.stale = True
        self.monitor.restart()  # levels restart from OK when input returns
        return True

    def release_latches(self) -> int:
        """The reset of latched ERRORs (``alarm.latch``): each may clear as usual from the next sample on.

        Returns:
            How many boundaries were latched.
        """
        return sum(alarm.release() for alarm in self.monitor.alarms.values())

    def report(self, now: float) -> dict[str, tuple[Level, str, dict[str, float]]]:
        """The status of each boundary's task at ``now``."""
        out: dict[str, tuple[Level, str, dict[str, float]]] = {}
        s = self.last
        source = _SOURCE_TEXT[self.friction_source]
        for i, boundary in enumerate(BOUNDARIES):
            suffix = f"; {source}" if boundary == "traction" else ""
            if self.stale or s is None:
                quiet = silence(None if s is None else self._last_input, now)
                out[TASKS[boundary]] = (Level.STALE, f"no normal_reaction input {quiet}" + suffix, {})
                continue
            alarm = self.monitor.alarms[boundary]
            lead = alarm.lead_time if alarm.predicting and s.levels[i] is Level.WARN else None
            out[TASKS[boundary]] = (s.levels[i], describe(boundary, s.levels[i], lead) + suffix, {
                "sigma [N]": self.sigma if self.last_sigma is None else self.last_sigma,
                "sigma_fallbacks [-]": float(self.sigma_fallbacks),
                "R_z [N]": s.normal_reaction, "W_s [N]": s.bearing_capacity, "R_z_min [N]": s.minimum_reaction,
                "steering_limit [N]": s.steering_limit, "mu_px [-]": s.peak_friction,
                "static load [N]": self.monitor.table.static_load,
                "bearing_margin [N]": s.margins[0], "traction_margin [N]": s.margins[1],
                "steering_margin [N]": s.margins[2]})
        return out

    def run(self, stamps_ns: np.ndarray, r_z: np.ndarray, friction_stamps_ns: np.ndarray | None = None,
            friction: np.ndarray | None = None, sigma: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Evaluate a recorded series; the levels equal :meth:`step` fed one sample at a time.

        Args:
            stamps_ns: Stamps of the R_z samples [ns], increasing.
            r_z: R_z [N]; non-finite samples are ignored, as live.
            friction_stamps_ns: Stamps of the peak-friction windows [ns].
            friction: Their minimum mu_px; each holds from its stamp on.
            sigma: Each R_z sample's 1-sigma [N]; a non-finite one (or none given) takes the fixed
                sigma, as live.

        Returns:
            ``stamps_ns``, ``normal_reaction`` and ``peak_friction`` of the samples evaluated, with
            :meth:`~rz_model.monitoring.monitor.MarginMonitor.run`'s boundaries, margins and levels.
        """
        stamps = np.asarray(stamps_ns, dtype=np.int64)
        r = np.asarray(r_z, dtype=float)
        keep = np.isfinite(r)
        stamps, r = stamps[keep], r[keep]
        band: np.ndarray | None = None
        if not self.fixed_sigma:
            s = np.full(keep.size, np.nan) if sigma is None else np.asarray(sigma, dtype=float)
            s = s[keep]
            given = np.isfinite(s) & (s >= 0.0)
            self.sigma_fallbacks += int(np.count_nonzero(~given))
            band = np.where(given, s, self.sigma)
            if band.size:
                self.last_sigma = float(s[-1]) if given[-1] else None
        mu = np.full(r.size, self.peak_friction)
        if friction is not None and friction_stamps_ns is not None:
            f_stamps = np.asarray(friction_stamps_ns, dtype=np.int64)
            f = np.asarray(friction, dtype=float)
            usable = np.isfinite(f) & (f > 0.0)
            f_stamps, f = f_stamps[usable], f[usable]
            if f.size:  # none usable: the default holds throughout, as live
                at = np.searchsorted(f_stamps, stamps, side="right") - 1
                mu = np.where(at >= 0, f[np.maximum(at, 0)], mu)
                self.peak_friction, self.friction_seen = float(f[-1]), True
        loaded: np.ndarray | None = None
        if self.static_load is not None:  # it persists through silences: the payload does not change with them
            loaded = self.static_load.nominal + np.asarray(self.static_load.run_force(r - self.static_load.nominal)[0])
            if loaded.size:
                self.monitor.table.set_static_load(float(loaded[-1]))
        timeout_ns = self.monitor.alarm_params.stale_timeout * _NS
        edges = [0, *(np.flatnonzero(np.diff(stamps) > timeout_ns) + 1).tolist(), r.size]
        parts = []
        for a, b in itertools.pairwise(edges):
            if a > 0:  # silence: the alarms restart from OK
                self.monitor.restart()
            parts.append(self.monitor.run(r[a:b], mu[a:b], None if band is None else band[a:b],
                                          None if loaded is None else loaded[a:b]))
        out = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
        return {"stamps_ns": stamps, "normal_reaction": r, "peak_friction": mu, **out}
