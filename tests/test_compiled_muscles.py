"""The body poses and muscle paths of components/muscle_controller/kernels.py (paper eq. 7)
against independent checks: the shoulder geometry's own placement of the scapula
(common/shoulder.py) and the rotation sequence of the GH angles, the data set's rest-pose
positions, and the moment arms as finite differences of the path lengths (virtual work:
dL/dtheta_k = -u_k . (r x d), per line)."""
from pathlib import Path

import numpy as np
import pytest

from components.common.shoulder import (DEGREE, AbductionProfile, rotation_x, rotation_y,
                                        rotation_z, shoulder_data, shoulder_geometry)
from components.muscle_controller.kernels import (BODIES, CLAVICLE, HUMERUS, SCAPULA, THORAX,
                                                  BodyPoses, CompiledMuscles)
from components.muscle_controller.muscles import muscle_geometry, muscle_lines

STATES = np.load(Path(__file__).parent / "data" / "paper_run_states.npz")
GEOMETRY = shoulder_geometry(0.032, 0.030)
SEATED = GEOMETRY.seated_head_in_joint
PROFILE = AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5)


def run_poses(every=1):
    """(beta, GH angles, head translation) of the paper run's logged states."""
    for time, row in list(zip(STATES["time"], STATES["controller_inputs"]))[::every]:
        yield PROFILE.scapula(time)[0], row[0:3].copy(), row[6:9].copy()


def test_the_poses_are_the_shoulder_geometrys():
    """Over the run's poses, to 1e-15 (rotations) and 1e-15 m: the scapula frame S's
    origin and T's axes from `ShoulderGeometry.scapula_orientation` and
    `scapula_point_in_thorax`, the humerus R_SH = R_y(-theta_1) R_x(theta_2) R_SH0
    R_z(theta_3), the head centre o_J + R_SJ r_HH, the data set's thorax axes and the
    clavicle's rest rotation fixed in T."""
    frames = shoulder_data()["frames"]
    data_thorax = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    clavicle = data_thorax @ np.array(frames["rest_pose_R_thorax_from_clavicle"])
    sternoclavicular = data_thorax @ np.array(frames["landmarks_thorax_m"]["SC"])
    for beta, angles, translation in run_poses(3):
        poses = BodyPoses.at(GEOMETRY, beta, angles, translation)
        thorax_to_s = GEOMETRY.scapula_orientation(beta).T
        origin = GEOMETRY.scapula_point_in_thorax(np.zeros(3), beta)
        humerus = (rotation_y(-angles[0]) @ rotation_x(angles[1])
                   @ GEOMETRY.humerus_rest_in_scapula @ rotation_z(angles[2]))
        head = GEOMETRY.joint_origin_in_scapula + GEOMETRY.joint_axes_in_scapula @ translation
        expected = {SCAPULA: (np.eye(3), np.zeros(3)), HUMERUS: (humerus, head),
                    THORAX: (thorax_to_s @ data_thorax, -thorax_to_s @ origin),
                    CLAVICLE: (thorax_to_s @ clavicle,
                               thorax_to_s @ (sternoclavicular - origin))}
        for body, (rotation, position) in expected.items():
            assert np.abs(poses.rotations[body] - rotation).max() <= 1e-15, BODIES[body]
            assert np.abs(poses.origins[body] - position).max() <= 1e-15, BODIES[body]
        assert np.abs(poses.head - head).max() <= 1e-15


def test_thorax_and_clavicle_points_reproduce_the_data_at_rest():
    """The data set gives every point in S at rest too (p_scapGH_m, rounded to 2e-5 m)."""
    poses = BodyPoses.at(GEOMETRY, 0.0, np.zeros(3), SEATED)
    for item in shoulder_data()["muscles"]["lines"]:
        for point in item["points"]:
            if point["body"] in ("thorax", "clavicle"):
                body = BODIES.index(point["body"])
                position = poses.origins[body] + poses.rotations[body] @ point["p_local_m"]
                np.testing.assert_allclose(position, point["p_scapGH_m"], atol=2e-5)


