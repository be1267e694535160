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

from .arm_equations import humerus_in_scapula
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


# ---- TEMPORARY: the controller's numpy reference (muscle_controller/controller.py imports
# ---- these) until the controller moves onto arm_equations; removed in this branch
from .vectors import cross  # noqa: E402


def skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class BaseMotion:
    """Scapula pose and motion in T for upward rotation beta(t), beta', beta''."""

    joint_orientation: np.ndarray     # R_TJ
    scapula_orientation: np.ndarray   # R_TS
    joint_origin: np.ndarray          # o_J in T
    joint_origin_velocity: np.ndarray
    joint_origin_acceleration: np.ndarray
    angular_velocity: np.ndarray      # Omega of the scapula, T
    angular_acceleration: np.ndarray


def base_motion(geometry: ShoulderGeometry, beta: float, beta_rate: float,
                beta_acceleration: float) -> BaseMotion:
    scapula = geometry.scapula_orientation(beta)
    lever = scapula @ geometry.joint_origin_from_pivot              # o_J - AC, in T
    origin = geometry.pivot_in_thorax + lever
    axis = geometry.upward_axis_in_thorax
    omega, omega_dot = beta_rate * axis, beta_acceleration * axis
    velocity = cross(omega, lever)
    return BaseMotion(scapula @ geometry.joint_axes_in_scapula, scapula, origin, velocity,
                      cross(omega_dot, lever) + cross(omega, velocity), omega, omega_dot)


@dataclass
class ArmKinematics:
    """Everything the equations of motion need at one (t, q, q'), vectors in T."""

    head_position: np.ndarray         # HH in T
    humerus_orientation: np.ndarray   # R_TH
    angular_velocity: np.ndarray      # omega of the humerus in T
    relative_angular_velocity_in_joint: np.ndarray
    com_offset: np.ndarray            # rho_c = R_TH c_H
    com_velocity: np.ndarray
    head_jacobian: np.ndarray         # J_p (3 x 6)
    rotation_jacobian: np.ndarray     # J_w (3 x 6)
    com_jacobian: np.ndarray          # J_c (3 x 6)
    angular_bias: np.ndarray          # b_w
    com_bias: np.ndarray              # b_c
    base: BaseMotion


def arm_kinematics(geometry: ShoulderGeometry, inertia: ArmInertia, base: BaseMotion, q,
                   q_rate) -> ArmKinematics:
    angles, rates = q[:3], q_rate[:3]
    translation, translation_rate = q[3:], q_rate[3:]
    orientation_s, u1, u2, u3 = humerus_orientation(geometry, angles)
    scapula, joint = base.scapula_orientation, base.joint_orientation
    omega_base = base.angular_velocity

    e_matrix = scapula @ np.array([u1, u2, u3]).T                 # omega_rel = E theta'
    relative_omega_s = rates[0] * u1 + rates[1] * u2 + rates[2] * u3
    relative_omega = scapula @ relative_omega_s
    omega = omega_base + relative_omega
    relative_bias_s = rates[1] * cross(rates[0] * u1, u2) + rates[2] * cross(
        rates[0] * u1 + rates[1] * u2, u3)
    angular_bias = (base.angular_acceleration + cross(omega_base, relative_omega)
                    + scapula @ relative_bias_s)

    head_offset = joint @ translation                              # R_TJ r
    head_rate = joint @ translation_rate                           # R_TJ r'
    head_position = base.joint_origin + head_offset
    base_drift = base.joint_origin_velocity + cross(omega_base, head_offset)
    head_velocity = base_drift + head_rate
    head_bias = (base.joint_origin_acceleration + cross(base.angular_acceleration, head_offset)
                 + cross(omega_base, cross(omega_base, head_offset))
                 + 2.0 * cross(omega_base, head_rate))

    humerus = scapula @ orientation_s
    com_offset = humerus @ inertia.center_of_mass
    com_velocity = head_velocity + cross(omega, com_offset)
    com_bias = head_bias + cross(angular_bias, com_offset) + cross(omega, cross(omega, com_offset))

    rotation_jacobian = np.zeros((3, 6))
    rotation_jacobian[:, :3] = e_matrix
    head_jacobian = np.zeros((3, 6))
    head_jacobian[:, 3:] = joint
    com_jacobian = head_jacobian - skew(com_offset) @ rotation_jacobian
    return ArmKinematics(head_position, humerus, omega, joint.T @ relative_omega, com_offset,
                         com_velocity, head_jacobian, rotation_jacobian, com_jacobian,
                         angular_bias, com_bias, base)


def inertia_in_thorax(inertia: ArmInertia, humerus_orientation) -> np.ndarray:
    return (humerus_orientation * np.asarray(inertia.inertia)) @ humerus_orientation.T


def equations_of_motion(inertia: ArmInertia, kinematics: ArmKinematics) -> tuple:
    """Mass matrix M (6 x 6) and bias h (6,) of M q'' + h = Q (paper eq. 6 left side)."""
    body_inertia = inertia_in_thorax(inertia, kinematics.humerus_orientation)
    jc, jw = kinematics.com_jacobian, kinematics.rotation_jacobian
    omega = kinematics.angular_velocity
    mass_matrix = inertia.mass * (jc.T @ jc) + jw.T @ body_inertia @ jw
    gravity = np.array([0.0, -inertia.gravity, 0.0])
    bias = (inertia.mass * (jc.T @ (kinematics.com_bias - gravity))
            + jw.T @ (body_inertia @ kinematics.angular_bias
                      + cross(omega, body_inertia @ omega)))
    return mass_matrix, bias


def generalized_force(kinematics: ArmKinematics, force_in_joint, moment_in_joint) -> np.ndarray:
    """Q of a force at HH and a moment about HH, both in J (paper eq. 3)."""
    joint = kinematics.base.joint_orientation
    return (kinematics.head_jacobian.T @ (joint @ force_in_joint)
            + kinematics.rotation_jacobian.T @ (joint @ moment_in_joint))


