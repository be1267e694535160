"""The arm as a rigid body: its inertia and the orientation of the humerus in the scapula
(paper §2.1; the equations of motion are `arm_equations`, derivation docs/arm_dynamics.md).

Orientation of the humerus in the scapula (docs/arm_dynamics.md §1):
    R_SH = R_y(-theta_1) R_x(theta_2) R_SH0 R_z(theta_3)
theta_1: elevation about the scapular-plane normal -Y_S; theta_2: about the elevated
X_S axis; theta_3: axial rotation about the humeral shaft. The sequence is singular only at
theta_2 = +-90 deg, far from scapular-plane abduction (|theta_2| < 10 deg).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotations import humerus_in_scapula
from .shoulder import UPWARD_AXIS_S, ShoulderGeometry


@dataclass(frozen=True)
class ArmInertia:
    """Extended arm (De Leva 1996 composite, data SOURCES §4): 3.639 kg = 35.7 N / g."""

    mass: float = 3.6391                                  # kg
    center_of_mass_distance: float = 0.2983               # m from HH, distal along -Z_H
    inertia: tuple = (0.11716, 0.1148, 0.005755)          # kg m^2 about the COM, H axes
    gravity: float = 9.81                                 # m/s^2 along -y_T

    @property
    def center_of_mass(self) -> np.ndarray:
        return np.array([0.0, 0.0, -self.center_of_mass_distance])


def humerus_orientation(geometry: ShoulderGeometry, angles) -> tuple:
    """R_SH and the columns u1, u2, u3 (in S) of omega_rel = E(theta) theta'
    (`arm_equations.humerus_in_scapula`)."""
    first, orientation = humerus_in_scapula(geometry.humerus_rest_in_scapula,
                                            np.asarray(angles, dtype=float))
    return orientation, UPWARD_AXIS_S.copy(), first[:, 0], orientation[:, 2]


def gh_angle_jacobian_condition(geometry: ShoulderGeometry, angles) -> float:
    """|det E(theta)| of the angle-rate map; 0 at the sequence's singularity."""
    _, u1, u2, u3 = humerus_orientation(geometry, angles)
    return abs(float(np.linalg.det(np.column_stack([u1, u2, u3]))))

