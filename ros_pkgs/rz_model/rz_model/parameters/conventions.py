"""Sign conventions: the one place they are stated.

The paper's eqs 3-5 and 15 are written with the vertical coordinate **positive
downward**: eq 5, ``R_z = R_z,s + K_tg (z_u - z_g) + C_tg (z_u' - z_g')``, only
raises the normal reaction when the wheel moves *down* into the ground if z
grows downward.  The model library therefore works in these *paper
coordinates*:

* ``z_s``, ``z_u``: displacement of the sprung and unsprung mass from static
  equilibrium [m], positive downward.
* ``z_g``: ground displacement under the tire [m], positive downward, so a bump
  of height ``h`` (REP 103, z up) is ``z_g = -h``.
* ``L = z_s - z_u`` (eq 14) [m]: suspension travel, positive in compression
  (the body moves toward the wheel).
* ``F_sd`` (eq 17) [N]: suspension damper/actuator force acting on the sprung
  mass, positive downward.  A passive damper gives ``F_sd = -C_s L'``.
* ``R_z`` [N]: normal reaction of the ground on the tire, positive when the
  ground pushes the wheel up.  It is a magnitude along the contact normal, so
  it has the same sign in both conventions.

Everything that leaves the library for ROS (heights, vertical velocities and
accelerations) is converted to REP 103 (z up) with the functions below; the
travel ``L`` and the reaction ``R_z`` keep their meaning, and force.z of a
``WrenchStamped`` in a z-up contact frame is ``+R_z``.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

__all__ = ["height_from_paper", "paper_from_height"]

ArrayT = TypeVar("ArrayT", float, np.ndarray)


def height_from_paper(z_down: ArrayT) -> ArrayT:
    """Convert a paper-coordinate displacement (down positive) to a REP 103 height (up positive)."""
    return -z_down


def paper_from_height(height_up: ArrayT) -> ArrayT:
    """Convert a REP 103 height (up positive) to a paper-coordinate displacement (down positive)."""
    return -height_up
