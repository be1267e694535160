"""Desired motion: scapular-plane abduction in the thorax (common.motion)."""

import numpy as np
import pytest

from components.common.motion import (DATA_SCAPULAR_PLANE, HANGING_GH_ANGLES,
                                      TERRIER_SCAPULAR_PLANE, THORAX_SCAPULAR_PLANE, UP,
                                      DesiredMotion, elevation_direction, shaft_elevation)
from components.common.rigid_body import ArmInertia, humerus_orientation
from components.common.shoulder import (DE_GROOT_BRAND, DEGREE, INMAN, AbductionProfile,
                                        scapula_rotation, shoulder_geometry)
from tests import hyperdual

GEOMETRY = shoulder_geometry(0.032, 0.030)


def humerus_in_thorax(angles, elevation, rhythm=INMAN):
    beta = scapula_rotation(elevation, rhythm)[0]
    return GEOMETRY.scapula_orientation(beta) @ humerus_orientation(GEOMETRY, angles)[0]


def test_the_elevation_plane_is_the_vertical_plane_28_deg_anterior_of_the_frontal_plane():
    direction = elevation_direction(GEOMETRY)
    assert direction[1] == 0.0 and np.linalg.norm(direction) == pytest.approx(1.0)
    assert np.degrees(np.arctan2(direction[0], direction[2])) == pytest.approx(28.5, abs=0.1)


@pytest.mark.parametrize("rhythm", [INMAN, DE_GROOT_BRAND])
def test_the_shaft_stays_in_the_plane_at_the_profile_elevation(rhythm):
    motion = DesiredMotion(GEOMETRY, AbductionProfile(rhythm=rhythm), -0.2)
    normal = np.cross(UP, elevation_direction(GEOMETRY))
    for elevation_deg in (0.0, 10.0, 45.0, 90.0, 135.0, 150.0):
        elevation = elevation_deg * DEGREE
        angles = motion.angles_at(elevation)
        humerus = humerus_in_thorax(angles, elevation, rhythm)
        assert humerus[:, 2] @ normal == pytest.approx(0.0, abs=1e-12)
        assert shaft_elevation(humerus) == pytest.approx(elevation, abs=1e-12)
        assert angles[2] == pytest.approx(-0.2 * elevation, rel=1e-14)


def test_the_arm_hangs_vertically_at_zero_elevation():
    humerus = humerus_in_thorax(HANGING_GH_ANGLES, 0.0)
    np.testing.assert_allclose(humerus[:, 2], UP, atol=1e-12)
    np.testing.assert_allclose(np.degrees(HANGING_GH_ANGLES), (-1.841, 9.592, 0.0), atol=1e-3)


def test_the_data_scapular_plane_option_rotates_about_the_scapula_normal():
    profile = AbductionProfile()
    motion = DesiredMotion(GEOMETRY, profile, 0.0, DATA_SCAPULAR_PLANE)
    for time in (1.0, 3.6, 7.2):
        angles, rates, accelerations = motion(time)
        gh = profile.gh_elevation(time)
        np.testing.assert_allclose([angles[0], rates[0], accelerations[0]], gh, atol=1e-9)
        assert angles[1] == rates[1] == accelerations[1] == 0.0


def gravity_moment(angles, elevation):
    """Moment of the arm's weight about HH, in T."""
    inertia = ArmInertia()
    centre = humerus_in_thorax(angles, elevation) @ inertia.center_of_mass
    return np.cross(centre, [0.0, -inertia.mass * inertia.gravity, 0.0])


def test_the_weight_needs_no_out_of_plane_moment_in_the_thorax_plane():
    """In the vertical plane the weight's moment is along the plane normal; in the data
    set's plane, tilted by 8.9 deg, it keeps an out-of-plane part ~ m g L sin(8.9 deg) (to
    10 %: the VHP shaft itself sits 0.7 deg off that plane)."""
    inertia = ArmInertia()
    normal = np.cross(UP, elevation_direction(GEOMETRY))
    tilted_normal = GEOMETRY.scapula_rest_in_thorax[:, 1]
    tilt = np.arcsin(abs(tilted_normal[1]))
    assert np.degrees(tilt) == pytest.approx(8.9, abs=0.05)
    vertical = DesiredMotion(GEOMETRY, AbductionProfile())
    tilted = DesiredMotion(GEOMETRY, AbductionProfile(), 0.0, DATA_SCAPULAR_PLANE)
    for elevation in np.radians([10.0, 60.0, 120.0]):
        moment = gravity_moment(vertical.angles_at(elevation), elevation)
        assert np.linalg.norm(np.cross(moment, normal)) < 1e-12
        moment = gravity_moment(tilted.angles_at(elevation), elevation)
        out_of_plane = moment - (moment @ tilted_normal) * tilted_normal
        assert np.linalg.norm(out_of_plane) == pytest.approx(
            inertia.mass * inertia.gravity * inertia.center_of_mass_distance * np.sin(tilt),
            rel=0.1)


