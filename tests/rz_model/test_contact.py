"""Unilateral tire-ground contact: lift-off, flight and landing, against closed forms and solve_ivp.

The oracles are written here from Newton's law, independently of the library: the flight
phase of a wheel whose ground drops away is the centre of mass in free fall plus the
suspension's own overdamped relative motion, and the whole drop (flight, landing, contact)
is integrated by ``solve_ivp`` with its own event location.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness
from rz_model.physics.drive import drive
from rz_model.physics.dynamics import CornerModel
from rz_model.physics.inverse import normal_reaction_active, normal_reaction_passive
from rz_model.physics.scenario import Scenario
from rz_model.physics.terrain import TerrainParams

pytestmark = pytest.mark.offline

CORNER = CornerParams()
RATE = 1000.0
M_S, M_U = CORNER.sprung_mass, CORNER.unsprung_mass
K_S, C_S = CORNER.suspension_stiffness, CORNER.suspension_damping
K, C = tire_ground_stiffness(CORNER), tire_ground_damping(CORNER)
R_ZS = static_normal_reaction(CORNER)
DELTA_S = R_ZS / K  # static tire-ground deflection [m]
DROP = 0.6  # the ground falls away by more than the static deflection (0.43 m): a real flight
N = 1200


def _drop_ground() -> np.ndarray:
    ground = np.zeros(N + 1)
    ground[11:] = DROP  # down positive: the ground falls away over interval 10
    return ground


def _free_flight(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """z_s, z_u of the corner released at rest at t = 0 with no ground: closed form."""
    m = M_S + M_U
    m_r = M_S * M_U / m
    z_c = 0.5 * (R_ZS / m) * t**2  # the centre of mass falls freely: R_z,s / m = g
    # L'' = -(K_s L + C_s L') / m_r - R_z,s / m_u, L(0) = L'(0) = 0: overdamped, two real roots
    l_eq = -m_r * R_ZS / (M_U * K_S)
    roots = np.roots([1.0, C_S / m_r, K_S / m_r])
    a = np.linalg.solve(np.array([[1.0, 1.0], roots]), np.array([-l_eq, 0.0]))
    travel = l_eq + a[0] * np.exp(roots[0] * t) + a[1] * np.exp(roots[1] * t)
    return z_c + M_U / m * travel, z_c - M_S / m * travel


def test_flight_is_the_closed_form_free_fall_and_r_z_is_zero() -> None:
    traj = CornerModel(CORNER, SuspensionParams(), RATE).simulate(_drop_ground())
    flying = ~traj.in_contact
    first = int(np.argmax(flying))
    assert first == 10  # the force would go negative at once as the ground drops away
    last = first + int(np.argmax(traj.in_contact[first:])) - 1
    assert last - first > 100  # about 0.2 s of flight
    assert np.all(traj.normal_reaction[flying] == 0.0)
    assert np.all(traj.normal_reaction >= 0.0)
    t = traj.time[first:last + 1] - traj.time[first]
    z_s, z_u = _free_flight(t)
    assert np.abs(traj.z_s[first:last + 1] - z_s).max() <= 1e-9
    assert np.abs(traj.z_u[first:last + 1] - z_u).max() <= 1e-9
    # no ground force: the centre of mass falls at g
    accel = (M_S * traj.a_s + M_U * traj.a_u)[first:last + 1] / (M_S + M_U)
    assert np.abs(accel - CORNER.gravity).max() <= 1e-9


def _oracle(t_eval: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The drop by solve_ivp: flight from rest at t = 10 ms, the tread relaxing, landing, then contact."""
    def flight(t: float, y: np.ndarray) -> np.ndarray:
        z_s, z_u, v_s, v_u, tread = y
        susp = K_S * (z_u - z_s) + C_S * (v_u - v_s)
        return np.array([v_s, v_u, susp / M_S, (-susp + R_ZS) / M_U, -K / C * tread])

    def contact(t: float, y: np.ndarray) -> np.ndarray:
        z_s, z_u, v_s, v_u = y
        susp = K_S * (z_u - z_s) + C_S * (v_u - v_s)
        return np.array([v_s, v_u, susp / M_S, (-susp - K * (z_u - DROP) - C * v_u) / M_U])

    def landing(t: float, y: np.ndarray) -> float:
        return DELTA_S + y[1] - DROP - y[4]
    landing.terminal = True  # type: ignore[attr-defined]
    landing.direction = 1.0  # type: ignore[attr-defined]

    t0 = 0.010
    tol = {"rtol": 1e-11, "atol": 1e-13}
    up = solve_ivp(flight, (t0, t_eval[-1]), [0, 0, 0, 0, DELTA_S], events=landing, dense_output=True, **tol)
    t_land = float(up.t_events[0][0])
    down = solve_ivp(contact, (t_land, t_eval[-1]), up.y_events[0][0][:4], dense_output=True, **tol)
    out = np.zeros((4, t_eval.size))
    r_z = np.full(t_eval.size, R_ZS)
    for i, t in enumerate(t_eval):
        if t < t0:
            continue
        if t < t_land:
            out[:, i] = up.sol(t)[:4]
            r_z[i] = 0.0
        else:
            out[:, i] = down.sol(t)
            r_z[i] = R_ZS + K * (out[1, i] - DROP) + C * out[3, i]
    return out, r_z


