"""Compiled body poses and muscle paths (components/muscle_controller/kernels.py) against
the numpy reference (`muscles.BodyPoses`, `muscles.muscle_geometry`, `wrapping`; paper
eq. 7) over the poses of the paper run (0-150 deg: single wraps on and off, the latissimus double wrap), and off it.

Tolerance: 1e-12 of each quantity's largest magnitude (seen: ~7e-16).
"""
from pathlib import Path

import numpy as np
import pytest

from components.common.rigid_body import ArmInertia
from components.common.shoulder import DEGREE, AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from components.muscle_controller.controller import ComputedTorqueController, ControllerSettings
from components.muscle_controller.kernels import (BODIES, CompiledFeedforward, CompiledMuscles,
                                                  body_poses)
from components.muscle_controller.muscles import BodyPoses, muscle_geometry, muscle_properties

STATES = np.load(Path(__file__).parent / "data" / "paper_run_states.npz")
GEOMETRY = shoulder_geometry(0.032, 0.030)
PROFILE = AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5)
MOTION = PaperMotion(GEOMETRY, PROFILE, -0.2, 0, True)       # the paper run's motion inputs
SHARE = muscle_properties()[2]
MAPS = ("lengths", "directions", "moments", "force_map", "moment_map")


def assert_same(reference, compiled):
    for name in MAPS:
        expected, actual = getattr(reference, name), getattr(compiled, name)
        assert np.max(np.abs(actual - expected)) <= 1e-12 * np.max(np.abs(expected)), name


def test_compiled_paths_equal_the_reference_over_the_paper_run():
    compiled = CompiledMuscles(GEOMETRY, SHARE)
    for time, row in zip(STATES["time"], STATES["controller_inputs"]):
        pose = (PROFILE.scapula(time)[0], row[0:3], row[6:9])
        assert_same(muscle_geometry(GEOMETRY, *pose, SHARE), compiled(*pose))


def test_compiled_poses_equal_the_reference_over_the_paper_run():
    """`body_poses` against `muscles.BodyPoses`: every body's rotation and origin in S
    and the head centre, over the run's poses."""
    pose = CompiledMuscles(GEOMETRY, SHARE).pose
    for time, row in zip(STATES["time"], STATES["controller_inputs"]):
        beta, angles, translation = PROFILE.scapula(time)[0], row[0:3], row[6:9]
        reference = BodyPoses(GEOMETRY, beta, angles, translation)
        rotations, origins, head = body_poses(pose, beta, angles.copy(), translation.copy())
        assert np.max(np.abs(head - reference.head)) <= 1e-12 * np.max(np.abs(reference.head))
        for k, body in enumerate(BODIES):
            assert np.max(np.abs(rotations[k] - reference.rotations[body])) <= 1e-12
            origin = reference.origins[body]
            assert np.max(np.abs(origins[k] - origin)) <= 1e-12 * max(np.max(np.abs(origin)),
                                                                       1e-3)


@pytest.mark.parametrize("angles", [(0.3, 0.4, 1.2), (2.2, -0.3, -0.9), (1.0, 0.1, 2.5),
                                    (0.0, 0.0, 0.0)])
def test_compiled_paths_off_the_run(angles):
    """Axial rotations far beyond the run's (wraps lifting off and wrapping further) and a
    head 2 mm off its seat."""
    compiled = CompiledMuscles(GEOMETRY, SHARE)
    translation = GEOMETRY.seated_head_in_joint + np.array([1e-3, -2e-3, 0.5e-3])
    pose = (0.2, np.array(angles), translation)
    assert_same(muscle_geometry(GEOMETRY, *pose, SHARE), compiled(*pose))


def test_compiled_controller_commands_equal_the_reference():
    """Whole samples (feedforward, paths, DAQP) from the run's inputs: the same QP status,
    muscle forces to 1e-12 of the largest (seen: 1.2e-15)."""
    settings = ControllerSettings(GEOMETRY, ArmInertia(), min_activation=0.01,
                                  rate_filter_time_constant=0.05)
    reference = ComputedTorqueController(settings)
    compiled = ComputedTorqueController(ControllerSettings(**{**settings.__dict__,
                                                              "compiled": True}))
    for time, row in list(zip(STATES["time"], STATES["controller_inputs"]))[::10]:
        q, rates = np.r_[row[0:3], row[6:9]], np.r_[row[3:6], row[9:12]]
        sample = MOTION(time)
        desired = (sample.gh_angles, sample.gh_angle_rates, sample.gh_angle_accelerations)
        expected, actual = (controller.command(time, q, rates, row[12:15], row[15:18], desired,
                                               sample.scapula[:3])
                            for controller in (reference, compiled))
        assert actual.status == expected.status
        assert np.max(np.abs(actual.forces - expected.forces)) <= \
            1e-12 * np.max(np.abs(expected.forces))


def test_compiled_feedforward_equals_the_reference():
    """The feedforward torque of eqs. 9-10 from the run's inputs and the scapula's motion
    (beta, beta', beta'' from the MotionProfile), to 1e-12 of its scale."""
    settings = ControllerSettings(GEOMETRY, ArmInertia())
    reference = ComputedTorqueController(settings)
    feedforward = CompiledFeedforward(settings)
    command = np.array([0.3, -0.1, 0.2])
    for time, row in list(zip(STATES["time"], STATES["controller_inputs"]))[::3]:
        q, rates = np.r_[row[0:3], row[6:9]], np.r_[row[3:6], row[9:12]]
        scapula = MOTION.scapula(time)[:3]
        expected_torque, expected_map, _, _ = reference.reference_feedforward(
            q, rates, row[12:15], row[15:18], command, scapula)
        torque, rotation_map = feedforward.torque(time, q, rates, row[12:15], row[15:18],
                                                  command, scapula)
        assert np.max(np.abs(torque - expected_torque)) <= 1e-12 * np.max(np.abs(row[12:15]))
        assert np.max(np.abs(rotation_map - expected_map)) <= 1e-15


def test_compiled_path_points_equal_the_reference():
    """The points the scene draws (origin, via and tangent points, insertion)."""
    compiled = CompiledMuscles(GEOMETRY, SHARE)
    for time, row in list(zip(STATES["time"], STATES["controller_inputs"]))[::20]:
        pose = (PROFILE.scapula(time)[0], row[0:3], row[6:9])
        expected = [np.array([point for _, point in path.points])
                    for path in muscle_geometry(GEOMETRY, *pose, SHARE).paths]
        actual = compiled.path_points(*pose)
        assert [len(points) for points in actual] == [len(points) for points in expected]
        for points, reference in zip(actual, expected):
            assert np.max(np.abs(points - reference)) <= 1e-12 * np.max(np.abs(reference))
