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

Outputs at each sample instant ``t_k`` use the ground velocity of the interval
that starts there, so eq 5 and the accelerations are evaluated consistently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from rz_model.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness
from rz_model.errors import NonPhysicalInputError, ParameterError
from rz_model.params import CornerParams, Range, SuspensionMode, SuspensionParams
from rz_model.recurrence import LinearRecurrence

__all__ = ["RATE_RANGE", "CornerModel", "Trajectory", "equilibrium_state"]

RATE_RANGE = Range(1.0, 1e5)
"""Allowed simulation rates [Hz]."""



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
        damper_force: Suspension force F_sd acting on the sprung mass [N] (eq 17 sign).
        normal_reaction: True R_z of eq 5 [N].
        final_state: State ``[z_s, z_u, v_s, v_u]`` after the last interval, shape ``(..., 4)``.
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
        corner: Masses, stiffnesses and dampings (Table 1).
        suspension: Control mode and its limits.
        rate_hz: Sample rate [Hz].

    Raises:
        ParameterError: If the rate is out of range, or the semi-active damper's
            maximum is too large for an explicit update at this rate.
    """

    def __init__(self, corner: CornerParams, suspension: SuspensionParams, rate_hz: float = 1000.0) -> None:
        if not RATE_RANGE.contains(float(rate_hz)):
            raise ParameterError("rate_hz", rate_hz, str(RATE_RANGE))
        self.corner = corner
        self.suspension = suspension
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.k_tg = tire_ground_stiffness(corner)
        self.c_tg = tire_ground_damping(corner)
        self.r_zs = static_normal_reaction(corner)
        mode = suspension.mode
        self.linear = mode is SuspensionMode.PASSIVE or (
            mode is SuspensionMode.ACTIVE and suspension.active_force_limit == 0.0)
        if mode is SuspensionMode.SEMI_ACTIVE:
            self._check_explicit_damper()
        self._feedback = self._linear_feedback()
        a_open, b_g, b_v, b_f = self._continuous()
        a_sys = a_open + np.outer(b_f, self._feedback) if self.linear else a_open
        self._phi, self._gamma_g, self._gamma_s, self._gamma_f = _discretise(a_sys, b_g, b_v, b_f, self.dt)
        self._recurrence = LinearRecurrence(self._phi) if self.linear else None

    # -- construction -------------------------------------------------------------------------------------
    def _check_explicit_damper(self) -> None:
        m_s, m_u = self.corner.sprung_mass, self.corner.unsprung_mass
        reduced = m_s * m_u / (m_s + m_u)
        c_limit = reduced / self.dt  # C_max dt / m_r <= 1 keeps the held damper force from overshooting
        if self.suspension.semi_active_max_damping > c_limit:
            raise ParameterError(
                "suspension.semi_active_max_damping", self.suspension.semi_active_max_damping,
                f"in [0, {c_limit:.6g}] at rate_hz={self.rate_hz:g} (explicit damper update: C_max*dt/m_r <= 1)")

    def _linear_feedback(self) -> np.ndarray:
        """Gain k with F_sd = k . x for the linear modes."""
        c = self.corner
        if self.suspension.mode is SuspensionMode.PASSIVE:
            return np.array([0.0, 0.0, -c.suspension_damping, c.suspension_damping])  # F_sd = -C_s L'
        return np.array([c.suspension_stiffness, -c.suspension_stiffness, 0.0, 0.0])  # eq 20: F_sd = K_s L

    def _continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Matrices of x' = A x + b_g z_g + b_v z_g' + b_f F_sd with no suspension damper (eqs 17-18)."""
        c = self.corner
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
            initial_state: ``[z_s, z_u, z_s', z_u']`` at the first sample, shape ``(..., 4)``.
                Defaults to rest on the first ground sample (:func:`equilibrium_state`).

        Returns:
            The trajectory at the first N sample instants, and the state after them.

        Raises:
            NonPhysicalInputError: If the ground has fewer than two samples or is not finite.
        """
        g_all = np.asarray(ground, dtype=float)
        if g_all.ndim == 0 or g_all.shape[-1] < 2:
            raise NonPhysicalInputError(
                f"ground must have at least 2 samples along its last axis, got shape {g_all.shape}")
        if not np.all(np.isfinite(g_all)):
            raise NonPhysicalInputError("ground contains NaN or inf")
        batch_shape = g_all.shape[:-1]
        g_all = g_all.reshape(-1, g_all.shape[-1])
        x0 = equilibrium_state(g_all[:, 0]) if initial_state is None else np.broadcast_to(
            np.asarray(initial_state, dtype=float), (g_all.shape[0], 4)).copy()
        if not np.all(np.isfinite(x0)):
            raise NonPhysicalInputError("initial_state contains NaN or inf")
        g = g_all[:, :-1]
        s = np.diff(g_all, axis=-1) / self.dt
        if self.linear:
            states, final = self._run_linear(x0, g, s)
            force = states @ self._feedback
        else:
            states, force, final = self._run_held_force(x0, g, s)
        return self._outputs(states, force, g, s, final, batch_shape)

    def _run_linear(self, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self._recurrence is not None
        forcing = g[..., None] * self._gamma_g + s[..., None] * self._gamma_s
        return self._recurrence.run(x0, forcing)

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

    def _run_held_force_scalar(
            self, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One scenario of a nonlinear mode, in plain floats: several times faster than per-step numpy."""
        n = g.shape[0]
        p = self._phi.tolist()
        gg = self._gamma_g.tolist()
        gs = self._gamma_s.tolist()
        gf = self._gamma_f.tolist()
        sp = self.suspension
        k_s = self.corner.suspension_stiffness
        semi = sp.mode is SuspensionMode.SEMI_ACTIVE
        c_min, c_max = sp.semi_active_min_damping, sp.semi_active_max_damping
        deadband, lim = sp.semi_active_velocity_deadband, sp.active_force_limit
        out = np.empty((n, 5))
        z_s, z_u, v_s, v_u = (float(v) for v in x0)
        g_list = g.tolist()
        s_list = s.tolist()
        rows = out.tolist()
        for k in range(n):
            travel = z_s - z_u
            if semi:
                rate = v_s - v_u
                c = c_min
                if abs(rate) > deadband:
                    req = -k_s * travel / rate  # eq 16 with z_s'' = 0
                    if req > c_min:
                        c = req if req < c_max else c_max
                f = -c * rate
            else:
                f = k_s * travel  # eq 20
                f = lim if f > lim else (-lim if f < -lim else f)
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

    def _outputs(self, states: np.ndarray, force: np.ndarray, g: np.ndarray, s: np.ndarray,
                 final: np.ndarray, batch_shape: tuple[int, ...]) -> Trajectory:
        c = self.corner
        z_s, z_u, v_s, v_u = (states[..., i] for i in range(4))
        spring = c.suspension_stiffness * (z_u - z_s)
        a_s = (spring + force) / c.sprung_mass  # eq 17 (eq 3 for the passive damper)
        a_u = (-spring - force + self.k_tg * (g - z_u) + self.c_tg * (s - v_u)) / c.unsprung_mass  # eq 18 (eq 4)
        r_z = self.r_zs + self.k_tg * (z_u - g) + self.c_tg * (v_u - s)  # eq 5

        def shaped(a: np.ndarray) -> np.ndarray:
            return a.reshape(*batch_shape, a.shape[-1])

        return Trajectory(
            dt=self.dt, z_s=shaped(z_s), z_u=shaped(z_u), v_s=shaped(v_s), v_u=shaped(v_u),
            a_s=shaped(a_s), a_u=shaped(a_u), z_g=shaped(g), zg_dot=shaped(s),
            damper_force=shaped(force), normal_reaction=shaped(r_z),
            final_state=final.reshape(*batch_shape, 4))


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
