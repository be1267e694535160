"""Computed-torque muscle controller (paper §2.3, eqs. 9-13, Fig. 3).

The rotations follow the desired trajectory q_rd(t) and the scapula moves as the inputs
say (both from the MotionProfile FMU, sampled with the other inputs):

    v      = q''_rd - 2 lambda (q'_r - q'_rd) - lambda^2 (q_r - q_rd)            (eq. 12)
    tau_r  = [M(q) (v, 0) + h(q, q') - Q_contact]_r   = M11 v + L_r               (eqs. 9-10)
    W_g f  = tau_r,  f from the static optimisation                              (eq. 13)

with the controller's own copy of the arm model (`common.rigid_body`) and the measured
contact wrench. The translations are left free (q''_t = 0 in the feedforward: head
accelerations reach the rotations through the inertial coupling, which is why the rates in
the feedback are low-passed, docs/parameters.md). In 3-DOF mode the head is seated and the
joint reaction is kept inside the stability cone.
"""
from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter as clock

import numpy as np

from ..common.rigid_body import (ArmInertia, arm_kinematics, base_motion, equations_of_motion,
                                 generalized_force)
from ..common.shoulder import ShoulderGeometry
from .muscles import DEFAULT_SET, MUSCLES, muscle_geometry, muscle_properties
from .static_optimization import StaticOptimization, stability_cone


# a sample's inputs packed (`ComputedTorqueController.sample`, `kernels.sample`): theta,
# theta', r_HH, r_HH' (J), the contact's and the other known loads' force and moment (J,
# about HH), q_rd, q'_rd, q''_rd (eq. 12), beta, beta', beta''
(ANGLES, ANGLE_RATES, HEAD_POSITION, HEAD_VELOCITY, CONTACT_FORCE, CONTACT_MOMENT,
 EXTERNAL_FORCE, EXTERNAL_MOMENT, DESIRED_ANGLES, DESIRED_RATES, DESIRED_ACCELERATIONS,
 SCAPULA_MOTION, INPUTS_SIZE) = range(0, 39, 3)


def pack_inputs(q, q_rate, force, moment, desired, scapula) -> np.ndarray:
    """A sample's inputs of (q, q', the known loads' force and moment, (q_rd, q'_rd,
    q''_rd), (beta, beta', beta'')), no other loads."""
    return np.concatenate([np.asarray(value, dtype=float) for value in (
        q[:3], q_rate[:3], q[3:6], q_rate[3:6], force, moment, np.zeros(6), *desired,
        scapula[:3])])


def part(inputs, start):
    return inputs[start:start + 3].copy()


@dataclass(frozen=True)
class ControllerSettings:
    geometry: ShoulderGeometry
    inertia: ArmInertia
    gain_lambda: float = 10.0                 # 1/s, eq. 12
    stability_constraint: bool = False        # 3-DOF comparator
    cone_tangent_anterior: float = 0.0119 / 0.030   # rim half axis / head radius
    cone_tangent_superior: float = 0.0156 / 0.030
    rate_filter_time_constant: float = 0.0    # s, first-order low-pass on q'_r in eq. 12
    min_activation: float = 0.0               # f_min / f_max of eq. 13 (muscle tone)
    pcsa_scale: tuple = (1.0,) * len(MUSCLES)   # per muscle: PCSA (E of eq. 13) and f_max
    compiled: bool = False                    # muscle paths through kernels.py (same maps)
    muscle_set: int = DEFAULT_SET             # muscles.MUSCLE_SETS


@dataclass
class Command:
    forces: np.ndarray             # per muscle [N]
    force: np.ndarray              # resultant on the humerus, J [N]
    moment: np.ndarray             # about HH, J [N m]
    desired_angles: np.ndarray
    tracking_error: float          # |q_r - q_rd| [rad]
    status: int
    torque_residual: float
    solve_time: float