def test_rates_and_accelerations_match_central_differences():
    motion = DesiredMotion(GEOMETRY, AbductionProfile(start_time=0.5), -0.2)
    h = 1e-5
    for time in (0.9, 2.0, 3.0, 4.5, 6.9):
        angles, rates, accelerations = motion(time)
        before, after = motion(time - h), motion(time + h)
        np.testing.assert_allclose(rates, (after[0] - before[0]) / (2 * h), rtol=1e-7,
                                   atol=1e-9)
        np.testing.assert_allclose(accelerations, (after[1] - before[1]) / (2 * h),
                                   rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(motion(0.2)[0], HANGING_GH_ANGLES, atol=1e-15)


def test_the_terrier_plane_option_is_the_vertical_plane_51_deg_anterior():
    direction = elevation_direction(GEOMETRY, TERRIER_SCAPULAR_PLANE)
    assert np.degrees(np.arctan2(direction[0], direction[2])) == pytest.approx(51.0, abs=0.1)
    motion = DesiredMotion(GEOMETRY, AbductionProfile(), 0.0, TERRIER_SCAPULAR_PLANE)
    normal = np.cross(UP, direction)
    for elevation in np.radians([30.0, 90.0, 150.0]):
        humerus = humerus_in_thorax(motion.angles_at(elevation), elevation)
        assert humerus[:, 2] @ normal == pytest.approx(0.0, abs=1e-12)
        assert shaft_elevation(humerus) == pytest.approx(elevation, abs=1e-12)


def rotation_y_dual(angle):
    c, s = hyperdual.cos(angle), hyperdual.sin(angle)
    return [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]


def rotation_x_dual(angle):
    c, s = hyperdual.cos(angle), hyperdual.sin(angle)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def apply(matrix, vector):
    return [sum((row[k] * vector[k] for k in range(3)), hyperdual.HyperDual(0.0))
            for row in matrix]


def dual(jet):
    """The hyper-dual number of x(t0 + e1 + e2) from x, x', x'' (tests/hyperdual.py)."""
    return hyperdual.HyperDual(jet[0], jet[1], jet[1], jet[2])


@pytest.mark.parametrize("plane", [THORAX_SCAPULAR_PLANE, TERRIER_SCAPULAR_PLANE])
@pytest.mark.parametrize("rhythm", [INMAN, DE_GROOT_BRAND])
def test_the_rates_and_accelerations_move_the_shaft_as_the_profile_does(plane, rhythm):
    """The forward kinematics of q_rd, q'_rd, q''_rd (eq. 12) as hyper-dual numbers, shaft(t)
    = R_TS0 R_y(-beta) R_y(-theta_1) R_x(theta_2) R_SH0 z with beta, beta', beta'' of the
    profile, against the profile's cos(HT) y_T - sin(HT) d: first and second time
    derivatives within 1e-12 of their largest value over the motion (exact up to rounding;
    the shaft's Jacobian in theta_1, theta_2 has full rank, so this fixes q'_rd and q''_rd);
    theta_3 = ratio x HT with its derivatives."""
    profile = AbductionProfile(150.0 * DEGREE, 7.2, rhythm, 0.5)
    motion = DesiredMotion(GEOMETRY, profile, -0.2, plane)
    rest = list(GEOMETRY.humerus_rest_in_scapula[:, 2])
    errors, scales = np.zeros(2), np.zeros(2)
    for time in np.linspace(0.0, 8.0, 161):
        angles, rates, accelerations = motion(time)
        theta_1, theta_2 = (dual((angles[k], rates[k], accelerations[k])) for k in (0, 1))
        beta, elevation = dual(profile.scapula(time)), dual(profile.elevation(time))
        scapula = [list(row) for row in GEOMETRY.scapula_rest_in_thorax]
        shaft = apply(scapula, apply(rotation_y_dual(-beta), apply(rotation_y_dual(-theta_1),
                                                                   apply(rotation_x_dual(
                                                                       theta_2), rest))))
        target = [hyperdual.cos(elevation) * UP[k] - hyperdual.sin(elevation) *
                  motion.direction[k] for k in range(3)]
        for order, part in enumerate(("b", "d")):
            got, want = (np.array(hyperdual.parts(v, part)) for v in (shaft, target))
            errors[order] = max(errors[order], np.abs(got - want).max())
            scales[order] = max(scales[order], np.abs(want).max())
        np.testing.assert_allclose(hyperdual.parts(shaft, "a"), hyperdual.parts(target, "a"),
                                   rtol=0, atol=1e-14)
        assert (angles[2], rates[2], accelerations[2]) == pytest.approx(
            tuple(-0.2 * v for v in profile.elevation(time)), rel=1e-15, abs=1e-300)
    assert np.all(errors <= 1e-12 * scales), errors / scales
