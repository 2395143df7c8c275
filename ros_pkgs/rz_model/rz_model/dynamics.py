"""Forward dynamics of the two-mass corner (eqs 3-5 and 17-18), exactly discretised.

Coordinates are the paper's (z positive downward, see :mod:`rz_model.conventions`).
The state is ``x = [z_s, z_u, z_s', z_u']``.  The ground displacement under the
tire is taken as piecewise linear between samples (first-order hold), so over
each sample interval ``z_g' = (z_g[k+1] - z_g[k]) / dt`` is constant and the
linear modes are integrated without discretisation error:

* ``passive``: damper force ``F_sd = -C_s L'`` folded into the system matrix.
* ``active`` without force limit: the ideal actuator ``F_sd = K_s L`` of eq 20,
  also folded in, so the sprung mass is held exactly still.

Both run as vectorised linear recurrences (:mod:`rz_model.recurrence`), for one
scenario or a batch sharing the same parameters.  The nonlinear modes (``semi_active`` with the clamp of eq 16, and
``active`` with a force limit) are a digital controller: the force is computed
from the state at each sample and held over the interval (zero-order hold),
and the rest of the system is still integrated exactly.

**Tire-ground contact** (``corner.contact``).  The tire and the ground act as K_tg and C_tg in
parallel (a Kelvin-Voigt element; each of K_tg, C_tg is itself a series pair, eqs 1-2) on the
tire deflection ``delta = delta_s + z_u - z_g``, with the static deflection
``delta_s = R_z,s / K_tg``: ``R_z = K_tg delta + C_tg delta'``, which is eq 5.

* ``linear``: eq 5 as the paper writes it, bilateral: the ground may pull (R_z < 0).
* ``unilateral`` (the default): the ground can only push.  **Contact is lost when the force
  would become negative**, R_z = 0 (not when delta reaches 0: the damper's share
  C_tg delta' goes negative first while the tire rebounds fast).  In flight R_z = 0, the
  masses move under the suspension and gravity alone (the unsprung mass gains the
  acceleration R_z,s / m_u that the static ground force was cancelling) and the massless
  tread relaxes on its own, ``K_tg delta_t + C_tg delta_t' = 0``, from the deflection it had at
  lift-off.  The wheel lands when the ground meets the relaxing tread again,
  ``delta = delta_t``; from then on eq 5 holds again, and R_z resumes with the value
  ``K_tg delta + C_tg delta'`` (>= 0 as the ground closes in), so the state is continuous and
  R_z is never negative.  ``Trajectory.in_contact`` says which samples were in contact.

Contact, flight, the direction of an asymmetric damper and a bump stop's engagement
(:class:`~rz_model.plant.PlantParams`) make the plant piecewise linear.  Each piece is
integrated exactly (one augmented matrix exponential, with the ground linear and the force
held over the interval), and a switch is located inside its sample interval by root finding
on the switching function along the exact solution (to 1e-12 s), after which the interval
is finished in the new piece.  A switch whose function crosses and recrosses its threshold
within one interval (shorter than a sample) is not seen; at 1 kHz this is far below the
corner's time scales (wheel hop ~6 Hz, tread relaxation C_tg / K_tg = 10 ms).

Speed: the whole run first goes through the vectorised recurrence in contact; runs without a
switch are done.  A run with one restarts at its first switch in a per-sample loop, and goes
back to vectorised stretches (growing blocks, checked for the next switch) once the wheel is
in contact again, so long drives with rare lift-off stay fast.

Outputs at each sample instant ``t_k`` use the ground velocity of the interval
that starts there, so eq 5 and the accelerations are evaluated consistently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from rz_model.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness
from rz_model.errors import NonPhysicalInputError, ParameterError
from rz_model.params import CornerParams, Range, SuspensionMode, SuspensionParams
from rz_model.plant import PlantParams
from rz_model.recurrence import LinearRecurrence

__all__ = ["RATE_RANGE", "CornerModel", "Trajectory", "equilibrium_state"]

RATE_RANGE = Range(1.0, 1e5)
"""Allowed simulation rates [Hz]."""

_MAX_SWITCHES = 12  # switches located within one sample interval before the rest is taken as is
_FIRST_BLOCK = 64  # samples of the first vectorised stretch after a switch; it doubles while none occurs
_MAX_BLOCK = 1 << 16


@dataclass(frozen=True)
class Trajectory:
    """Simulated corner history at the sample instants, in paper coordinates.

    Arrays have shape ``(..., N)`` where ``...`` is the batch shape of the ground input.

    Attributes:
        dt: Sample interval [s].
        z_s: Sprung-mass displacement [m], down positive.
        z_u: Unsprung-mass displacement [m], down positive.
        v_s: Sprung-mass velocity [m/s].
        v_u: Unsprung-mass velocity [m/s].
        a_s: Sprung-mass acceleration [m/s^2].
        a_u: Unsprung-mass acceleration [m/s^2].
        z_g: Ground displacement under the tire [m], down positive.
        zg_dot: Ground velocity over the interval starting at each sample [m/s].
        damper_force: Suspension force F_sd acting on the sprung mass [N] (eq 17 sign): the
            damper or actuator, not a bump stop.
        normal_reaction: True R_z [N]: eq 5 in contact, 0 in flight.
        final_state: State ``[z_s, z_u, v_s, v_u, clearance]`` after the last interval, shape
            ``(..., 5)``: ``clearance`` [m] is the gap between the relaxing tread and the ground
            in flight, 0 in contact.  Pass it back as ``initial_state`` to continue the run.
        in_contact: True where the tire touches the ground (always, with ``corner.contact: linear``).
    """

    dt: float
    z_s: np.ndarray
    z_u: np.ndarray
    v_s: np.ndarray
    v_u: np.ndarray
    a_s: np.ndarray
    a_u: np.ndarray
    z_g: np.ndarray
    zg_dot: np.ndarray
    damper_force: np.ndarray
    normal_reaction: np.ndarray
    final_state: np.ndarray
    in_contact: np.ndarray

    @property
    def travel(self) -> np.ndarray:
        """Suspension travel L = z_s - z_u [m], compression positive."""
        length: np.ndarray = self.z_s - self.z_u  # eq 14
        return length

    @property
    def travel_rate(self) -> np.ndarray:
        """L' [m/s]."""
        rate: np.ndarray = self.v_s - self.v_u
        return rate

    @property
    def travel_acceleration(self) -> np.ndarray:
        """L'' [m/s^2]."""
        accel: np.ndarray = self.a_s - self.a_u
        return accel

    @property
    def time(self) -> np.ndarray:
        """Sample times [s] from 0."""
        return np.arange(self.z_s.shape[-1]) * self.dt


