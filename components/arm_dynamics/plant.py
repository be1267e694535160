"""The arm plant: state, loads held or linearised over a step, and its integration.

State y = (q, q') with q = (theta_1, theta_2, theta_3, r_HH in J). Over one communication
step each external load (`Wrench`: the muscles, the contact, any other) is held or, when
its Jacobians are given (interface-Jacobian coupling, DESIGN §3), follows

    F(r, v) = F0 + K (r - r0) + D (v - v0),     M(r, v) = M0 + r0 x F0 - r x F(r, v),

the moment being that of a force through the glenoid centre (exact for eq. 5's radial
pressure), with (r0, v0) the head state at the start of the step. The scapula (the moving
base of eqs. 1-4) follows the Taylor polynomial of its upward rotation about the step's
start (`ScapulaMotion`, from the inputs beta and its first six derivatives).
"""
from __future__ import annotations

import math

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..common.rigid_body import (ArmInertia, arm_kinematics, base_motion, equations_of_motion,
                                 generalized_force, joint_reaction, mechanical_energy, skew,
                                 solve_accelerations)
from ..common.shoulder import ShoulderGeometry
from ..common.vectors import cross
from .integrator import IntegrationStats, Rkf45, Rosenbrock23, integrate

ZERO3 = np.zeros(3)
SCAPULA_ORDER = 6              # beta and its derivatives up to the 6th at the step's start
FACTORIALS = tuple(float(math.factorial(k)) for k in range(SCAPULA_ORDER + 1))


@dataclass(frozen=True)
class ScapulaMotion:
    """The scapula's upward rotation over one communication step [t0, t0 + h]: the Taylor
    polynomial of order 6 about t0 = `start`,

        beta(t0 + s) = sum_k beta^(k)(t0) s^k / k!,   k = 0..6,

    and its first two derivatives for the rate and the acceleration (the FMI 2 idea of
    input derivatives). `derivatives` = (beta^(0), ..., beta^(6)) at t0; all 0 = the
    scapula at rest. Over 5-ms steps of the paper's motion beta'' is within 1.2e-10 rad/s2
    of the exact profile (order 4: 7.5e-7, at the Inman rhythm's rounded corner)."""

    start: float = 0.0
    derivatives: tuple = (0.0,) * (SCAPULA_ORDER + 1)

    def at(self, time: float) -> tuple:
        """(beta, beta', beta'') at `time` (Horner's scheme, as the kernels'
        `arm_equations.scapula_motion`; exact at the start)."""
        b = self.derivatives
        s = time - self.start
        beta = rate = acceleration = 0.0
        for k in range(SCAPULA_ORDER, -1, -1):
            beta = beta * s + b[k] / FACTORIALS[k]
        for k in range(SCAPULA_ORDER - 1, -1, -1):
            rate = rate * s + b[k + 1] / FACTORIALS[k]
        for k in range(SCAPULA_ORDER - 2, -1, -1):
            acceleration = acceleration * s + b[k + 2] / FACTORIALS[k]
        return beta, rate, acceleration


@dataclass
class Wrench:
    """One external load on the humerus over a step (in J): force through HH and moment
    about HH at the head state (r0, v0) it was evaluated at, with its Jacobians dF/dr (K)
    and dF/dv (D) when its source gives them (zero: the load is held over the step)."""

    force: np.ndarray
    moment: np.ndarray
    stiffness: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    damping: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    head_position: np.ndarray = field(default_factory=lambda: ZERO3.copy())     # r0
    head_velocity: np.ndarray = field(default_factory=lambda: ZERO3.copy())     # v0

    @property
    def linearised(self) -> bool:
        return bool(np.any(self.stiffness) or np.any(self.damping))


