"""What a parameter set gives at rest: the static load, its limits and the corner's two natural frequencies.

``rz check-params`` prints these before anything runs, so that a user fitting the suite to a
vehicle can hold them against what is known of it (the axle load on a scale, the ride and
wheel-hop frequencies of the suspension's data sheet).  Every figure comes from the functions
the observer and the monitor use: R_z,s from :func:`~rz_model.physics.coupling.static_normal_reaction`,
W_s and R_z^min from :meth:`~rz_model.monitoring.boundaries.BoundaryTable.static_boundaries`, the steering
limit from :func:`~rz_model.soil.traction.steering_limit`, and mu_px from
:func:`~rz_model.physics.scenario.static_peak_friction` unless a value is given.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction, tire_ground_stiffness
from rz_model.physics.scenario import Scenario, static_peak_friction
from rz_model.soil.traction import steering_limit

__all__ = ["StaticFigures", "natural_frequencies", "static_figures"]


class StaticFigures(NamedTuple):
    """The static figures of one corner (SI units).

    Attributes:
        static_reaction: R_z,s = (m_s + m_u) g [N].
        bearing_capacity: W_s at R_z,s [N] (eqs 10-11 at the static sinkage).
        minimum_reaction: R_z^min at R_z,s and ``peak_friction`` [N] (eq 13).
        steering_limit: The steering fraction (0.2 by default) of R_z,s [N].
        peak_friction: The mu_px behind R_z^min [-].
        body_frequency: The lower undamped natural frequency of the two-mass corner [Hz].
        wheel_hop_frequency: The higher one [Hz].
    """

    static_reaction: float
    bearing_capacity: float
    minimum_reaction: float
    steering_limit: float
    peak_friction: float
    body_frequency: float
    wheel_hop_frequency: float


def natural_frequencies(corner: CornerParams) -> tuple[float, float]:
    """(body, wheel-hop) undamped natural frequencies [Hz] of the corner of Fig. 1.

    The sprung mass on K_s, the unsprung mass between K_s and the tire and ground in series,
    K_tg (eq 1): the eigenvalues of ``M^-1 K`` with ``M = diag(m_s, m_u)`` and
    ``K = [[K_s, -K_s], [-K_s, K_s + K_tg]]`` are the squared angular frequencies.
    """
    k_s, k_tg = corner.suspension_stiffness, tire_ground_stiffness(corner)
    mass = np.diag([corner.sprung_mass, corner.unsprung_mass])
    stiffness = np.array([[k_s, -k_s], [-k_s, k_s + k_tg]])
    omega_squared = np.sort(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real)
    body, hop = (math.sqrt(max(float(w), 0.0)) / (2.0 * math.pi) for w in omega_squared)
    return body, hop


def static_figures(scenario: Scenario, peak_friction: float = 0.0) -> StaticFigures:
    """The static figures of ``scenario``'s corner; ``peak_friction`` 0 takes the monitor's default mu_px.

    Raises:
        SinkageError: The soil cannot carry R_z,s under this tire (no static sinkage).
    """
    mu = peak_friction or static_peak_friction(scenario)
    table = BoundaryTable(scenario.corner, scenario.tire, scenario.soil, scenario.traction)
    w_s, r_min = table.static_boundaries(mu)
    static = static_normal_reaction(scenario.corner)
    body, hop = natural_frequencies(scenario.corner)
    return StaticFigures(static, w_s, r_min, steering_limit(static, scenario.traction), float(mu), body, hop)
