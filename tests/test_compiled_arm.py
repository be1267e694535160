"""Compiled arm kernels (components/arm_dynamics/kernels.py) against the numpy reference
(`plant.ArmPlant`, `integrator`; paper eqs. 1-4, 6) over states and loads of the paper run,
the scapula moving as the paper's motion (MotionProfile's) expanded about each state's time.

Tolerances are 1e-12 of each quantity's scale. q'' is a small difference of large terms
(gravity, muscle and contact wrenches nearly balance: q'' ~ 1e-3 against terms ~ 1e2), so
its scale is |M^-1| (|Q| + |h|), not |q''|; the step's is the state's largest component.
"""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from components.arm_dynamics import kernels
from components.arm_dynamics.plant import ArmPlant, PlantSettings, ScapulaMotion, StepLoads
from components.common.arm_model import ARM_MODEL_PARAMETERS, arm_model
from components.common.rigid_body import equations_of_motion
from components.common.shoulder import DEGREE, AbductionProfile
from components.motion_profile.paper import PaperMotion

STATES = np.load(Path(__file__).parent / "data" / "paper_run_states.npz")
GEOMETRY, INERTIA = arm_model({v.name: v.start for v in ARM_MODEL_PARAMETERS})
PAPER = PlantSettings(GEOMETRY, INERTIA, False, 3e-3, 3e-5, 0.0025, "rosenbrock23")
PAPER_MOTION = PaperMotion(GEOMETRY, AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5), -0.2, 0,
                           True)
EVERY = 4                                   # of the 309 stored states, to keep it fast


def moving_plant(settings, state, time, scapula_moves=True) -> ArmPlant:
    """A plant at `time`, its scapula the paper's motion expanded about `time` (or at rest)."""
    plant = ArmPlant(settings, state)
    plant.time = time
    plant.scapula = ScapulaMotion(time, PAPER_MOTION.scapula(time) if scapula_moves
                                  else (0.0,) * 7)
    return plant


def run_samples(coupled=True):
    """(t, y, loads) of the logged steps: y from the arm's outputs, loads from its inputs."""
    for time, out, row in list(zip(STATES["time"], STATES["arm_outputs"],
                                   STATES["arm_inputs"]))[::EVERY]:
        state = np.concatenate([out[0:3], out[6:9], out[3:6], out[9:12]])
        stiffness, damping = row[12:21].reshape(3, 3), row[21:30].reshape(3, 3)
        if not coupled:
            stiffness, damping = np.zeros((3, 3)), np.zeros((3, 3))
        yield time, state, StepLoads(row[0:3], row[3:6], row[6:9], row[9:12], stiffness,
                                     damping, row[30:33], row[33:36])


def acceleration_scale(plant, time, state, loads):
    kinematics, mass_matrix, rhs, _ = plant.equations(time, state, loads)
    _, bias = equations_of_motion(plant.settings.inertia, kinematics)
    terms = np.max(np.abs(rhs + bias)) + np.max(np.abs(bias))
    return np.max(np.abs(np.linalg.inv(mass_matrix))) * terms


@pytest.mark.parametrize("settings, scapula_moves", [
    (PAPER, True), (replace(PAPER, translations_locked=True), False)],
    ids=["6dof", "3dof-fixed-scapula"])
def test_right_hand_side_and_linearization_equal_the_reference(settings, scapula_moves):
    """At the state's time and 4 ms later (inside the step's Taylor polynomial)."""
    model = kernels.pack(settings)
    for start, state, loads in run_samples():
        reference = moving_plant(settings, np.zeros(12), start, scapula_moves)
        kernels.set_scapula(model, reference.scapula)
        time = start + 0.004
        packed = kernels.pack_loads(loads)
        tolerance = 1e-12 * acceleration_scale(reference, time, state, loads)
        expected = reference.derivative(loads)(time, state)
        assert np.max(np.abs(kernels.derivative(model, packed, time, state) - expected)) \
            <= tolerance
        f, jacobian = kernels.linearization(model, packed, time, state)
        expected_f, expected_jacobian = reference.linearization(loads)(time, state)
        assert np.max(np.abs(f - expected_f)) <= tolerance
        assert np.max(np.abs(jacobian - expected_jacobian)) <= \
            1e-12 * np.max(np.abs(expected_jacobian))


@pytest.mark.parametrize("integrator,coupled", [("rosenbrock23", True), ("rkf45", False)])
def test_whole_step_equals_the_reference(integrator, coupled):
    """One 5-ms controller sample from each logged state: the same sub-steps (accepted and
    rejected), the same state to 1e-12 of its scale."""
    settings = replace(PAPER, integrator=integrator)
    for time, state, loads in run_samples(coupled):
        plants = [moving_plant(replace(settings, compiled=compiled), state, time)
                  for compiled in (False, True)]
        for plant in plants:
            plant.substep = 0.0025
            plant.advance(0.005, loads)
        reference, compiled = plants
        assert (compiled.stats.accepted, compiled.stats.rejected) == \
            (reference.stats.accepted, reference.stats.rejected)
        assert compiled.substep == pytest.approx(reference.substep, rel=1e-9)
        assert np.max(np.abs(compiled.state - reference.state)) <= \
            1e-12 * np.max(np.abs(reference.state))


def test_reported_kinematics_and_energies_equal_the_reference():
    """omega_rel in J, R_TH and the energies the FMU reports, from the run's states."""
    for time, state, _ in run_samples():
        plants = [moving_plant(replace(PAPER, compiled=compiled), state, time - 0.003)
                  for compiled in (False, True)]
        for plant in plants:
            plant.time = time
        for expected, actual in zip(*(plant.observables() for plant in plants)):
            expected, actual = np.asarray(expected), np.asarray(actual)
            assert np.max(np.abs(actual - expected)) <= 1e-12 * np.max(np.abs(expected))