@dataclass
class StepLoads:
    """The loads on the humerus during one communication step (all in J): the held wrench
    (the sum of the loads without Jacobians, e.g. the muscles) and the linearised one (the
    loads with Jacobians, e.g. the contact: F0, M0, K, D at (r0, v0))."""

    held_force: np.ndarray = field(default_factory=lambda: ZERO3.copy())
    held_moment: np.ndarray = field(default_factory=lambda: ZERO3.copy())
    linear_force: np.ndarray = field(default_factory=lambda: ZERO3.copy())
    linear_moment: np.ndarray = field(default_factory=lambda: ZERO3.copy())
    stiffness: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    damping: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    head_position: np.ndarray = field(default_factory=lambda: ZERO3.copy())   # r0
    head_velocity: np.ndarray = field(default_factory=lambda: ZERO3.copy())   # v0

    @classmethod
    def combine(cls, wrenches) -> "StepLoads":
        """The loads of any number of wrenches. Held ones add up. Linearised ones, each a
        force through the glenoid centre, are one such force, linear in (r, v):
        sum_k F0_k + K_k (r - r0_k) + D_k (v - v0_k) = F0 + K (r - r0) + D (v - v0) about the
        first one's (r0, v0), with M0 + r0 x F0 = sum_k M0_k + r0_k x F0_k (a single one is
        taken as it is)."""
        loads, linear = cls(), []
        for wrench in wrenches:
            if wrench.linearised:
                linear.append(wrench)
            else:
                loads.held_force = loads.held_force + wrench.force
                loads.held_moment = loads.held_moment + wrench.moment
        if len(linear) == 1:
            (only,) = linear
            loads.linear_force, loads.linear_moment = only.force, only.moment
            loads.stiffness, loads.damping = only.stiffness, only.damping
            loads.head_position, loads.head_velocity = only.head_position, only.head_velocity
        elif linear:
            point, rate = linear[0].head_position, linear[0].head_velocity
            loads.head_position, loads.head_velocity = point, rate
            loads.stiffness = sum(w.stiffness for w in linear)
            loads.damping = sum(w.damping for w in linear)
            loads.linear_force = sum(w.force + w.stiffness @ (point - w.head_position)
                                     + w.damping @ (rate - w.head_velocity) for w in linear)
            loads.linear_moment = sum(w.moment + cross(w.head_position, w.force)
                                      for w in linear) - cross(point, loads.linear_force)
        return loads

    @classmethod
    def from_contact(cls, wrench, head_position, head_velocity, muscle_force=None,
                     muscle_moment=None, coupled=True) -> "StepLoads":
        """Loads of a step from a contact evaluated at the head state (r0, v0) (`wrench`:
        force, moment, stiffness, damping, as `cartilage_contact.evaluate_contact` gives
        them) and a held muscle wrench; the contact's K and D handed over if `coupled`,
        else its wrench is held too."""
        loads = cls(linear_force=wrench.force, linear_moment=wrench.moment,
                    head_position=head_position, head_velocity=head_velocity)
        if muscle_force is not None:
            loads.held_force = np.asarray(muscle_force, dtype=float)
        if muscle_moment is not None:
            loads.held_moment = np.asarray(muscle_moment, dtype=float)
        if coupled:
            loads.stiffness, loads.damping = wrench.stiffness, wrench.damping
        return loads

    @cached_property
    def coupled(self) -> bool:
        """Jacobians given (evaluated once: the loads are fixed over a step)."""
        return bool(np.any(self.stiffness) or np.any(self.damping))

    def linear_wrench(self, position, velocity, kinematics=None):
        """The linearised force and moment at head position/velocity (interface-Jacobian
        model; `kinematics` is there for loads that evaluate their source exactly)."""
        if not self.coupled:
            return self.linear_force, self.linear_moment
        force = (self.linear_force + self.stiffness @ (position - self.head_position)
                 + self.damping @ (velocity - self.head_velocity))
        moment = (self.linear_moment + cross(self.head_position, self.linear_force)
                  - cross(position, force))
        return force, moment


@dataclass(frozen=True)
class PlantSettings:
    geometry: ShoulderGeometry
    inertia: ArmInertia
    translations_locked: bool = False
    relative_tolerance: float = 1e-8
    absolute_tolerance: float = 1e-10
    max_substep: float = 1e-3
    integrator: str = "rkf45"          # or "rosenbrock23"
    compiled: bool = False             # advance through kernels.py (same arithmetic)