class ComputedTorqueController:
    def __init__(self, settings: ControllerSettings):
        self.settings = settings
        pcsa, max_force, self.share = muscle_properties(settings.muscle_set)
        scale = np.asarray(settings.pcsa_scale, dtype=float)        # f_max = sigma PCSA
        self.optimization = StaticOptimization(pcsa * scale, max_force * scale,
                                               settings.min_activation)
        self.filtered_rates = None            # low-pass state of the feedback rates
        self.filter_time = None
        self.feedforward = self.compiled_sample = None
        # an imported muscle set's paths are compiled kernels of their own (osim_wrap.py)
        self.muscles = lambda *pose: muscle_geometry(settings.geometry, *pose, self.share,
                                                     settings.muscle_set)
        if settings.compiled:
            from . import kernels                                     # numba only if asked
            if settings.muscle_set != DEFAULT_SET:
                self.feedforward = kernels.CompiledFeedforward(settings)
            else:
                self.muscles = kernels.CompiledMuscles(settings.geometry, self.share)
                if not settings.stability_constraint:
                    self.compiled_sample = kernels.CompiledSample(
                        settings, self.muscles, self.optimization.max_force)

    def feedback_rates(self, time, rates):
        """Measured rotation rates through the first-order low-pass (exact discretisation
        between samples); unfiltered when the time constant is 0."""
        weight = self.filter_weight(time)
        if weight is None:
            self.filtered_rates, self.filter_time = np.array(rates, dtype=float), time
            return self.filtered_rates
        self.filtered_rates = self.filtered_rates + weight * (np.asarray(rates)
                                                              - self.filtered_rates)
        self.filter_time = time
        return self.filtered_rates

    def filter_weight(self, time):
        """1 - exp(-(t - t_last) / T) of the rates' low-pass at a sample at `time`, None
        when the rates pass unfiltered (T = 0, or the first sample)."""
        constant = self.settings.rate_filter_time_constant
        if constant <= 0.0 or self.filtered_rates is None:
            return None
        return 1.0 - np.exp(-(time - self.filter_time) / constant)

    def command(self, time, q, q_rate, contact_force, contact_moment, desired,
                scapula) -> Command:
        """The sample at `time`: `desired` = (q_rd, q'_rd, q''_rd) of the rotations (eq. 12),
        `scapula` = (beta, beta', beta'') of the scapula's upward rotation."""
        if self.compiled_sample is not None:
            return self.sample(time, pack_inputs(q, q_rate, contact_force, contact_moment,
                                                 desired, scapula))
        settings = self.settings
        q, q_rate = np.asarray(q, dtype=float), np.asarray(q_rate, dtype=float)
        angles, rates, accelerations = (np.asarray(d, dtype=float) for d in desired)
        gain = settings.gain_lambda
        measured = self.feedback_rates(time, q_rate[:3])
        v = accelerations - 2.0 * gain * (measured - rates) - gain ** 2 * (q[:3] - angles)

        if self.feedforward is not None and not settings.stability_constraint:
            torque, rotation_map = self.feedforward.torque(
                time, q, q_rate, contact_force, contact_moment, v, scapula)
            muscles, cone = self.muscles(scapula[0], q[:3], q[3:6]), None
        else:
            torque, rotation_map, muscles, cone = self.reference_feedforward(
                q, q_rate, contact_force, contact_moment, v, scapula)
        moment_map = rotation_map @ muscles.moment_map                        # W_g (3 x 11)
        solution = self.optimization.solve(moment_map, torque, cone)
        return Command(solution.forces, muscles.force_map @ solution.forces,
                       muscles.moment_map @ solution.forces, angles,
                       float(np.linalg.norm(q[:3] - angles)), solution.status,
                       solution.torque_residual, solution.solve_time)

    def sample(self, time, inputs) -> Command:
        """`command` of the inputs packed as ANGLES ... say. Compiled (settings.compiled, the
        default muscle set, no stability cone): one compiled call up to DAQP
        (`kernels.sample`), DAQP, one after it."""
        if self.compiled_sample is None:
            return self.command(
                time, np.r_[inputs[ANGLES:ANGLES + 3], inputs[HEAD_POSITION:HEAD_POSITION + 3]],
                np.r_[inputs[ANGLE_RATES:ANGLE_RATES + 3],
                      inputs[HEAD_VELOCITY:HEAD_VELOCITY + 3]],
                part(inputs, CONTACT_FORCE) + part(inputs, EXTERNAL_FORCE),
                part(inputs, CONTACT_MOMENT) + part(inputs, EXTERNAL_MOMENT),
                (part(inputs, DESIRED_ANGLES), part(inputs, DESIRED_RATES),
                 part(inputs, DESIRED_ACCELERATIONS)), part(inputs, SCAPULA_MOTION))
        weight = self.filter_weight(time)
        if self.filtered_rates is None:
            self.filtered_rates = np.empty(3)
        self.filter_time = time
        compiled = self.compiled_sample
        error = compiled(inputs, time, self.filtered_rates,
                         1.0 if weight is None else float(weight), weight is not None)
        start = clock()
        activations, status = self.optimization.activations(compiled.constraint_map,
                                                            compiled.torque)
        solve_time = clock() - start
        residual = compiled.resultant(activations)
        held, count = compiled.held.copy(), activations.size
        return Command(held[:count], held[count:count + 3], held[count + 3:],
                       part(inputs, DESIRED_ANGLES), error, status, residual, solve_time)

    def reference_feedforward(self, q, q_rate, contact_force, contact_moment, v, scapula):
        """Eqs. 9-10 and 7 in numpy: (rotation torque, E_T^T R_TJ, muscle geometry, the
        stability cone of the 3-DOF comparator or None)."""
        settings = self.settings
        kinematics = arm_kinematics(settings.geometry, settings.inertia,
                                    base_motion(settings.geometry, *scapula), q, q_rate)
        mass_matrix, bias = equations_of_motion(settings.inertia, kinematics)
        acceleration = np.concatenate([v, np.zeros(3)])
        contact = generalized_force(kinematics, np.asarray(contact_force, float),
                                    np.asarray(contact_moment, float))
        torque = (mass_matrix @ acceleration + bias - contact)[:3]

        muscles = self.muscles(scapula[0], q[:3], q[3:6])
        joint = kinematics.base.joint_orientation
        rotation_map = kinematics.rotation_jacobian[:, :3].T @ joint      # E_T^T R_TJ
        cone = None
        if settings.stability_constraint:
            com_acceleration = kinematics.com_jacobian @ acceleration + kinematics.com_bias
            gravity = np.array([0.0, -settings.inertia.gravity, 0.0])
            offset = -joint.T @ (settings.inertia.mass * (com_acceleration - gravity))
            cone = stability_cone(offset, muscles.force_map, settings.cone_tangent_anterior,
                                  settings.cone_tangent_superior)
        return torque, rotation_map, muscles, cone
