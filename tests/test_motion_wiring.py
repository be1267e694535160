"""The arm and the controller following the MotionProfile's outputs (issue 19).

* the arm's scapula over a communication step: the Taylor polynomial of order 4 of the
  inputs beta, beta', ..., beta'''' about the step's start (`plant.ScapulaMotion`), against
  the exact profile: exact at the start, errors of order h^5, h^4, h^3 in beta, beta',
  beta'' (Lagrange remainder), below 1e-12 rad in beta over the paper's 5-ms step;
* the controller's compiled sample fed by the MotionProfile (desired GH angles, scapula)
  against the samples it took when it computed the desired motion itself (the paper run at
  commit dba74c0, tests/data/controller_samples.npz);
* a source (an instance that reads nothing) steps after its readers, so that they step
  from its values at the step's start.
"""
from pathlib import Path

import numpy as np
import pytest

from components.arm_dynamics.plant import ArmPlant, PlantSettings, ScapulaMotion
from components.common.rigid_body import ArmInertia, base_motion
from components.common.shoulder import DEGREE, AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from components.muscle_controller.controller import ComputedTorqueController, ControllerSettings
from orchestrator.graph import stepping_order
from orchestrator.scenario import load_scenario

GEOMETRY = shoulder_geometry(0.032, 0.030)
PAPER = PaperMotion(GEOMETRY, AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5), -0.2, 0, True)
SAMPLES = np.load(Path(__file__).parent / "data" / "controller_samples.npz")
STEP = 0.005                     # the paper run's communication step (the controller's sample)
CORNER = 2.77                    # s: HT = 27.6 deg, the Inman rhythm's rounded corner, where
#                                  beta's higher derivatives peak (beta^(5) ~ 36 rad/s^5)


def plant_at(start):
    plant = ArmPlant(PlantSettings(GEOMETRY, ArmInertia()), np.zeros(12))
    plant.scapula = ScapulaMotion(start, PAPER.scapula(start))
    return plant


@pytest.mark.parametrize("start", [0.6, 1.6, CORNER, 3.4, 7.0])
def test_the_arms_scapula_over_a_step_is_the_profiles_taylor_polynomial(start):
    plant = plant_at(start)
    exact_start = base_motion(GEOMETRY, *PAPER.scapula(start)[:3])
    assert np.array_equal(plant.base(start).joint_origin_acceleration,
                          exact_start.joint_origin_acceleration)          # exact at t0

    def errors(s):
        held, exact = np.array(plant.scapula.at(start + s)), np.array(PAPER.scapula(start + s)[:3])
        return np.abs(held - exact)

    full, half = errors(STEP), errors(STEP / 2)
    assert full[0] <= 1e-12                                               # rad
    above_rounding = full > 1e-13
    assert above_rounding[2]
    np.testing.assert_allclose((full / half)[above_rounding],       # the remainder's orders
                               np.array([32.0, 16.0, 8.0])[above_rounding], rtol=0.25)
    # the pose, velocity and acceleration of the glenoid that the arm's equations see
    held, exact = plant.base(start + STEP), base_motion(GEOMETRY, *PAPER.scapula(start + STEP)[:3])
    assert np.abs(held.joint_orientation - exact.joint_orientation).max() <= 1e-12
    assert np.abs(held.joint_origin_velocity - exact.joint_origin_velocity).max() <= \
        2.0 * full[1] * np.linalg.norm(GEOMETRY.joint_origin_from_pivot)


def test_the_taylor_error_peaks_at_the_rhythms_corner():
    """What the acceptance comparison of issue 19 measured (docs/results.md): over 5-ms
    steps the held beta'' is off by at most 7.5e-7 rad/s2 (2.4e-6 of its range), at the
    corner; 1e-9 rad/s2 on the straight parts of the rhythm."""
    def worst(start):
        plant = plant_at(start)
        return max(abs(plant.scapula.at(start + s)[2] - PAPER.scapula(start + s)[2])
                   for s in np.linspace(0.0, STEP, 6))
    assert 5e-7 < worst(CORNER) < 1e-6
    assert worst(6.0) < 1e-9


def test_the_compiled_controller_fed_by_the_motion_repeats_its_own_samples():
    """Every 5-ms sample of the paper run's first 3 s (rest, then the abduction through
    the rhythm's corner), rate filter state and all, from the logged inputs: the muscle
    forces the controller took with its self-computed desired motion, to 1e-9 of the
    largest, and the desired GH angles it held to 1e-14 rad."""
    controller = ComputedTorqueController(ControllerSettings(
        GEOMETRY, ArmInertia(), min_activation=0.01, rate_filter_time_constant=0.05,
        compiled=True))
    times, inputs, outputs = SAMPLES["time"], SAMPLES["inputs"], SAMPLES["outputs"]
    names = list(SAMPLES["outputs_names"])
    forces = [k for k, name in enumerate(names) if name.startswith("force_")]
    desired = [names.index(f"desired_gh_angle_{k}") for k in (1, 2, 3)]
    instants = [i for i, t in enumerate(times) if abs(t / STEP - round(t / STEP)) < 1e-9]
    largest = np.abs(outputs[:, forces]).max()
    worst_force = worst_angle = 0.0
    for row, held in zip(instants, instants[1:]):       # a sample is held until the next
        time, x = times[row], inputs[row]
        sample = PAPER(time)
        command = controller.command(time, np.r_[x[0:3], x[6:9]], np.r_[x[3:6], x[9:12]],
                                     x[12:15], x[15:18], (sample.gh_angles, sample.gh_angle_rates,
                                                          sample.gh_angle_accelerations),
                                     sample.scapula[:3])
        worst_force = max(worst_force, np.abs(command.forces - outputs[held, forces]).max())
        worst_angle = max(worst_angle, np.abs(command.desired_angles
                                              - outputs[held, desired]).max())
    assert len(instants) == 601 and worst_force <= 1e-9 * largest
    assert worst_angle <= 1e-14


def test_a_source_steps_after_the_instances_that_read_it():
    """The paper scenario's Gauss-Seidel order: the motion (no inputs) last but the
    contact, an algebraic function of the arm's new state, so the controller samples and
    the arm expands the motion of the step's start."""
    scenario = load_scenario(Path("scenarios/abduction_6dof.yaml"))
    order = stepping_order(scenario.components, scenario.connections)
    assert order.index("motion") > max(order.index("controller"), order.index("arm"))
