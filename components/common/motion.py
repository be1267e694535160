"""Desired GH trajectory of scapular-plane abduction: q_rd(t) of eq. 12 (paper §2.4).

The arm is elevated in the *thorax's* scapular plane: the vertical plane through the
horizontal line of the data set's scapular plane (X_S-Z_S), 28.5 deg anterior of the
frontal plane. The humeral shaft makes the thoracohumeral elevation HT(t) with the
downward vertical in that plane, the scapula follows the rhythm beta(HT), and the axial
rotation is theta_3 = ratio x HT. This is the EPFL code's convention as well: its humerus is
elevated by thorax Euler angles (TOOLBOX_Kinematics/KINEMATICS_TOOL_build_motion.m), so the
arm moves in a vertical plane and hangs vertically at HT = 0.

The data set's scapular-plane normal Y_S is tilted 8.9 deg from the horizontal; rotating
about it (`DATA_SCAPULAR_PLANE`, theta_2 = 0, the VHP rest pose at HT = 0) moves the arm in
a tilted plane, where gravity keeps a constant 1.8 N m out-of-plane torque that the
posterior deltoid has to hold. It is kept as an option to compare with, and so is the
vertical plane through the Terrier et al. 2014 scapular plane (S1-AI-TS, the frame of the
data set's glenoid version; `TERRIER_SCAPULAR_PLANE`, 51 deg anterior of the frontal plane).
"""
from __future__ import annotations

import math

import numpy as np

from .shoulder import (AbductionProfile, ShoulderGeometry, rotation_x, scapula_rotation,
                       shoulder_geometry)

THORAX_SCAPULAR_PLANE, DATA_SCAPULAR_PLANE, TERRIER_SCAPULAR_PLANE = 0, 1, 2
ELEVATION_PLANES = {
    THORAX_SCAPULAR_PLANE: "vertical plane through the scapular plane's horizontal line",
    DATA_SCAPULAR_PLANE: "about the data set's scapular-plane normal (tilted 8.9 deg)",
    TERRIER_SCAPULAR_PLANE: "vertical plane through the Terrier 2014 scapular plane"}
UP = np.array([0.0, 1.0, 0.0])               # y_T, superior
STENCIL_STEP = 1e-3                          # rad of HT, 5-point derivatives (error < 1e-9)


def elevation_direction(geometry: ShoulderGeometry,
                        plane: int = THORAX_SCAPULAR_PLANE) -> np.ndarray:
    """Horizontal, lateral unit vector of a scapular plane at rest, in T: the data set's
    (X_S-Z_S, i.e. TS-AA-AI) or, for TERRIER_SCAPULAR_PLANE, S1-AI-TS."""
    normal = geometry.scapula_rest_in_thorax @ (
        geometry.terrier_plane_normal_in_scapula if plane == TERRIER_SCAPULAR_PLANE
        else np.array([0.0, 1.0, 0.0]))
    direction = np.cross(UP, normal)
    direction /= np.linalg.norm(direction)
    return direction if direction[2] > 0.0 else -direction


def shaft_elevation(humerus_in_thorax) -> float:
    """Thoracohumeral elevation: angle between the humeral shaft (distal, -Z_H) and the
    downward vertical of T [rad]."""
    distal = -np.asarray(humerus_in_thorax)[:, 2]
    return math.atan2(math.hypot(distal[0], distal[2]), -distal[1])


def gh_angles_for_elevation(geometry: ShoulderGeometry, elevation: float,
                            upward_rotation: float, direction=None) -> tuple:
    """(theta_1, theta_2) that put the shaft at `elevation` in the vertical plane through
    the horizontal `direction` (default: the thorax's scapular plane), the scapula rotated
    upward by `upward_rotation` (sequence of docs/arm_dynamics.md: theta_3 turns about the
    shaft and leaves it in place)."""
    if direction is None:
        direction = elevation_direction(geometry)
    proximal = math.cos(elevation) * UP - math.sin(elevation) * direction
    target = geometry.scapula_orientation(upward_rotation).T @ proximal        # Z_H in S
    rest = geometry.humerus_rest_in_scapula[:, 2]
    # R_x(theta_2) keeps x and sets y = r cos(theta_2 + phi); R_y(-theta_1) keeps y
    radius, phase = math.hypot(rest[1], rest[2]), math.atan2(rest[2], rest[1])
    if abs(target[1]) > radius:
        raise ValueError(f"elevation {elevation} rad is out of reach of theta_2")
    theta_2 = math.acos(target[1] / radius) - phase
    turned = rotation_x(theta_2) @ rest
    theta_1 = math.atan2(turned[0], turned[2]) - math.atan2(target[0], target[2])
    return math.remainder(theta_1, 2.0 * math.pi), theta_2


class DesiredMotion:
    """q_rd, q'_rd, q''_rd of the rotations at time t (eq. 12)."""

    def __init__(self, geometry: ShoulderGeometry, profile: AbductionProfile,
                 axial_rotation_per_elevation: float = 0.0,
                 plane: int = THORAX_SCAPULAR_PLANE):
        if plane not in ELEVATION_PLANES:
            raise ValueError(f"plane must be one of {sorted(ELEVATION_PLANES)}, got {plane}")
        self.geometry, self.profile = geometry, profile
        self.axial_ratio, self.plane = axial_rotation_per_elevation, plane
        self.direction = elevation_direction(geometry, plane)

    def angles_at(self, elevation: float) -> np.ndarray:
        """(theta_1, theta_2, theta_3) for a thoracohumeral elevation [rad]."""
        beta = scapula_rotation(elevation, self.profile.rhythm)[0]
        if self.plane == DATA_SCAPULAR_PLANE:
            first, second = elevation - beta, 0.0
        else:
            first, second = gh_angles_for_elevation(self.geometry, elevation, beta,
                                                    self.direction)
        return np.array([first, second, self.axial_ratio * elevation])

    def __call__(self, time: float) -> tuple:
        elevation, rate, curvature = self.profile.elevation(time)
        if rate == 0.0 and curvature == 0.0:          # at rest: no stencil needed
            return self.angles_at(elevation), np.zeros(3), np.zeros(3)
        h = STENCIL_STEP
        m2, m1, p1, p2 = (self.angles_at(elevation + k * h) for k in (-2, -1, 1, 2))
        centre = self.angles_at(elevation)
        slope = (m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * h)
        bend = (-m2 + 16.0 * m1 - 30.0 * centre + 16.0 * p1 - p2) / (12.0 * h * h)
        return centre, slope * rate, bend * rate ** 2 + slope * curvature


# the arm hanging vertically (HT = 0, scapula at rest); the humerus orientation in S does not
# depend on the sphere radii
HANGING_GH_ANGLES = (*gh_angles_for_elevation(shoulder_geometry(0.032, 0.030), 0.0, 0.0), 0.0)
