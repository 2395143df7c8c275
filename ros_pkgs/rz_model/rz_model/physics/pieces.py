"""The corner as a piecewise-linear plant: its pieces, their switching functions, and a switch found inside a sample.

Contact and flight, the direction of an asymmetric damper, a bump stop's engagement and a limited
active actuator's saturation make the plant piecewise linear (:mod:`rz_model.physics.dynamics` gives
the model). Each piece is integrated exactly over an interval with one augmented matrix exponential,
with the ground linear and the force held: the augmented state is
``y = [z_s, z_u, v_s, v_u, delta_t, z_g, z_g', F_sd, 1]``.
A switch is located inside its sample interval by root finding on the switching function along
the exact solution (to 1e-12 s, :meth:`PiecewiseCorner.crossing`), after which the interval is finished in
the new piece.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rz_model.parameters.params import CornerParams, SuspensionMode, SuspensionParams
from rz_model.physics.matrix_exp import expm
from rz_model.physics.plant import PlantParams
from rz_model.physics.recurrence import LinearRecurrence

__all__ = ["FORCE", "MAX_SWITCHES", "ONE", "SLOPE", "ZG", "Guard", "Piece", "PiecewiseCorner", "with_constant"]

MAX_SWITCHES = 12  # switches located within one sample interval before the rest is taken as is
ZG, SLOPE, FORCE, ONE = 5, 6, 7, 8  # where z_g, z_g', F_sd and the constant 1 sit in the augmented state


class Piece(NamedTuple):
    """One piece of the piecewise-linear plant."""

    contact: bool
    damper: int  # +1 compression (L' >= 0), -1 rebound, 0 a symmetric damper or no passive damper
    stop: int  # +1 on the compression stop, -1 on the rebound stop, 0 free
    force: int = 0  # the limited active actuator: +1 held at +limit, -1 at -limit, 0 eq 20 (F_sd = K_s L)


class Guard(NamedTuple):
    """A switching function w . y of the augmented state; crossed when sign * (w . y) > eps."""

    w: np.ndarray
    sign: float
    eps: float
    next: Piece


_NEWTON_STEPS = 60  # the bisection fallback alone narrows a 1 ms bracket below 1e-12 s in 30


class PiecewiseCorner:
    """The pieces of one corner's plant, their matrices and switching functions, built once and cached.

    Args:
        corner: The nominal corner, whose K_s the controller of eq 20 uses.
        true_corner: The plant's own masses, spring and damper.
        suspension: The control mode.
        plant: Bump stops and the damper's rebound ratio.
        dt: The sample interval [s].
        k_tg: The tire-ground stiffness [N/m] (eq 1).
        c_tg: The tire-ground damping [N s/m] (eq 2).
        r_zs: The static normal reaction [N].
        unilateral: Whether the ground only pushes (the wheel may lift off).
        asymmetric: Whether the passive damper differs in compression and rebound.
        linear: Whether the suspension force is a linear law of the state in each piece (passive, or eq 20, whose
            limited actuator is eq 20 until it saturates, then the limit).
    """

    def __init__(self, corner: CornerParams, true_corner: CornerParams, suspension: SuspensionParams,
                 plant: PlantParams, dt: float, k_tg: float, c_tg: float, r_zs: float, *, unilateral: bool,
                 asymmetric: bool, linear: bool) -> None:
        self.corner, self.true_corner, self.suspension, self.plant = corner, true_corner, suspension, plant
        self.dt, self.k_tg, self.c_tg, self.r_zs = dt, k_tg, c_tg, r_zs
        self.static_deflection = r_zs / k_tg
        self.unilateral, self.asymmetric, self.linear = unilateral, asymmetric, linear
        c_c, c_r = true_corner.damper_coefficients(plant.damper_rebound_ratio)
        self._damping = {0: true_corner.suspension_damping, 1: c_c, -1: c_r}
        #: |F_sd| at which the active actuator saturates [N]; 0: none (eq 20's ideal actuator, or not active).
        self.limit = suspension.active_force_limit if suspension.mode is SuspensionMode.ACTIVE else 0.0
        self._matrices: dict[Piece, np.ndarray] = {}
        self._steps: dict[Piece, np.ndarray] = {}
        self._guards: dict[Piece, list[Guard]] = {}
        self._recurrences: dict[Piece, LinearRecurrence] = {}

    def feedback(self, mode: Piece) -> np.ndarray:
        """Gain k with F_sd = k . x for the linear modes (the damper's coefficient depends on its direction)."""
        if self.suspension.mode is SuspensionMode.PASSIVE:
            c = self._damping[mode.damper]
            return np.array([0.0, 0.0, -c, c])  # F_sd = -C_s L'
        if mode.force:
            return np.zeros(4)  # saturated: the constant of force_constant
        k_s = self.corner.suspension_stiffness  # the controller's nominal K_s
        return np.array([k_s, -k_s, 0.0, 0.0])  # eq 20: F_sd = K_s L

    def force_constant(self, mode: Piece) -> float:
        """The constant part of F_sd in a piece [N]: the limit, signed, where the actuator is saturated."""
        return mode.force * self.limit

    def stop_force(self, stop: int) -> tuple[np.ndarray, float]:
        """(gain on x, constant) of a bump stop's force on the sprung mass, eq 17's sign."""
        if stop == 0:
            return np.zeros(4), 0.0
        k_b = self.plant.bump_stop_stiffness
        gain = np.array([-k_b, k_b, 0.0, 0.0])  # -k_b L
        limit = self.plant.bump_stop_compression if stop > 0 else -self.plant.bump_stop_rebound
        return gain, k_b * limit  # -k_b (L - limit)

    def matrix(self, mode: Piece) -> np.ndarray:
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
            fb = self.feedback(mode)
            m[2, :4] += fb / m_s
            m[3, :4] -= fb / m_u
            m[2, ONE] += self.force_constant(mode) / m_s
            m[3, ONE] -= self.force_constant(mode) / m_u
        else:
            m[2, FORCE], m[3, FORCE] = 1.0 / m_s, -1.0 / m_u
        gain, const = self.stop_force(mode.stop)
        m[2, :4] += gain / m_s
        m[3, :4] -= gain / m_u
        m[2, ONE] += const / m_s
        m[3, ONE] -= const / m_u
        if mode.contact:  # eq 18's tire force; the tread follows the ground
            m[3, 1] -= self.k_tg / m_u
            m[3, 3] -= self.c_tg / m_u
            m[3, ZG] += self.k_tg / m_u
            m[3, SLOPE] += self.c_tg / m_u
            m[4, 3], m[4, SLOPE] = 1.0, -1.0
        else:  # flight: no ground force, so the static R_z,s no longer cancels gravity; the tread relaxes
            m[3, ONE] += self.r_zs / m_u
            m[4, 4] = -self.k_tg / self.c_tg
        m[ZG, SLOPE] = 1.0
        self._matrices[mode] = m
        return m

    def step(self, mode: Piece) -> np.ndarray:
        """The transition of the augmented state over one full sample interval in ``mode``."""
        if mode not in self._steps:
            self._steps[mode] = expm(self.matrix(mode) * self.dt)
        return self._steps[mode]

    def guards(self, mode: Piece) -> list[Guard]:
        """The switching functions that end a piece, with the piece each leads to."""
        if mode in self._guards:
            return self._guards[mode]
        guards = []
        if self.unilateral and mode.contact:  # eq 5 would go negative: lift-off
            w = np.zeros(9)
            w[1], w[3], w[ZG], w[SLOPE], w[ONE] = self.k_tg, self.c_tg, -self.k_tg, -self.c_tg, self.r_zs
            guards.append(Guard(w, -1.0, 1e-9 * self.r_zs, mode._replace(contact=False)))
        elif self.unilateral:  # the ground meets the relaxed tread: landing
            w = np.zeros(9)
            w[1], w[4], w[ZG], w[ONE] = 1.0, -1.0, -1.0, self.static_deflection
            guards.append(Guard(w, 1.0, 1e-13, mode._replace(contact=True)))
        if self.asymmetric:
            w = np.zeros(9)
            w[2], w[3] = 1.0, -1.0  # L'
            guards.append(Guard(w, -float(mode.damper), 1e-12, mode._replace(damper=-mode.damper)))
        travel = np.zeros(9)
        travel[0], travel[1] = 1.0, -1.0
        comp, reb = self.plant.bump_stop_compression, self.plant.bump_stop_rebound
        if mode.stop == 0:
            if comp > 0.0:
                guards.append(Guard(with_constant(travel, -comp), 1.0, 1e-13, mode._replace(stop=1)))
            if reb > 0.0:
                guards.append(Guard(with_constant(-travel, -reb), 1.0, 1e-13, mode._replace(stop=-1)))
        elif mode.stop > 0:
            guards.append(Guard(with_constant(travel, -comp), -1.0, 1e-13, mode._replace(stop=0)))
        else:
            guards.append(Guard(with_constant(-travel, -reb), -1.0, 1e-13, mode._replace(stop=0)))
        if self.limit > 0.0:  # eq 20's K_s L reaches the limit, or comes back within it
            k_s, lim = self.corner.suspension_stiffness, self.limit
            # A band of 2 eps between entering and leaving: wider than the root's error (1e-12 s x K_s L',
            # about 1e-7 N), so a switch located just short of the limit does not flip straight back.
            eps = 1e-9 * lim
            if mode.force == 0:
                guards.append(Guard(with_constant(k_s * travel, -lim), 1.0, eps, mode._replace(force=1)))
                guards.append(Guard(with_constant(-k_s * travel, -lim), 1.0, eps, mode._replace(force=-1)))
            else:
                side = float(mode.force)
                guards.append(Guard(with_constant(side * k_s * travel, -lim), -1.0, eps, mode._replace(force=0)))
        self._guards[mode] = guards
        return guards

    def run_piece(self, mode: Piece, x0: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``[z_s, z_u, v_s, v_u, delta_t]`` over a stretch in one piece (linear control only)."""
        if mode not in self._recurrences:
            self._recurrences[mode] = LinearRecurrence(self.step(mode)[:5, :5])
        e = self.step(mode)
        forcing = g[:, None] * e[:5, ZG] + s[:, None] * e[:5, SLOPE] + e[:5, ONE]
        states, end = self._recurrences[mode].run(x0[None, :], forcing[None])
        return states[0], end[0]

    def piece_ends(self, mode: Piece, part: np.ndarray, end: np.ndarray, g_all: np.ndarray, s: np.ndarray) -> int:
        """The first interval of a stretch whose start or end crosses one of the piece's switching functions."""
        first: int = part.shape[0]
        after = np.concatenate([part[1:], end[None]])
        for gd in self.guards(mode):
            w = gd.w
            base = w[SLOPE] * s + w[ONE]
            start = part @ w[:5] + w[ZG] * g_all[:-1] + base
            finish = after @ w[:5] + w[ZG] * g_all[1:] + base
            crossed = (gd.sign * start > gd.eps) | (gd.sign * finish > gd.eps)
            if crossed.any():
                first = min(first, int(crossed.argmax()))
        return first

    def initial_piece(self, y: np.ndarray) -> Piece:
        """The piece a run starts in, from its state ``[z_s, z_u, v_s, v_u, clearance]``."""
        contact = not (self.unilateral and y[4] > 0.0)
        damper = (1 if y[2] - y[3] >= 0.0 else -1) if self.asymmetric else 0
        travel = y[0] - y[1]
        stop = 0
        if self.plant.bump_stop_compression > 0.0 and travel > self.plant.bump_stop_compression:
            stop = 1
        elif self.plant.bump_stop_rebound > 0.0 and travel < -self.plant.bump_stop_rebound:
            stop = -1
        demand = self.corner.suspension_stiffness * travel  # eq 20
        force = (1 if demand > self.limit else -1 if demand < -self.limit else 0) if self.limit > 0.0 else 0
        return Piece(contact, damper, stop, force)

    def settle(self, mode: Piece, y: np.ndarray) -> Piece:
        """Take every switch whose function is already crossed at ``y`` (at most a few)."""
        for _ in range(MAX_SWITCHES):
            crossed = next((gd for gd in self.guards(mode) if gd.sign * float(gd.w @ y) > gd.eps), None)
            if crossed is None:
                return mode
            mode = self.enter(crossed.next, y)
        return mode

    def enter(self, mode: Piece, y: np.ndarray) -> Piece:
        """Enter ``mode`` at ``y``: on landing the tread is set on the ground (``y`` is updated in place)."""
        if mode.contact:  # in contact the tread sits on the ground
            y[4] = self.static_deflection + y[1] - y[ZG]
        return mode

    def advance(self, y: np.ndarray, mode: Piece) -> tuple[np.ndarray, Piece]:
        """Integrate one sample interval from ``y``, locating and taking each switch inside it."""
        left = self.dt
        for _ in range(MAX_SWITCHES):
            full = left == self.dt
            transition = self.step(mode) if full else expm(self.matrix(mode) * left)
            end = transition @ y
            crossed = [gd for gd in self.guards(mode) if gd.sign * float(gd.w @ end) > gd.eps]
            if not crossed:
                return end, mode
            m = self.matrix(mode)
            best, first, at = left, crossed[0], end
            for gd in crossed:
                tau, state = self.crossing(m, y, gd, left, end)
                if tau < best:
                    best, first, at = tau, gd, state
            y = at.copy()
            left -= best
            mode = self.settle(self.enter(first.next, y), y)
            if left <= 0.0:
                return y, mode
        return expm(self.matrix(mode) * left) @ y, mode

    @staticmethod
    def crossing(m: np.ndarray, y: np.ndarray, guard: Guard, left: float, end: np.ndarray
                 ) -> tuple[float, np.ndarray]:
        """The time [s] in [0, left] at which ``guard`` is crossed along y(t) = exp(m t) y, and the state there.

        ``end`` is y(left), where the guard is crossed. The root is found by Newton's method on the
        switching function, whose derivative along the solution is w . m y(t), from the secant of its
        two ends, inside the bracket [lo, hi] with the guard not crossed at lo and crossed at hi: a
        step that would leave the bracket, or that is not at most half the step before, bisects
        instead (as Numerical Recipes' rtsafe does). The result is
        always a time at which the guard is crossed, within 1e-12 s of the root: the first crossed
        iterate to which Newton's step is below 1e-13 s, or the crossed end of a bracket narrower than
        1e-12 s. Each iterate costs one matrix exponential; a root typically takes three, where a
        bracketing solver without the derivative took about seven.
        """
        w = guard.sign * guard.w
        f_lo = float(w @ y) - guard.eps
        if f_lo >= 0.0:
            return 0.0, y.copy()
        f_hi = float(w @ end) - guard.eps
        if not f_hi >= 0.0:  # not crossed at the end after all: the caller's test and this one agree
            return left, end
        lo, hi, at = 0.0, left, end
        tau = left * f_lo / (f_lo - f_hi)
        last = left  # the last step's length
        for _ in range(_NEWTON_STEPS):
            x = expm(m * tau) @ y
            f = float(w @ x) - guard.eps
            if f >= 0.0:
                hi, at = tau, x
            else:
                lo = tau
            slope = float(w @ (m @ x))
            step = -f / slope if slope != 0.0 else math.inf
            if f >= 0.0 and abs(step) < 1e-13:  # Newton's own estimate of the distance to the root
                return tau, x
            if hi - lo < 1e-12:
                return hi, at
            if f < 0.0 and abs(step) < 1e-13:
                step = 1e-13  # just past the root, from the side not crossed
            if lo < tau + step < hi and abs(step) <= 0.5 * last:
                tau, last = tau + step, abs(step)
            else:  # out of the bracket, or converging too slowly: bisect
                tau, last = 0.5 * (lo + hi), 0.5 * (hi - lo)
        return hi, at



def with_constant(w: np.ndarray, constant: float) -> np.ndarray:
    """A copy of the switching function ``w`` with its constant term set."""
    out = w.copy()
    out[ONE] = constant
    return out