class ArmPlant:
    """Integrates the arm over communication steps; `state` is (q, q') as 12 floats. The
    scapula moves as `scapula`: a `ScapulaMotion`, or any object whose `at(time)` gives
    beta, beta', beta'' (the monolithic reference's exact motion; the compiled kernels
    take the polynomial only, so such a motion runs the numpy reference)."""

    def __init__(self, settings: PlantSettings, initial_state):
        self.settings = settings
        self.state = np.asarray(initial_state, dtype=float)
        self.time = 0.0
        self.substep = settings.max_substep
        self.stats = IntegrationStats()
        if settings.compiled:
            from . import kernels          # numba only where the compiled path is asked for
            self.kernels, self.model = kernels, kernels.pack(settings)
        self.scapula = ScapulaMotion()

    @property
    def scapula(self):
        return self._scapula

    @scapula.setter
    def scapula(self, motion):
        self._scapula = motion
        self.compiled = self.settings.compiled and isinstance(motion, ScapulaMotion)
        if self.compiled:
            self.kernels.set_scapula(self.model, motion)

    def base(self, time):
        return base_motion(self.settings.geometry, *self.scapula.at(time))

    def kinematics(self, time, state):
        settings = self.settings
        return arm_kinematics(settings.geometry, settings.inertia, self.base(time), state[:6],
                              state[6:])

    def equations(self, time, state, loads: StepLoads):
        """(kinematics, M, Q - h, contact force) of paper eq. 6 under `loads`."""
        settings = self.settings
        kinematics = self.kinematics(time, state)
        mass_matrix, bias = equations_of_motion(settings.inertia, kinematics)
        force, moment, contact_force = loads.held_force, loads.held_moment, ZERO3
        if not settings.translations_locked:
            contact_force, contact_moment = loads.linear_wrench(state[3:6], state[9:12],
                                                                kinematics)
            force, moment = force + contact_force, moment + contact_moment
        return (kinematics, mass_matrix, generalized_force(kinematics, force, moment) - bias,
                contact_force)

    def accelerations(self, time, state, loads: StepLoads):
        """q'' from the equations of motion (paper eq. 6) under `loads`; with the kinematics."""
        kinematics, mass_matrix, rhs, _ = self.equations(time, state, loads)
        return (solve_accelerations(mass_matrix, rhs, self.settings.translations_locked),
                kinematics)

    def derivative(self, loads: StepLoads):
        def f(time, state):
            acceleration, _ = self.accelerations(time, state, loads)
            return np.concatenate([state[6:], acceleration])
        return f

    def linearization(self, loads: StepLoads):
        """(f, J) at (t, y), J of the contact part of f (the stiff part, for the W-method):
        with the force map G = J_p^T R_TJ - J_w^T R_TJ [r]x of a force through the glenoid
        centre and F the contact force,

            d(q'')/dr = M^-1 (G K + J_w^T R_TJ [F]x),   d(q'')/dr' = M^-1 G D,

        the derivatives of M, h and the muscle wrench left out (not stiff)."""
        coupled = loads.coupled and not self.settings.translations_locked

        def linearization(time, state):
            jacobian = np.zeros((12, 12))
            jacobian[:6, 6:] = np.eye(6)
            if not coupled:
                acceleration, _ = self.accelerations(time, state, loads)
                return np.concatenate([state[6:], acceleration]), jacobian
            kinematics, mass_matrix, rhs, contact_force = self.equations(time, state, loads)
            joint = kinematics.base.joint_orientation
            moment_map = kinematics.rotation_jacobian.T @ joint
            force_map = kinematics.head_jacobian.T @ joint - moment_map @ skew(state[3:6])
            solved = np.linalg.solve(mass_matrix, np.column_stack([
                rhs, force_map @ loads.stiffness + moment_map @ skew(contact_force),
                force_map @ loads.damping]))
            jacobian[6:, 3:6], jacobian[6:, 9:12] = solved[:, 1:4], solved[:, 4:7]
            return np.concatenate([state[6:], solved[:, 0]]), jacobian
        return linearization

    def method(self, loads: StepLoads):
        if self.settings.integrator == "rosenbrock23":
            return Rosenbrock23(self.derivative(loads), self.linearization(loads))
        return Rkf45(self.derivative(loads))

    def advance(self, step: float, loads):
        """Integrate over [time, time + step] with adaptive sub-steps; `loads`: StepLoads, or
        on the compiled path already packed (`kernels.step_loads`)."""
        settings = self.settings
        if self.compiled:
            self.state, self.substep = self.kernels.advance(
                self.model, loads if isinstance(loads, np.ndarray)
                else self.kernels.pack_loads(loads),
                settings.integrator == "rosenbrock23", self.time, self.state,
                self.time + step, self.substep, settings.relative_tolerance,
                settings.absolute_tolerance, settings.max_substep, self.stats)
        else:
            self.state, self.substep = integrate(
                self.method(loads), self.time, self.state, self.time + step, self.substep,
                settings.relative_tolerance, settings.absolute_tolerance,
                settings.max_substep, self.stats)
        self.time += step

    def reaction(self, loads: StepLoads):
        """Joint reaction force (J) that keeps the locked head seated (3-DOF mode)."""
        acceleration, kinematics = self.accelerations(self.time, self.state, loads)
        return joint_reaction(self.settings.inertia, kinematics, acceleration,
                              loads.held_force)

    def energy(self):
        return mechanical_energy(self.settings.inertia, self.kinematics(self.time, self.state))

    def observables(self):
        """(omega_rel in J, R_TH, kinetic, potential energy) of the current state."""
        if self.compiled:
            return self.kernels.arm_equations.outputs(self.model, self.time, self.state)
        kinematics = self.kinematics(self.time, self.state)
        return (kinematics.relative_angular_velocity_in_joint, kinematics.humerus_orientation,
                *mechanical_energy(self.settings.inertia, kinematics))
