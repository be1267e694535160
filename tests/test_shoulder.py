"""Shared shoulder geometry: frames from the data set, rhythm, abduction profile."""

import numpy as np
import pytest

from components.common.shoulder import (DE_GROOT_BRAND, DEGREE, INMAN, AbductionProfile,
                                        scapula_rotation, shoulder_data, shoulder_geometry)

GEOMETRY = shoulder_geometry(0.032, 0.030)


def test_joint_frame_is_orthonormal_with_z_along_the_glenoid_normal():
    axes = GEOMETRY.joint_axes_in_scapula
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(axes[:, 2], GEOMETRY.glenoid_normal_in_scapula, atol=1e-12)
    assert axes[2, 1] > 0.99                       # y_J ~ superior (Z_S)
    # seated head centre = GC + r_h n, deepest fossa point = GC (data set's placement)
    seated_in_scapula = GEOMETRY.joint_origin_in_scapula + axes @ GEOMETRY.seated_head_in_joint
    np.testing.assert_allclose(seated_in_scapula, GEOMETRY.glenoid_centre_in_scapula
                               + 0.030 * GEOMETRY.glenoid_normal_in_scapula, atol=1e-15)


def test_rest_pose_matrices_are_rotations_close_to_the_data():
    data = shoulder_data()["frames"]
    raw = np.array(data["rest_pose_R_scapula_from_humerus"])
    np.testing.assert_allclose(GEOMETRY.humerus_rest_in_scapula, raw, atol=1e-5)
    for matrix in (GEOMETRY.humerus_rest_in_scapula, GEOMETRY.scapula_rest_in_thorax):
        np.testing.assert_allclose(matrix @ matrix.T, np.eye(3), atol=1e-14)
    # the humeral shaft hangs almost vertically in T at rest (y_T superior)
    shaft = GEOMETRY.scapula_rest_in_thorax @ GEOMETRY.humerus_rest_in_scapula[:, 2]
    assert shaft[1] > 0.98


@pytest.mark.parametrize("rhythm, final_deg", [(INMAN, 40.0), (DE_GROOT_BRAND, 59.4)])
def test_rhythms_at_150_degrees(rhythm, final_deg):
    beta, slope, _ = scapula_rotation(150 * DEGREE, rhythm)
    assert beta / DEGREE == pytest.approx(final_deg, abs=0.01)
    assert scapula_rotation(0.0, rhythm)[0] == 0.0


def test_inman_rhythm_is_still_below_30_degrees_and_two_to_one_above():
    assert scapula_rotation(10 * DEGREE, INMAN)[0] / DEGREE < 0.05
    assert scapula_rotation(90 * DEGREE, INMAN)[1] == pytest.approx(1 / 3, rel=1e-5)


def test_profile_has_zero_rate_and_acceleration_at_both_ends():
    profile = AbductionProfile()
    for time in (0.0, 7.2):
        _, rate, curvature = profile.elevation(time)
        assert rate == 0.0 and abs(curvature) < 1e-12
    assert profile.elevation(7.2)[0] == pytest.approx(150 * DEGREE, rel=1e-12)
    assert profile.elevation(3.6)[0] == pytest.approx(75 * DEGREE, rel=1e-12)
    # derivatives are consistent with the values (central differences)
    h = 1e-5
    for time in (1.0, 3.0, 5.5):
        value = lambda t: profile.gh_elevation(t)[0]
        assert profile.gh_elevation(time)[1] == pytest.approx(
            (value(time + h) - value(time - h)) / (2 * h), rel=1e-6)
        beta = lambda t: profile.scapula(t)[1]
        assert profile.scapula(time)[2] == pytest.approx(
            (beta(time + h) - beta(time - h)) / (2 * h), rel=1e-5, abs=1e-9)