def partial_angular_velocities(beta, angles, translation, step=1e-6):
    """u_k (in S): the humerus's angular velocity per unit theta_k', from central
    differences of R_SH (skew part of dR R^T; error ~step^2)."""
    axes = []
    for k in range(3):
        plus, minus = angles.copy(), angles.copy()
        plus[k] += step
        minus[k] -= step
        rotation = BodyPoses.at(GEOMETRY, beta, angles, translation).rotations[HUMERUS]
        rate = (BodyPoses.at(GEOMETRY, beta, plus, translation).rotations[HUMERUS]
                - BodyPoses.at(GEOMETRY, beta, minus, translation).rotations[HUMERUS]) / (
            2 * step) @ rotation.T
        axes.append(np.array([rate[2, 1] - rate[1, 2], rate[0, 2] - rate[2, 0],
                              rate[1, 0] - rate[0, 1]]) / 2.0)
    return np.array(axes)


@pytest.mark.parametrize("pose", [(0.3, (45 * DEGREE, 0.05, -0.3)),
                                  (0.1, (20 * DEGREE, -0.2, 0.4)),
                                  (0.2, (60 * DEGREE, 0.0, -0.2)),
                                  (0.35, (100 * DEGREE, 0.1, -0.5))])
def test_moment_arms_are_the_path_lengths_derivatives(pose):
    """Virtual work: a line's moment per unit tension about HH (eq. 7, in J) projected on
    u_k is minus the derivative of its length by theta_k, at poses where no wrap starts
    or ends within the stencil (the same path sizes: the length is smooth there). The
    derivative by the 4th-order central difference, h = 1e-3 rad: truncation ~h^4 L^(5)
    ~ 1e-13 m, rounding eps L / h ~ 1e-13 m, the double wrap's 1e-13 m convergence over
    h; tolerance 5e-11 m (moment arms up to 0.02 m; seen <= 3.4e-12 m)."""
    beta, angles = pose[0], np.array(pose[1])
    muscles = muscle_geometry(GEOMETRY, beta, angles, SEATED)
    axes = partial_angular_velocities(beta, angles, SEATED)
    compiled, h, sizes = CompiledMuscles(GEOMETRY, muscle_lines()), 1e-3, set()

    def lengths(k, offset):
        shifted = angles.copy()
        shifted[k] += offset
        compiled.evaluate(beta, shifted, SEATED)
        sizes.add(tuple(compiled.path_sizes))
        return compiled.lengths.copy()
    for k in range(3):
        derivative = (8 * (lengths(k, h) - lengths(k, -h))
                      - (lengths(k, 2 * h) - lengths(k, -2 * h))) / (12 * h)
        moment_arms = axes[k] @ (GEOMETRY.joint_axes_in_scapula @ muscles.moments)
        assert np.abs(derivative + moment_arms).max() <= 5e-11, k
    assert len(sizes) == 1


def test_the_paths_run_through_their_points_and_touch_their_cylinders():
    """Over the run's poses: each path starts at its origin and ends at its insertion (the
    lines' first and last points placed by their bodies), its length is at least the
    polyline's through its points, and the force direction is a unit vector."""
    compiled = CompiledMuscles(GEOMETRY, muscle_lines())
    lines = muscle_lines()
    for beta, angles, translation in run_poses(10):
        poses = BodyPoses.at(GEOMETRY, beta, angles, translation)
        paths = compiled.path_points(beta, angles, translation)
        for line, points in zip(lines, paths):
            for (body, local), point in ((line.points[0], points[0]),
                                         (line.points[-1], points[-1])):
                k = BODIES.index(body)
                np.testing.assert_allclose(point, poses.origins[k] + poses.rotations[k] @ local,
                                           rtol=0, atol=1e-15)
        polyline = [np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)) for p in paths]
        assert np.all(compiled.lengths >= np.array(polyline) - 1e-15)
        np.testing.assert_allclose(np.linalg.norm(compiled.directions, axis=1), 1.0,
                                   rtol=1e-15)
