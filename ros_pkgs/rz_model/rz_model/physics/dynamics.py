"""Forward dynamics of the two-mass corner (eqs 3-5 and 17-18), exactly discretised.

Coordinates are the paper's (z positive downward, see :mod:`rz_model.parameters.conventions`).
The state is ``x = [z_s, z_u, z_s', z_u']``.  The ground displacement under the
tire is taken as piecewise linear between samples (first-order hold), so over
each sample interval ``z_g' = (z_g[k+1] - z_g[k]) / dt`` is constant and the
linear modes are integrated without discretisation error:

* ``passive``: damper force ``F_sd = -C_s L'`` folded into the system matrix.
* ``active``: the actuator ``F_sd = K_s L`` of eq 20, also folded in, up to ``suspension.active_force_limit``
  (10 kN by default): eq 20 until its demand reaches the limit, then the limit, each a linear piece,
  switched where the demand crosses the limit.  With the limit 0 (the paper's ideal actuator) the sprung
  mass is held exactly still.

Both run as vectorised linear recurrences (:mod:`rz_model.physics.recurrence`), for one
scenario or a batch sharing the same parameters.  The nonlinear mode, ``semi_active`` with the
clamp of eq 16, is a digital controller: the force is computed from the state at each sample and
held over the interval (zero-order hold), and the rest of the system is still integrated exactly.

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

Contact, flight, the direction of an asymmetric damper, a bump stop's engagement
(:class:`~rz_model.physics.plant.PlantParams`) and a limited actuator's saturation make the plant
piecewise linear.  Each piece is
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

from dataclasses import dataclass

import numpy as np

from rz_model.errors import NonPhysicalInputError, ParameterError
from rz_model.parameters.params import CornerParams, Range, SuspensionMode, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness
from rz_model.physics.held_force import HeldForce
from rz_model.physics.matrix_exp import expm
from rz_model.physics.pieces import FORCE, ONE, SLOPE, ZG, Piece, PiecewiseCorner
from rz_model.physics.plant import PlantParams
from rz_model.physics.recurrence import LinearRecurrence

__all__ = ["RATE_RANGE", "CornerModel", "Trajectory", "equilibrium_state"]

RATE_RANGE = Range(1.0, 1e5)
"""Allowed simulation rates [Hz]."""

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


class CornerModel:
    """The corner of Fig. 1 with one suspension control mode, discretised at ``rate_hz``.

    Args:
        corner: Masses, stiffnesses and dampings (Table 1), and the contact model.
        suspension: Control mode and its limits.
        rate_hz: Sample rate [Hz].
        plant: How the true plant differs from ``corner`` (:class:`~rz_model.physics.plant.PlantParams`);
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
        # Eq 20 is linear in each piece: unlimited, or limited (then eq 20 until it saturates, switched exactly).
        self.linear = mode is SuspensionMode.PASSIVE or mode is SuspensionMode.ACTIVE
        self.saturating = mode is SuspensionMode.ACTIVE and suspension.active_force_limit > 0.0
        c_c, c_r = self.true_corner.damper_coefficients(self.plant.damper_rebound_ratio)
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
        self._pieces = PiecewiseCorner(corner, self.true_corner, suspension, self.plant, self.dt, self.k_tg, self.c_tg,
                                       self.r_zs, unilateral=self.unilateral, asymmetric=self.asymmetric,
                                       linear=self.linear)
        self._default = Piece(True, 0, 0)
        self._feedback = self._pieces.feedback(self._default)
        a_open, b_g, b_v, b_f = self._continuous()
        a_sys = a_open + np.outer(b_f, self._feedback) if self.linear else a_open
        self._phi, self._gamma_g, self._gamma_s, self._gamma_f = _discretise(a_sys, b_g, b_v, b_f, self.dt)
        self._recurrence = LinearRecurrence(self._phi) if self.linear else None
        self._held = HeldForce(suspension, corner.suspension_stiffness, self._phi, self._gamma_g, self._gamma_s,
                               self._gamma_f)
        self._vectorised = self.linear and not self.asymmetric  # the default piece is a linear recurrence
        self._switching = self.unilateral or self.has_stops or self.asymmetric or self.saturating

    # -- construction -------------------------------------------------------------------------------------
    def _check_explicit_damper(self) -> None:
        m_s, m_u = self.true_corner.sprung_mass, self.true_corner.unsprung_mass
        reduced = m_s * m_u / (m_s + m_u)
        c_limit = reduced / self.dt  # C_max dt / m_r <= 1 keeps the held damper force from overshooting
        if self.suspension.semi_active_max_damping > c_limit:
            raise ParameterError(
                "suspension.semi_active_max_damping", self.suspension.semi_active_max_damping,
                f"in [0, {c_limit:.6g}] at rate_hz={self.rate_hz:g} (explicit damper update: C_max*dt/m_r <= 1)")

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
            states, force, final[:, :4] = self._held.run(x0[:, :4], g, s)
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
        before_l, after_l = states[..., 0] - states[..., 1], after[..., 0] - after[..., 1]
        for limit, side in ((self.plant.bump_stop_compression, 1.0), (self.plant.bump_stop_rebound, -1.0)):
            if limit > 0.0:
                bad |= (side * before_l > limit) | (side * after_l > limit)
        if self.saturating:  # eq 20's demand beyond the actuator's limit
            k_s, lim = self.corner.suspension_stiffness, self.suspension.active_force_limit
            bad |= (np.abs(k_s * before_l) > lim) | (np.abs(k_s * after_l) > lim)
        first: np.ndarray = np.where(bad.any(axis=1), bad.argmax(axis=1), n)
        return first

    def _run_switching(self, b: int, k0: int, x0: np.ndarray, g_all: np.ndarray, s: np.ndarray, states: np.ndarray,
                       force: np.ndarray, contact: np.ndarray, stop_force: np.ndarray) -> np.ndarray:
        """Run ``b`` from sample ``k0`` on, piece by piece; fills the output rows and returns the final state."""
        n = s.size
        y = np.zeros(9)
        y[:4], y[ZG], y[ONE] = x0[:4], g_all[k0], 1.0
        mode = self._pieces.initial_piece(x0)
        y[4] = self.static_deflection + y[1] - y[ZG] + (0.0 if mode.contact else x0[4])
        block = _FIRST_BLOCK
        k = k0
        while k < n:
            if self.linear:  # a stretch in one piece, vectorised, up to its first switch
                stop = min(n, k + block)
                part, end = self._pieces.run_piece(mode, y[:5], g_all[k:stop], s[k:stop])
                j = self._pieces.piece_ends(mode, part, end, g_all[k:stop + 1], s[k:stop])
                states[b, k:k + j] = part[:j, :4]
                contact[b, k:k + j] = mode.contact
                force[b, k:k + j] = part[:j, :4] @ self._pieces.feedback(mode) + self._pieces.force_constant(mode)
                gain, const = self._pieces.stop_force(mode.stop)
                stop_force[b, k:k + j] = part[:j, :4] @ gain + const
                if j == stop - k:
                    y[:5], y[ZG] = end, g_all[stop]
                    k, block = stop, min(2 * block, _MAX_BLOCK)
                    continue
                k += j
                y[:5], y[ZG] = part[j], g_all[k]
                block = _FIRST_BLOCK
            y[SLOPE] = s[k]
            y[ZG] = g_all[k]
            if not self.linear:
                y[FORCE] = self._held.law_scalar(float(y[0]), float(y[1]), float(y[2]), float(y[3]))
            mode = self._pieces.settle(mode, y)
            states[b, k] = y[:4]
            contact[b, k] = mode.contact
            force[b, k] = (y[FORCE] if not self.linear
                           else float(self._pieces.feedback(mode) @ y[:4]) + self._pieces.force_constant(mode))
            gain, const = self._pieces.stop_force(mode.stop)
            stop_force[b, k] = float(gain @ y[:4]) + const
            y, mode = self._pieces.advance(y, mode)
            k += 1
        clearance = 0.0 if mode.contact else y[4] - (self.static_deflection + y[1] - y[ZG])
        return np.array([y[0], y[1], y[2], y[3], max(clearance, 0.0)])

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