def test_lift_off_flight_and_landing_match_solve_ivp_with_events() -> None:
    traj = CornerModel(CORNER, SuspensionParams(), RATE).simulate(_drop_ground())
    ref, r_ref = _oracle(traj.time)
    for i, name in enumerate(("z_s", "z_u", "v_s", "v_u")):
        scale = np.abs(ref[i]).max()
        assert np.abs(getattr(traj, name) - ref[i]).max() <= 1e-7 * scale, name
    # R_z: 0 in flight, then eq 5 from the landing on: continuous in the state, never negative
    landing = int(np.argmax(traj.in_contact[10:])) + 10
    assert np.abs(traj.normal_reaction - r_ref)[11:].max() <= 1e-6 * R_ZS
    assert 0.0 < traj.normal_reaction[landing] < 0.2 * R_ZS  # the ground takes the wheel back gently
    assert np.all(np.diff(traj.z_u[landing - 3:landing + 3]) > 0)  # no jump in position


def test_linear_contact_is_the_paper_bilateral_eq_5() -> None:
    linear = dataclasses.replace(CORNER, contact="linear")
    traj = CornerModel(linear, SuspensionParams(), RATE).simulate(_drop_ground())
    assert traj.in_contact.all()
    assert traj.normal_reaction.min() < -0.5 * R_ZS  # the ground pulls the wheel down
    expected = R_ZS + K * (traj.z_u - traj.z_g) + C * (traj.v_u - traj.zg_dot)  # eq 5
    assert np.array_equal(traj.normal_reaction, expected)


def _rough(mode: str, terrain_class: str, seconds: float = 30.0, seed: int = 0):
    scenario = Scenario(suspension=SuspensionParams(mode=mode),
                        terrain=TerrainParams(terrain_class=terrain_class, seed=seed, length=600.0))
    return drive(scenario, seconds).trajectory


@pytest.mark.parametrize("terrain_class", ["G", "H"])
@pytest.mark.parametrize("mode", ["passive", "active", "semi_active"])
def test_r_z_is_never_negative_and_eq_5_and_15_hold_on_rough_ground(mode: str, terrain_class: str) -> None:
    traj = _rough(mode, terrain_class)
    r = traj.normal_reaction
    flight = 1.0 - traj.in_contact.mean()
    print(f"class {terrain_class} {mode}: in flight {100 * flight:.2f} % of the time, R_z min {r.min():.0f} N, "
          f"max {r.max():.0f} N")
    assert r.min() >= 0.0
    assert np.all(r[~traj.in_contact] == 0.0)
    assert flight > (0.002 if terrain_class == "G" else 0.05)
    inside = traj.in_contact
    eq5 = R_ZS + K * (traj.z_u - traj.z_g) + C * (traj.v_u - traj.zg_dot)
    assert np.abs((eq5 - r)[inside]).max() <= 1e-6 * R_ZS  # eq 5 in contact
    # eq 15 / eq 19 (Newton's law for the corner) hold in contact and in flight alike, with the true R_z
    if mode == "passive":
        recovered = normal_reaction_passive(CORNER, traj.travel, traj.travel_rate, traj.travel_acceleration)
    else:
        recovered = normal_reaction_active(CORNER, traj.travel, traj.travel_acceleration, traj.damper_force)
    assert np.abs(recovered - r).max() <= 1e-6 * R_ZS


