"""CartilageContact physics (paper eq. 5) against analytic and independent references."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from components.cartilage_contact.contact import (ContactParameterError, ContactParameters,
                                                  PressureGrid, evaluate_contact)
from components.cartilage_contact.patch import cap_half_angle
from components.cartilage_contact.pressure import elastic_pressure

DEFAULT = ContactParameters()
R_G, R_H, B = DEFAULT.glenoid_radius, DEFAULT.humeral_head_radius, DEFAULT.cartilage_thickness
SEAT = R_G - R_H
ZERO = np.zeros(3)


def pushed(depth):
    """Head centre pushed straight into the fossa along -z_J by `depth`."""
    return np.array([0.0, 0.0, -(SEAT + depth)])


def axisymmetric_force(params, depth):
    """Independent 1-D adaptive quadrature of eq. 5 for a straight push (no damping)."""
    distance = SEAT + depth
    half_angle = cap_half_angle(distance, R_H, R_G)

    def integrand(alpha):
        radius = math.sqrt(distance ** 2 + R_H ** 2 + 2 * distance * R_H * math.cos(alpha))
        pressure, _ = elastic_pressure(radius - R_G, params.aggregate_modulus, B,
                                       params.strain_limit)
        normal_along_axis = (distance + R_H * math.cos(alpha)) / radius
        return 2 * math.pi * R_H ** 2 * float(pressure) * normal_along_axis * math.sin(alpha)

    return quad(integrand, 0.0, half_angle, epsabs=0.0, epsrel=1e-13, limit=200)[0]


def finite_difference(function, point, step):
    columns = []
    for j in range(3):
        offset = np.zeros(3)
        offset[j] = step
        columns.append((function(point + offset) - function(point - offset)) / (2 * step))
    return np.array(columns).T


@pytest.mark.parametrize("depth", [0.1e-3, 0.5e-3, 1.1e-3])
def test_straight_push_force_is_lateral_and_matches_quadrature(depth):
    state = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
    reference = axisymmetric_force(DEFAULT, depth)
    assert abs(state.force[0]) < 1e-9 * state.force[2]
    assert abs(state.force[1]) < 1e-9 * state.force[2]
    assert state.force[2] > 0.0
    assert abs(state.force[2] - reference) < 0.005 * reference       # issue: 0.5 %
    assert abs(state.force[2] - reference) < 1e-6 * reference        # measured: spectral
    np.testing.assert_allclose(state.moment, -np.cross(pushed(depth), state.force), atol=1e-12)
    assert state.peak_strain == pytest.approx(depth / B, rel=1e-12)


def test_moment_about_head_centre_is_minus_r_cross_f_off_axis():
    centre = np.array([0.4e-3, -0.3e-3, -(SEAT + 0.7e-3)])
    state = evaluate_contact(DEFAULT, centre, np.array([1e-3, 0, 0]), np.array([0.2, 0.5, 0.1]))
    np.testing.assert_allclose(state.moment, -np.cross(centre, state.force), rtol=1e-12)
    assert np.linalg.norm(state.moment) > 0.0


def test_convergence_with_resolution_is_spectral():
    depth = 1.0e-3
    reference = axisymmetric_force(DEFAULT, depth)
    errors = []
    for rings in (3, 4, 5, 6):
        params = ContactParameters(surface_resolution=rings)
        errors.append(abs(evaluate_contact(params, pushed(depth), ZERO, ZERO).force[2]
                          - reference) / reference)
    # Gauss-Legendre on the exact cap: the error drops by > 10x per added ring.
    assert all(later < earlier / 10 for earlier, later in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-8


def test_contact_area_is_the_analytic_cap_area():
    depth = 0.8e-3
    half_angle = cap_half_angle(SEAT + depth, R_H, R_G)
    state = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
    assert state.contact_area == pytest.approx(2 * math.pi * R_H ** 2 * (1 - math.cos(half_angle)),
                                               rel=1e-12)


POSES = [np.array([0.0, 0.0, -(SEAT + 0.6e-3)]),
         np.array([0.5e-3, -0.4e-3, -(SEAT + 0.9e-3)]),
         np.array([-0.8e-3, 1.1e-3, -(SEAT + 0.3e-3)])]


@pytest.mark.parametrize("centre", POSES)
def test_elastic_stiffness_matches_finite_differences_at_default_resolution(centre):
    state = evaluate_contact(DEFAULT, centre, ZERO, ZERO)
    numeric = finite_difference(lambda r: evaluate_contact(DEFAULT, r, ZERO, ZERO).force,
                                centre, 1e-8)
    assert np.abs(state.stiffness - numeric).max() < 1e-4 * np.abs(numeric).max()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_damped_jacobians_match_finite_differences(seed):
    # Moving head: the damping's onset and the no-adhesion clamp put kinks in the integrand,
    # so the quadrature converges algebraically there; 32 rings give ~5e-5.
    rng = np.random.default_rng(seed)
    params = ContactParameters(surface_resolution=32)
    centre = POSES[1] + rng.normal(size=3) * 2e-4
    velocity, omega = rng.normal(size=3) * 1e-3, rng.normal(size=3) * 0.5
    state = evaluate_contact(params, centre, velocity, omega)
    stiffness = finite_difference(
        lambda r: evaluate_contact(params, r, velocity, omega).force, centre, 1e-8)
    damping = finite_difference(
        lambda v: evaluate_contact(params, centre, v, omega).force, velocity, 1e-5)
    assert np.abs(state.stiffness - stiffness).max() < 1e-4 * np.abs(stiffness).max()
    assert np.abs(state.damping - damping).max() < 1e-4 * np.abs(damping).max()


def test_rim_jacobian_matches_finite_differences_when_resolved():
    params = ContactParameters(surface_resolution=96, rim_half_axis_superior=0.0156,
                               rim_half_axis_anterior=0.0119, rim_transition_width=0.004)
    centre = np.array([0.5e-3, 1.0e-3, -(SEAT + 0.8e-3)])
    state = evaluate_contact(params, centre, ZERO, ZERO)
    numeric = finite_difference(lambda r: evaluate_contact(params, r, ZERO, ZERO).force,
                                centre, 1e-8)
    assert np.abs(state.stiffness - numeric).max() < 1e-4 * np.abs(numeric).max()


def test_elastic_contact_is_conservative_around_a_closed_loop():
    # Work of F along a closed circle of head positions (periodic trapezoid: spectral).
    count = 64
    angles = 2 * np.pi * np.arange(count) / count
    centre, radius = np.array([0.0, 0.0, -(SEAT + 0.7e-3)]), 0.4e-3
    work, magnitude = 0.0, 0.0
    for angle in angles:
        position = centre + radius * np.array([np.cos(angle), 0.6 * np.sin(angle),
                                               0.8 * np.sin(angle)])
        tangent = radius * np.array([-np.sin(angle), 0.6 * np.cos(angle), 0.8 * np.cos(angle)])
        force = evaluate_contact(DEFAULT, position, ZERO, ZERO).force
        work += force @ tangent * (2 * np.pi / count)
        magnitude += np.linalg.norm(force) * np.linalg.norm(tangent) * (2 * np.pi / count)
    assert abs(work) < 1e-9 * magnitude
    stiffness = evaluate_contact(DEFAULT, centre + 0.2e-3, ZERO, ZERO).stiffness
    np.testing.assert_allclose(stiffness, stiffness.T, atol=1e-9 * np.abs(stiffness).max())


def test_damping_opposes_penetration_rate_and_never_adheres():
    centre = pushed(0.6e-3)
    static = evaluate_contact(DEFAULT, centre, ZERO, ZERO).force[2]
    inward = evaluate_contact(DEFAULT, centre, np.array([0, 0, -0.01]), ZERO).force[2]
    outward = evaluate_contact(DEFAULT, centre, np.array([0, 0, 0.01]), ZERO).force[2]
    assert inward > static > outward > 0.0
    fast_out = evaluate_contact(DEFAULT, centre, np.array([0, 0, 10.0]), ZERO)
    assert fast_out.force[2] == 0.0 and fast_out.peak_pressure == 0.0


def test_overcompression_is_finite_c1_and_flagged():
    limit_depth = DEFAULT.strain_limit * B
    below = evaluate_contact(DEFAULT, pushed(0.5 * limit_depth), ZERO, ZERO)
    assert not below.overcompressed
    far = evaluate_contact(DEFAULT, pushed(1.2 * B), ZERO, ZERO)     # u > b
    assert far.overcompressed and np.all(np.isfinite(far.force))
    # C1 across the limit: pressure and its slope continuous at eps_L.
    tiny = 1e-9 * B
    (p_lo, p_hi), (s_lo, s_hi) = elastic_pressure(
        np.array([limit_depth - tiny, limit_depth + tiny]), DEFAULT.aggregate_modulus, B,
        DEFAULT.strain_limit)
    assert p_hi - p_lo == pytest.approx(2 * tiny * s_lo, rel=1e-5)
    assert s_hi == pytest.approx(s_lo, rel=1e-6)


def test_head_outside_the_fossa_gives_zero_force_and_a_flag():
    rimmed = ContactParameters(rim_half_axis_superior=0.0156, rim_half_axis_anterior=0.0119)
    direction = np.array([0.0, 0.9, -0.1]) / np.linalg.norm([0.0, 0.9, -0.1])
    state = evaluate_contact(rimmed, direction * (SEAT + 0.5e-3), ZERO, ZERO)
    assert state.outside_fossa and np.all(state.force == 0.0)
    beyond_equator = evaluate_contact(DEFAULT, np.array([0.0, 0.0, SEAT + 0.5e-3]), ZERO, ZERO)
    assert beyond_equator.outside_fossa and np.all(beyond_equator.force == 0.0)
    assert not evaluate_contact(rimmed, pushed(0.5e-3), ZERO, ZERO).outside_fossa


def test_no_contact_when_seated_or_lifted():
    for centre in (pushed(0.0), pushed(-0.5e-3), ZERO):
        state = evaluate_contact(DEFAULT, centre, ZERO, ZERO)
        assert np.all(state.force == 0.0) and state.contact_point_count == 0


def test_pressure_grid_peaks_at_the_deepest_point():
    depth = 0.9e-3
    grid = PressureGrid(DEFAULT, 0.004, 9)(pushed(depth), ZERO, ZERO)
    state = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
    assert grid[4, 4] == pytest.approx(state.peak_pressure, rel=1e-12)
    np.testing.assert_allclose(grid, grid.T, rtol=1e-12)
    np.testing.assert_allclose(grid, grid[::-1, ::-1], rtol=1e-12)
    assert grid.max() == grid[4, 4]


@pytest.mark.parametrize("name, value", [
    ("glenoid_radius", 0.030), ("glenoid_radius", 0.020), ("cartilage_thickness", 0.0),
    ("cartilage_thickness", -1e-3), ("aggregate_modulus", 0.0), ("damping_coefficient", -1.0),
    ("surface_resolution", 2), ("surface_resolution", 5.5), ("strain_limit", 1.0),
    ("aggregate_modulus", float("nan")), ("rim_half_axis_superior", 0.01),
])
def test_bad_parameters_name_the_parameter(name, value):
    with pytest.raises(ContactParameterError) as raised:
        ContactParameters(**{name: value}).validate()
    expected = "rim_half_axis_anterior" if name == "rim_half_axis_superior" else name
    assert raised.value.parameter == expected