def equilibrium_state(ground0: np.ndarray | float) -> np.ndarray:
    """The corner at rest on ground displaced by ``ground0``: both masses shifted with it, no spring force."""
    g = np.asarray(ground0, dtype=float)
    zeros = np.zeros_like(g)
    return np.stack([g, g, zeros, zeros], axis=-1)


class _Mode(NamedTuple):
    """One piece of the piecewise-linear plant."""

    contact: bool
    damper: int  # +1 compression (L' >= 0), -1 rebound, 0 a symmetric damper or no passive damper
    stop: int  # +1 on the compression stop, -1 on the rebound stop, 0 free


class _Guard(NamedTuple):
    """A switching function w . y of the augmented state; crossed when sign * (w . y) > eps."""

    w: np.ndarray
    sign: float
    eps: float
    next: _Mode


# The augmented state of one interval: y = [z_s, z_u, v_s, v_u, delta_t, z_g, z_g', F_sd, 1].
_ZG, _SLOPE, _FORCE, _ONE = 5, 6, 7, 8


class CornerModel:
    """The corner of Fig. 1 with one suspension control mode, discretised at ``rate_hz``.

    Args:
        corner: Masses, stiffnesses and dampings (Table 1), and the contact model.
        suspension: Control mode and its limits.
        rate_hz: Sample rate [Hz].
        plant: How the true plant differs from ``corner`` (:class:`~rz_model.plant.PlantParams`);
            None or the default is the nominal plant.  A controller (eq 16, eq 20) keeps the
            nominal values of ``corner``.

    Raises:
        ParameterError: If the rate is out of range, or the semi-active damper's
            maximum is too large for an explicit update at this rate.
    """

    def __init__(self, corner: CornerParams, suspension: SuspensionParams, rate_hz: float = 1000.0,
                 plant: PlantParams | None = None) -> None:
        if not RATE_RANGE.contains(float(rate_hz)):
            raise ParameterError("rate_hz", rate_hz, str(RATE_RANGE))
        self.corner = corner
        self.suspension = suspension
        self.plant = plant if plant is not None else PlantParams()
        self.true_corner = self.plant.true_corner(corner)
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.k_tg = tire_ground_stiffness(corner)
        self.c_tg = tire_ground_damping(corner)
        self.r_zs = static_normal_reaction(self.true_corner)
        self.static_deflection = self.r_zs / self.k_tg
        self.unilateral = corner.contact == "unilateral"
        mode = suspension.mode
        self.linear = mode is SuspensionMode.PASSIVE or (
            mode is SuspensionMode.ACTIVE and suspension.active_force_limit == 0.0)
        c_c, c_r = self.true_corner.damper_coefficients(self.plant.damper_rebound_ratio)
        self._damping = {0: self.true_corner.suspension_damping, 1: c_c, -1: c_r}
        self.asymmetric = mode is SuspensionMode.PASSIVE and c_c != c_r
        self.has_stops = self.plant.bump_stop_compression > 0.0 or self.plant.bump_stop_rebound > 0.0
        if mode is SuspensionMode.SEMI_ACTIVE:
            self._check_explicit_damper()
        if (mode is SuspensionMode.ACTIVE and suspension.active_force_limit == 0.0
                and self.true_corner.suspension_stiffness < corner.suspension_stiffness):
            raise ParameterError(  # eq 20 with the nominal gain leaves the body a negative net stiffness
                "plant.stiffness_scale", self.plant.stiffness_scale,
                ">= 1 with suspension.mode active and no suspension.active_force_limit: eq 20's gain, the nominal "
                "K_s, exceeds the true spring and the body diverges (a force limit bounds it)")
        self._default = _Mode(True, 0, 0)
        self._feedback = self._linear_feedback(self._default)
        a_open, b_g, b_v, b_f = self._continuous()
        a_sys = a_open + np.outer(b_f, self._feedback) if self.linear else a_open
        self._phi, self._gamma_g, self._gamma_s, self._gamma_f = _discretise(a_sys, b_g, b_v, b_f, self.dt)
        self._recurrence = LinearRecurrence(self._phi) if self.linear else None
        self._vectorised = self.linear and not self.asymmetric  # the default piece is a linear recurrence
        self._switching = self.unilateral or self.has_stops or self.asymmetric
        self._matrices: dict[_Mode, np.ndarray] = {}
        self._steps: dict[_Mode, np.ndarray] = {}
        self._guards: dict[_Mode, list[_Guard]] = {}
        self._recurrences: dict[_Mode, LinearRecurrence] = {}

    # -- construction -------------------------------------------------------------------------------------
    def _check_explicit_damper(self) -> None:
        m_s, m_u = self.true_corner.sprung_mass, self.true_corner.unsprung_mass
        reduced = m_s * m_u / (m_s + m_u)
        c_limit = reduced / self.dt  # C_max dt / m_r <= 1 keeps the held damper force from overshooting
        if self.suspension.semi_active_max_damping > c_limit:
            raise ParameterError(
                "suspension.semi_active_max_damping", self.suspension.semi_active_max_damping,
                f"in [0, {c_limit:.6g}] at rate_hz={self.rate_hz:g} (explicit damper update: C_max*dt/m_r <= 1)")

    def _linear_feedback(self, mode: _Mode) -> np.ndarray:
        """Gain k with F_sd = k . x for the linear modes (the damper's coefficient depends on its direction)."""
        if self.suspension.mode is SuspensionMode.PASSIVE:
            c = self._damping[mode.damper]
            return np.array([0.0, 0.0, -c, c])  # F_sd = -C_s L'
        k_s = self.corner.suspension_stiffness  # the controller's nominal K_s
        return np.array([k_s, -k_s, 0.0, 0.0])  # eq 20: F_sd = K_s L

    def _continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Matrices of x' = A x + b_g z_g + b_v z_g' + b_f F_sd in contact, no suspension damper (eqs 17-18)."""
        c = self.true_corner
        m_s, m_u, k_s = c.sprung_mass, c.unsprung_mass, c.suspension_stiffness
        a = np.zeros((4, 4))
        a[0, 2] = 1.0
        a[1, 3] = 1.0
        a[2, 0], a[2, 1] = -k_s / m_s, k_s / m_s  # eq 17: m_s z_s'' = K_s (z_u - z_s) + F_sd
        a[3, 0] = k_s / m_u  # eq 18: m_u z_u'' = -K_s (z_u - z_s) - F_sd + K_tg (z_g - z_u) + C_tg (z_g' - z_u')
        a[3, 1] = -(k_s + self.k_tg) / m_u
        a[3, 3] = -self.c_tg / m_u
        b_g = np.array([0.0, 0.0, 0.0, self.k_tg / m_u])
        b_v = np.array([0.0, 0.0, 0.0, self.c_tg / m_u])
        b_f = np.array([0.0, 0.0, 1.0 / m_s, -1.0 / m_u])
        return a, b_g, b_v, b_f

    def _stop_force(self, stop: int) -> tuple[np.ndarray, float]:
        """(gain on x, constant) of a bump stop's force on the sprung mass, eq 17's sign."""
        if stop == 0:
            return np.zeros(4), 0.0
        k_b = self.plant.bump_stop_stiffness
        gain = np.array([-k_b, k_b, 0.0, 0.0])  # -k_b L
        limit = self.plant.bump_stop_compression if stop > 0 else -self.plant.bump_stop_rebound
        return gain, k_b * limit  # -k_b (L - limit)

    def _matrix(self, mode: _Mode) -> np.ndarray:
        """y' = M y for one piece, y the augmented state (z_g'' = 0, F_sd' = 0 over the interval)."""
        if mode in self._matrices:
            return self._matrices[mode]
        c = self.true_corner
        m_s, m_u, k_s = c.sprung_mass, c.unsprung_mass, c.suspension_stiffness
        m = np.zeros((9, 9))
        m[0, 2] = m[1, 3] = 1.0
        m[2, 0], m[2, 1] = -k_s / m_s, k_s / m_s  # eq 17
        m[3, 0], m[3, 1] = k_s / m_u, -k_s / m_u  # eq 18
        if self.linear:
            fb = self._linear_feedback(mode)
            m[2, :4] += fb / m_s
            m[3, :4] -= fb / m_u
        else:
            m[2, _FORCE], m[3, _FORCE] = 1.0 / m_s, -1.0 / m_u
        gain, const = self._stop_force(mode.stop)
        m[2, :4] += gain / m_s
        m[3, :4] -= gain / m_u
        m[2, _ONE] += const / m_s
        m[3, _ONE] -= const / m_u
        if mode.contact:  # eq 18's tire force; the tread follows the ground
            m[3, 1] -= self.k_tg / m_u
            m[3, 3] -= self.c_tg / m_u
            m[3, _ZG] += self.k_tg / m_u
            m[3, _SLOPE] += self.c_tg / m_u
            m[4, 3], m[4, _SLOPE] = 1.0, -1.0
        else:  # flight: no ground force, so the static R_z,s no longer cancels gravity; the tread relaxes
            m[3, _ONE] += self.r_zs / m_u
            m[4, 4] = -self.k_tg / self.c_tg
        m[_ZG, _SLOPE] = 1.0
        self._matrices[mode] = m
        return m

    def _step(self, mode: _Mode) -> np.ndarray:
        if mode not in self._steps:
            self._steps[mode] = expm(self._matrix(mode) * self.dt)
        return self._steps[mode]

    def _mode_guards(self, mode: _Mode) -> list[_Guard]:
        """The switching functions that end a piece, with the piece each leads to."""
        if mode in self._guards:
            return self._guards[mode]
        guards = []
        if self.unilateral and mode.contact:  # eq 5 would go negative: lift-off
            w = np.zeros(9)
            w[1], w[3], w[_ZG], w[_SLOPE], w[_ONE] = self.k_tg, self.c_tg, -self.k_tg, -self.c_tg, self.r_zs
            guards.append(_Guard(w, -1.0, 1e-9 * self.r_zs, mode._replace(contact=False)))
        elif self.unilateral:  # the ground meets the relaxed tread: landing
            w = np.zeros(9)
            w[1], w[4], w[_ZG], w[_ONE] = 1.0, -1.0, -1.0, self.static_deflection
            guards.append(_Guard(w, 1.0, 1e-13, mode._replace(contact=True)))
        if self.asymmetric:
            w = np.zeros(9)
            w[2], w[3] = 1.0, -1.0  # L'
            guards.append(_Guard(w, -float(mode.damper), 1e-12, mode._replace(damper=-mode.damper)))
        travel = np.zeros(9)
        travel[0], travel[1] = 1.0, -1.0
        comp, reb = self.plant.bump_stop_compression, self.plant.bump_stop_rebound
        if mode.stop == 0:
            if comp > 0.0:
                guards.append(_Guard(_with_constant(travel, -comp), 1.0, 1e-13, mode._replace(stop=1)))
            if reb > 0.0:
                guards.append(_Guard(_with_constant(-travel, -reb), 1.0, 1e-13, mode._replace(stop=-1)))
        elif mode.stop > 0:
            guards.append(_Guard(_with_constant(travel, -comp), -1.0, 1e-13, mode._replace(stop=0)))
        else:
            guards.append(_Guard(_with_constant(-travel, -reb), -1.0, 1e-13, mode._replace(stop=0)))
        self._guards[mode] = guards
        return guards

    # -- simulation ---------------------------------------------------------------------------------------
    def simulate(self, ground: np.ndarray, initial_state: np.ndarray | None = None) -> Trajectory:
        """Integrate the corner over a ground displacement history.

        Args:
            ground: z_g at the sample instants [m], down positive, shape ``(..., N + 1)``.
                The extra last sample closes the last interval.
            initial_state: ``[z_s, z_u, z_s', z_u']`` at the first sample, or a previous run's
                ``final_state`` ``[z_s, z_u, z_s', z_u', clearance]``, shape ``(..., 4)`` or
                ``(..., 5)``.  Defaults to rest on the first ground sample (:func:`equilibrium_state`).
                A 4-element state starts in contact.

        Returns:
            The trajectory at the first N sample instants, and the state after them.

        Raises:
            NonPhysicalInputError: If the ground has fewer than two samples, a state is not
                4 or 5 long, or either is not finite.
        """
        g_all = np.asarray(ground, dtype=float)
        if g_all.ndim == 0 or g_all.shape[-1] < 2:
            raise NonPhysicalInputError(
                f"ground must have at least 2 samples along its last axis, got shape {g_all.shape}")
        if not np.all(np.isfinite(g_all)):
            raise NonPhysicalInputError("ground contains NaN or inf")
        batch_shape = g_all.shape[:-1]
        g_all = g_all.reshape(-1, g_all.shape[-1])
        n_batch = g_all.shape[0]
        x0 = np.zeros((n_batch, 5))
        if initial_state is None:
            x0[:, :4] = equilibrium_state(g_all[:, 0])
        else:
            given = np.asarray(initial_state, dtype=float)
            if given.shape[-1:] not in ((4,), (5,)):
                raise NonPhysicalInputError(f"initial_state must have 4 or 5 entries, got shape {given.shape}")
            x0[:, :given.shape[-1]] = np.broadcast_to(given, (n_batch, given.shape[-1]))
        if not np.all(np.isfinite(x0)):
            raise NonPhysicalInputError("initial_state contains NaN or inf")
        if not self.unilateral:
            x0[:, 4] = 0.0
        g = g_all[:, :-1]
        s = np.diff(g_all, axis=-1) / self.dt
        n = g.shape[1]
        contact = np.ones((n_batch, n), dtype=bool)
        stop_force = np.zeros((n_batch, n))
        final = np.zeros((n_batch, 5))
        if self._vectorised:
            states, final[:, :4] = self._run_linear(x0[:, :4], g, s)
            force = states @ self._feedback
        elif not self.asymmetric:
            states, force, final[:, :4] = self._run_held_force(x0[:, :4], g, s)
        else:
            states, force = np.empty((n_batch, n, 4)), np.empty((n_batch, n))
        if not self._switching:
            starts = np.full(n_batch, n)
        elif self.asymmetric:
            starts = np.zeros(n_batch, dtype=int)
        else:
            starts = self._first_switch(states, final[:, :4], g_all, s)
            starts[x0[:, 4] > 0.0] = 0  # starting in flight
        for b in np.flatnonzero(starts < n).tolist():
            k0 = int(starts[b])
            y0 = x0[b] if k0 == 0 else np.concatenate([states[b, k0], [0.0]])
            final[b] = self._run_switching(b, k0, y0, g_all[b], s[b], states, force, contact, stop_force)
        return self._outputs(states, force, contact, stop_force, g, s, final, batch_shape)

    def _run_linear(self, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self._recurrence is not None
        forcing = g[..., None] * self._gamma_g + s[..., None] * self._gamma_s
        return self._recurrence.run(x0, forcing)

    def _first_switch(self, states: np.ndarray, final: np.ndarray, g_all: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Per run, the first interval whose start or end leaves the default piece (contact, stops free); N if none."""
        n = states.shape[1]
        after = np.concatenate([states[:, 1:], final[:, None, :4]], axis=1)
        bad = np.zeros(states.shape[:2], dtype=bool)
        if self.unilateral:
            eps = 1e-9 * self.r_zs
            start = self.r_zs + self.k_tg * (states[..., 1] - g_all[:, :-1]) + self.c_tg * (states[..., 3] - s)
            end = self.r_zs + self.k_tg * (after[..., 1] - g_all[:, 1:]) + self.c_tg * (after[..., 3] - s)
            bad |= (start < -eps) | (end < -eps)
        for limit, side in ((self.plant.bump_stop_compression, 1.0), (self.plant.bump_stop_rebound, -1.0)):
            if limit > 0.0:
                before_l, after_l = states[..., 0] - states[..., 1], after[..., 0] - after[..., 1]
                bad |= (side * before_l > limit) | (side * after_l > limit)
        first: np.ndarray = np.where(bad.any(axis=1), bad.argmax(axis=1), n)
        return first

    def _run_piece(self, mode: _Mode, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``[z_s, z_u, v_s, v_u, delta_t]`` over a stretch in one piece (linear control only)."""
        if mode not in self._recurrences:
            self._recurrences[mode] = LinearRecurrence(self._step(mode)[:5, :5])
        e = self._step(mode)
        forcing = g[:, None] * e[:5, _ZG] + s[:, None] * e[:5, _SLOPE] + e[:5, _ONE]
        states, end = self._recurrences[mode].run(x0[None, :], forcing[None])
        return states[0], end[0]

    def _piece_ends(self, mode: _Mode, part: np.ndarray, end: np.ndarray, g_all: np.ndarray, s: np.ndarray) -> int:
        """The first interval of a stretch whose start or end crosses one of the piece's switching functions."""
        first: int = part.shape[0]
        after = np.concatenate([part[1:], end[None]])
        for gd in self._mode_guards(mode):
            w = gd.w
            base = w[_SLOPE] * s + w[_ONE]
            start = part @ w[:5] + w[_ZG] * g_all[:-1] + base
            finish = after @ w[:5] + w[_ZG] * g_all[1:] + base
            crossed = (gd.sign * start > gd.eps) | (gd.sign * finish > gd.eps)
            if crossed.any():
                first = min(first, int(crossed.argmax()))
        return first

    def _initial_mode(self, y: np.ndarray) -> _Mode:
        contact = not (self.unilateral and y[4] > 0.0)
        damper = (1 if y[2] - y[3] >= 0.0 else -1) if self.asymmetric else 0
        travel = y[0] - y[1]
        stop = 0
        if self.plant.bump_stop_compression > 0.0 and travel > self.plant.bump_stop_compression:
            stop = 1
        elif self.plant.bump_stop_rebound > 0.0 and travel < -self.plant.bump_stop_rebound:
            stop = -1
        return _Mode(contact, damper, stop)

    def _run_switching(self, b: int, k0: int, x0: np.ndarray, g_all: np.ndarray, s: np.ndarray, states: np.ndarray,
                       force: np.ndarray, contact: np.ndarray, stop_force: np.ndarray) -> np.ndarray:
        """Run ``b`` from sample ``k0`` on, piece by piece; fills the output rows and returns the final state."""
        n = s.size
        y = np.zeros(9)
        y[:4], y[_ZG], y[_ONE] = x0[:4], g_all[k0], 1.0
        mode = self._initial_mode(x0)
        y[4] = self.static_deflection + y[1] - y[_ZG] + (0.0 if mode.contact else x0[4])
        block = _FIRST_BLOCK
        k = k0
        while k < n:
            if self.linear:  # a stretch in one piece, vectorised, up to its first switch
                stop = min(n, k + block)
                part, end = self._run_piece(mode, y[:5], g_all[k:stop], s[k:stop])
                j = self._piece_ends(mode, part, end, g_all[k:stop + 1], s[k:stop])
                states[b, k:k + j] = part[:j, :4]
                contact[b, k:k + j] = mode.contact
                force[b, k:k + j] = part[:j, :4] @ self._linear_feedback(mode)
                gain, const = self._stop_force(mode.stop)
                stop_force[b, k:k + j] = part[:j, :4] @ gain + const
                if j == stop - k:
                    y[:5], y[_ZG] = end, g_all[stop]
                    k, block = stop, min(2 * block, _MAX_BLOCK)
                    continue
                k += j
                y[:5], y[_ZG] = part[j], g_all[k]
                block = _FIRST_BLOCK
            y[_SLOPE] = s[k]
            y[_ZG] = g_all[k]
            if not self.linear:
                y[_FORCE] = self._force_law_scalar(float(y[0]), float(y[1]), float(y[2]), float(y[3]))
            mode = self._settle(mode, y)
            states[b, k] = y[:4]
            contact[b, k] = mode.contact
            force[b, k] = y[_FORCE] if not self.linear else float(self._linear_feedback(mode) @ y[:4])
            gain, const = self._stop_force(mode.stop)
            stop_force[b, k] = float(gain @ y[:4]) + const
            y, mode = self._advance(y, mode)
            k += 1
        clearance = 0.0 if mode.contact else y[4] - (self.static_deflection + y[1] - y[_ZG])
        return np.array([y[0], y[1], y[2], y[3], max(clearance, 0.0)])

    def _settle(self, mode: _Mode, y: np.ndarray) -> _Mode:
        """Take every switch whose function is already crossed at ``y`` (at most a few)."""
        for _ in range(_MAX_SWITCHES):
            crossed = next((gd for gd in self._mode_guards(mode) if gd.sign * float(gd.w @ y) > gd.eps), None)
            if crossed is None:
                return mode
            mode = self._enter(crossed.next, y)
        return mode

    def _enter(self, mode: _Mode, y: np.ndarray) -> _Mode:
        if mode.contact:  # in contact the tread sits on the ground
            y[4] = self.static_deflection + y[1] - y[_ZG]
        return mode

    def _advance(self, y: np.ndarray, mode: _Mode) -> tuple[np.ndarray, _Mode]:
        """Integrate one sample interval from ``y``, locating and taking each switch inside it."""
        left = self.dt
        for _ in range(_MAX_SWITCHES):
            full = left == self.dt
            transition = self._step(mode) if full else _expm(self._matrix(mode) * left)
            end = transition @ y
            crossed = [gd for gd in self._mode_guards(mode) if gd.sign * float(gd.w @ end) > gd.eps]
            if not crossed:
                return end, mode
            m = self._matrix(mode)
            best, first = left, crossed[0]
            for gd in crossed:
                tau = self._crossing(m, y, gd, left)
                if tau < best:
                    best, first = tau, gd
            y = _expm(m * best) @ y if best > 0.0 else y.copy()
            left -= best
            mode = self._settle(self._enter(first.next, y), y)
            if left <= 0.0:
                return y, mode
        return _expm(self._matrix(mode) * left) @ y, mode

    @staticmethod
    def _crossing(m: np.ndarray, y: np.ndarray, guard: _Guard, left: float) -> float:
        """The time [s] in (0, left] at which ``guard`` is crossed along y(t) = exp(m t) y (crossed at ``left``)."""
        def excess(tau: float) -> float:
            return guard.sign * float(guard.w @ (_expm(m * tau) @ y)) - guard.eps
        from scipy.optimize import brentq  # here: scipy.optimize is needed only where a wheel leaves the ground

        return 0.0 if excess(0.0) >= 0.0 else float(brentq(excess, 0.0, left, xtol=1e-12, rtol=1e-12))

    def _run_held_force(
            self, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if g.shape[0] == 1:
            return self._run_held_force_scalar(x0[0], g[0], s[0])
        n_batch, n = g.shape
        states = np.empty((n_batch, n, 4))
        force = np.empty((n_batch, n))
        x = x0.copy()
        phi_t = self._phi.T
        for k in range(n):
            states[:, k] = x
            f = self._force_law_vector(x)
            force[:, k] = f
            x = (x @ phi_t + np.outer(g[:, k], self._gamma_g) + np.outer(s[:, k], self._gamma_s)
                 + np.outer(f, self._gamma_f))
        return states, force, x

    def _force_law_vector(self, x: np.ndarray) -> np.ndarray:
        sp = self.suspension
        k_s = self.corner.suspension_stiffness
        travel = x[:, 0] - x[:, 1]
        if sp.mode is SuspensionMode.ACTIVE:
            lim = sp.active_force_limit
            saturated: np.ndarray = np.clip(k_s * travel, -lim, lim)  # eq 20, saturated
            return saturated
        rate = x[:, 2] - x[:, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            required = -k_s * travel / rate  # eq 16 with z_s'' = 0
        damping = np.where(
            (np.abs(rate) <= sp.semi_active_velocity_deadband) | ~(required > sp.semi_active_min_damping),
            sp.semi_active_min_damping, np.minimum(required, sp.semi_active_max_damping))
        force: np.ndarray = -damping * rate
        return force

    def _force_law_scalar(self, z_s: float, z_u: float, v_s: float, v_u: float) -> float:
        """The held force of a nonlinear mode at one state, in plain floats (:meth:`_force_law_vector`'s law)."""
        sp = self.suspension
        k_s = self.corner.suspension_stiffness  # the controller's nominal K_s
        travel = z_s - z_u
        if sp.mode is SuspensionMode.SEMI_ACTIVE:
            rate = v_s - v_u
            c_min = sp.semi_active_min_damping
            c = c_min
            if abs(rate) > sp.semi_active_velocity_deadband:
                req = -k_s * travel / rate  # eq 16 with z_s'' = 0
                if req > c_min:
                    c = min(req, sp.semi_active_max_damping)
            return -c * rate
        lim = sp.active_force_limit
        f = k_s * travel  # eq 20
        return lim if f > lim else (-lim if f < -lim else f)

    def _run_held_force_scalar(
            self, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One scenario of a nonlinear mode, in plain floats: several times faster than per-step numpy."""
        n = g.shape[0]
        p = self._phi.tolist()
        gg = self._gamma_g.tolist()
        gs = self._gamma_s.tolist()
        gf = self._gamma_f.tolist()
        out = np.empty((n, 5))
        z_s, z_u, v_s, v_u = (float(v) for v in x0)
        g_list = g.tolist()
        s_list = s.tolist()
        rows = out.tolist()
        law = self._force_law_scalar
        for k in range(n):
            f = law(z_s, z_u, v_s, v_u)
            rows[k] = [z_s, z_u, v_s, v_u, f]
            gk, sk = g_list[k], s_list[k]
            z_s, z_u, v_s, v_u = (
                p[0][0] * z_s + p[0][1] * z_u + p[0][2] * v_s + p[0][3] * v_u + gg[0] * gk + gs[0] * sk + gf[0] * f,
                p[1][0] * z_s + p[1][1] * z_u + p[1][2] * v_s + p[1][3] * v_u + gg[1] * gk + gs[1] * sk + gf[1] * f,
                p[2][0] * z_s + p[2][1] * z_u + p[2][2] * v_s + p[2][3] * v_u + gg[2] * gk + gs[2] * sk + gf[2] * f,
                p[3][0] * z_s + p[3][1] * z_u + p[3][2] * v_s + p[3][3] * v_u + gg[3] * gk + gs[3] * sk + gf[3] * f,
            )
        out = np.asarray(rows, dtype=float).reshape(n, 5)
        return out[None, :, :4], out[None, :, 4], np.array([[z_s, z_u, v_s, v_u]])

    def _outputs(self, states: np.ndarray, force: np.ndarray, contact: np.ndarray, stop_force: np.ndarray,
                 g: np.ndarray, s: np.ndarray, final: np.ndarray, batch_shape: tuple[int, ...]) -> Trajectory:
        c = self.true_corner
        z_s, z_u, v_s, v_u = (states[..., i] for i in range(4))
        spring = c.suspension_stiffness * (z_u - z_s) + stop_force
        r_z = self.r_zs + self.k_tg * (z_u - g) + self.c_tg * (v_u - s)  # eq 5
        if self.unilateral:
            r_z = np.where(contact, np.maximum(r_z, 0.0), 0.0)  # the ground only pushes
        a_s = (spring + force) / c.sprung_mass  # eq 17 (eq 3 for the passive damper)
        a_u = (-spring - force + self.r_zs - r_z) / c.unsprung_mass  # eq 18 (eq 4): R_z - R_z,s from the tire

        def shaped(a: np.ndarray) -> np.ndarray:
            return a.reshape(*batch_shape, a.shape[-1])

        return Trajectory(
            dt=self.dt, z_s=shaped(z_s), z_u=shaped(z_u), v_s=shaped(v_s), v_u=shaped(v_u),
            a_s=shaped(a_s), a_u=shaped(a_u), z_g=shaped(g), zg_dot=shaped(s),
            damper_force=shaped(force), normal_reaction=shaped(r_z),
            final_state=final.reshape(*batch_shape, 5), in_contact=shaped(contact))


def _with_constant(w: np.ndarray, constant: float) -> np.ndarray:
    out = w.copy()
    out[_ONE] = constant
    return out


def _expm(a: np.ndarray) -> np.ndarray:
    """exp(a) of a small matrix by scaling and squaring of a degree-16 Taylor polynomial.

    Used inside a sample interval, where it runs per switch: scipy's ``expm`` goes through
    LAPACK, whose threads stall for milliseconds on a loaded machine, while these 9 x 9
    products do not.  With ``||a / 2^s||_1 <= 1/2`` the truncation error is below
    0.5^17 / 17! ~ 2e-20 (Moler and Van Loan, "Nineteen dubious ways", method 3).
    """
    norm = float(np.abs(a).sum(axis=0).max())
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    scaled = a / 2.0**squarings
    term = np.eye(a.shape[0])
    out = term.copy()
    for k in range(1, 17):
        term = term @ scaled / k
        out += term
    for _ in range(squarings):
        out = out @ out
    return out


def _discretise(a: np.ndarray, b_g: np.ndarray, b_v: np.ndarray, b_f: np.ndarray,
                dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation with z_g linear and F_sd constant over the interval.

    The augmented state ``[x, z_g, z_g', F_sd]`` obeys ``z_g'' = 0`` and ``F_sd' = 0``;
    one matrix exponential gives the transition and all input gains at once.
    """
    m = np.zeros((7, 7))
    m[:4, :4] = a
    m[:4, 4] = b_g
    m[:4, 5] = b_v
    m[:4, 6] = b_f
    m[4, 5] = 1.0
    e = expm(m * dt)
    return e[:4, :4], e[:4, 4], e[:4, 5], e[:4, 6]
