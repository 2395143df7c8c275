"""What ``rz report`` draws and tabulates: one drive per suspension mode, and the figures' common data.

:mod:`rz_bringup.report` builds a :class:`ReportData` from a bag, :mod:`rz_bringup.report_figures`
draws it; both import these types from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rz_model.physics.drive import Drive
from rz_model.physics.inverse import RequiredDamping
from rz_model.physics.scenario import Scenario
from rz_model.reference.spectrum import Peak

__all__ = ["ReportData", "Run"]


@dataclass(frozen=True)
class Run:
    """One drive in one suspension mode, recorded or simulated, on a common time axis from the drive's start.

    Attributes:
        mode: Suspension mode name.
        simulated: True if simulated with the library, False if read from the bag.
        time: Sample times of ``r_z`` [s].
        r_z: R_z [N]: the estimate of a recorded run, the true R_z of eq 5 of a simulated one.
        truth_time: Sample times of ``truth`` [s].
        truth: Ground-truth R_z [N] (the bag's, or the simulated one again).
        accel_time: Sample times of the accelerations [s].
        sprung_accel: Sprung-mass acceleration [m/s^2], z up.
        unsprung_accel: Unsprung-mass acceleration [m/s^2], z up.
        bearing: W_s at each ``r_z`` sample [N].
        minimum: R_z^min at each ``r_z`` sample, from the recorded mu_px [N].
        peaks: The two dominant spectral peaks of ``truth`` (fig 13).
        paper_peaks: ``truth`` read as the paper reads its fig 13
            (:func:`rz_model.reference.spectrum.fig13_reading`): its first 10 s, one peak for each of the paper's.
        paper_seconds: The length of that reading [s]: the drive's, if under 10 s.
    """

    mode: str
    simulated: bool
    time: np.ndarray
    r_z: np.ndarray
    truth_time: np.ndarray
    truth: np.ndarray
    accel_time: np.ndarray
    sprung_accel: np.ndarray
    unsprung_accel: np.ndarray
    bearing: np.ndarray
    minimum: np.ndarray
    peaks: tuple[Peak, ...] = ()
    paper_peaks: tuple[Peak, ...] = ()
    paper_seconds: float = 0.0

    @property
    def label(self) -> str:
        """Legend label: the mode and where it comes from."""
        return f"{self.mode.replace('_', '-')} ({'simulated' if self.simulated else 'recorded'})"


@dataclass(frozen=True)
class ReportData:
    """Everything the figures and the table show.

    Attributes:
        bag: The bag directory.
        corner: Corner name (``fl``, ...).
        scenario: The corner's scenario from ``params.yaml``.
        rate_hz: Sample rate [Hz].
        offset: Track position at t = 0 [m].
        profile: A simulated drive of the recorded mode (terrain under the tire at 1 kHz, for fig 5).
        recorded_ground: (distance [m], ground height [m] z up) from the bag's ground truth state.
        recorded_friction: (distance [m], mu_px rows min/mean/max) from the bag.
        passive: The passive run.
        variable: The semi-active or active run.
        held_still: Required C_s (eq 16) and F_sd (eq 20) over the simulated active drive.
        held_still_dt: Sample interval of ``held_still`` [s].
        static_bearing: W_s at R_z,s [N].
        static_minimum: R_z^min at R_z,s and the static mu_px [N].
        steering_limit: 0.2 R_z,s [N].
        static_reaction: R_z,s [N].
        estimator_rms: RMS of estimate - ground truth [N] (NaN without both).
        replay_error: Largest |library R_z - bag ground truth| of the recorded mode [N].
    """

    bag: Path
    corner: str
    scenario: Scenario
    rate_hz: float
    offset: float
    profile: Drive
    recorded_ground: tuple[np.ndarray, np.ndarray]
    recorded_friction: tuple[np.ndarray, np.ndarray]
    passive: Run
    variable: Run
    held_still: RequiredDamping
    held_still_dt: float
    static_bearing: float
    static_minimum: float
    steering_limit: float
    static_reaction: float
    estimator_rms: float
    replay_error: float

    @property
    def runs(self) -> tuple[Run, Run]:
        """(passive, variable)."""
        return self.passive, self.variable