@pytest.mark.parametrize("mode", ["passive", "active", "semi_active"])
def test_block_by_block_equals_one_run_through_lift_offs(mode: str) -> None:
    scenario = Scenario(suspension=SuspensionParams(mode=mode), terrain=TerrainParams(terrain_class="H", length=200.0))
    whole = drive(scenario, 6.0).trajectory
    assert not whole.in_contact.all()
    model = CornerModel(scenario.corner, scenario.suspension, scenario.rate_hz)
    ground = np.concatenate([whole.z_g, [whole.z_g[-1] + whole.zg_dot[-1] * whole.dt]])
    parts, state = [], None
    for start in range(0, whole.z_g.size, 250):
        part = model.simulate(ground[start:start + 251], state)
        parts.append(part)
        state = part.final_state
    joined = np.concatenate([p.normal_reaction for p in parts])
    assert np.abs(joined - whole.normal_reaction).max() <= 1e-6 * R_ZS
    assert np.array_equal(np.concatenate([p.in_contact for p in parts]), whole.in_contact)
    batch = model.simulate(np.stack([ground, ground[::-1]]))
    assert np.abs(batch.normal_reaction[0] - whole.normal_reaction).max() <= 1e-6 * R_ZS


@pytest.mark.parametrize("seed", range(40))
def test_a_switch_is_located_where_a_bracketing_solver_puts_it(seed: int) -> None:
    """PiecewiseCorner.crossing (Newton's method, from the secant) against scipy's brentq on the same
    switching function along the exact solution: the same time to 1e-12 s, and the state there."""
    from scipy.optimize import brentq

    from rz_model.physics.matrix_exp import expm
    from rz_model.physics.pieces import ONE, ZG, Guard, Piece, PiecewiseCorner

    model = CornerModel(CornerParams(), SuspensionParams(mode="active"), 1000.0)
    pieces: PiecewiseCorner = model._pieces  # the piece machinery itself
    rng = np.random.default_rng(seed)
    mode = Piece(contact=True, damper=0, stop=0, force=int(rng.integers(-1, 2)))
    m = pieces.matrix(mode)
    y = np.array([*rng.normal(0.0, 0.02, 2), *rng.normal(0.0, 0.5, 2), 0.01, 0.0, rng.normal(0.0, 0.2), 0.0, 1.0])
    left = float(rng.uniform(2e-4, 1e-3))
    end = expm(m * left) @ y
    w = rng.normal(size=9)
    w[ZG] = w[ONE] = 0.0
    start, finish = float(w @ y), float(w @ end)
    sign = 1.0 if finish > start else -1.0
    w[ONE] = -0.5 * (start + finish)  # crossed half-way in value: inside the interval
    guard = Guard(w, sign, 1e-13, mode)
    tau, state = pieces.crossing(m, y, guard, left, expm(m * left) @ y)

    def excess(t: float) -> float:
        return sign * float(w @ (expm(m * t) @ y)) - guard.eps

    want = brentq(excess, 0.0, left, xtol=1e-15, rtol=1e-15)
    assert 0.0 < tau <= left and abs(tau - want) < 1e-12
    assert np.allclose(state, expm(m * tau) @ y, rtol=1e-12, atol=1e-15)
    assert sign * float(w @ state) - guard.eps >= 0.0  # the guard is crossed there: the switch is taken
