"""The paper's motion (source 0): scapular-plane abduction by the quintic profile, the
rhythm and the axial-rotation ratio (Sarshari et al. 2017 §2.4): q_rd, q'_rd, q''_rd of
eq. 12 and beta with its time derivatives 1..6, all from `common.motion.desired_motion`
(the arm's and the controller's own formulas: jets for q_rd, Faa di Bruno for beta)."""
from __future__ import annotations

import numpy as np

from ..common.motion import DesiredMotion
from ..common.shoulder import AbductionProfile, ShoulderGeometry
from .sample import OUTPUT_NAMES, SCAPULA_AT_REST, MotionSample


class PaperMotion:
    """q_rd(t) (eq. 12) and beta(t) with its derivatives up to SCAPULA_ORDER."""

    def __init__(self, geometry: ShoulderGeometry, profile: AbductionProfile,
                 axial_rotation_per_elevation: float, plane: int, scapula_moves: bool):
        self.profile, self.scapula_moves = profile, scapula_moves
        self.desired = DesiredMotion(geometry, profile, axial_rotation_per_elevation, plane)

    def scapula(self, time: float) -> tuple:
        """beta(t) and its derivatives 1..SCAPULA_ORDER (0 when the scapula does not move)."""
        if not self.scapula_moves:
            return SCAPULA_AT_REST
        return tuple(self.profile.scapula_derivatives(time).tolist())

    def values(self, time: float) -> np.ndarray:
        """The FMU's outputs at `time` in OUTPUT_NAMES' order (q_rd, q'_rd, q''_rd, HT, beta
        and its derivatives); ValueError where theta_2 cannot reach HT."""
        angles, elevation, beta = self.desired.sample(time)
        return np.concatenate((angles.ravel(), elevation[:1],
                               beta if self.scapula_moves else SCAPULA_AT_REST))

    def outputs(self, time: float) -> dict:
        """The FMU's output values by name."""
        return dict(zip(OUTPUT_NAMES, self.values(time).tolist()))

    def __call__(self, time: float) -> MotionSample:
        angles, elevation, beta = self.desired.sample(time)
        return MotionSample(angles[0], angles[1], angles[2], float(elevation[0]),
                            tuple(beta.tolist()) if self.scapula_moves else SCAPULA_AT_REST)
