"""The paper's motion (source 0): scapular-plane abduction by the quintic profile, the
rhythm and the axial-rotation ratio (Sarshari et al. 2017 §2.4; common.shoulder and
common.motion, whose arithmetic is reused so that q_rd, q'_rd, q''_rd and beta, beta',
beta'' are bit-identical to what the controller and the arm computed themselves)."""
from __future__ import annotations

from ..common.motion import DesiredMotion
from ..common.shoulder import AbductionProfile, ShoulderGeometry
from .derivatives import compose, elevation_derivatives, rhythm_derivatives
from .sample import SCAPULA_AT_REST, MotionSample


class PaperMotion:
    """q_rd(t) (eq. 12) and beta(t) with its derivatives up to SCAPULA_ORDER."""

    def __init__(self, geometry: ShoulderGeometry, profile: AbductionProfile,
                 axial_rotation_per_elevation: float, plane: int, scapula_moves: bool):
        self.profile, self.scapula_moves = profile, scapula_moves
        self.desired = DesiredMotion(geometry, profile, axial_rotation_per_elevation, plane)

    def scapula(self, time: float, elevation=None) -> tuple:
        """beta(t) and its derivatives 1..SCAPULA_ORDER (0 when the scapula does not move);
        `elevation`: `elevation_derivatives` at `time`, if already at hand. Orders 0-2 with
        `AbductionProfile.scapula`'s arithmetic (the same bits)."""
        if not self.scapula_moves:
            return SCAPULA_AT_REST
        if elevation is None:
            elevation = elevation_derivatives(self.profile, time)
        rhythm = rhythm_derivatives(elevation[0], self.profile.rhythm)
        (beta, slope, bend), (_, rate, curvature) = rhythm[:3], elevation[:3]
        higher = compose(rhythm, elevation)
        return (beta, slope * rate, bend * rate ** 2 + slope * curvature, *higher[3:])

    def __call__(self, time: float) -> MotionSample:
        angles, rates, accelerations = self.desired(time)
        elevation = elevation_derivatives(self.profile, time)
        return MotionSample(angles, rates, accelerations, elevation[0],
                            self.scapula(time, elevation))
