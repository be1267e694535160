"""CartilageContact physics (paper eq. 5, `kernels.py`) against independent references:
adaptive quadrature of eq. 5 in other coordinates with complex-step derivatives, closed
forms (the log law, the cap area, the small-penetration limit), finite differences of the
kernel's own force, conservation, and root finding for the pressure grid."""
import math

import numpy as np
import pytest
from scipy.integrate import quad, quad_vec
from scipy.optimize import brentq

from components.cartilage_contact.contact import (ContactParameterError, ContactParameters,
                                                  evaluate_contact)
from components.cartilage_contact.kernels import CompiledContact

DEFAULT = ContactParameters()
R_G, R_H, B = DEFAULT.glenoid_radius, DEFAULT.humeral_head_radius, DEFAULT.cartilage_thickness
S, C, LIMIT = DEFAULT.aggregate_modulus, DEFAULT.damping_coefficient, DEFAULT.strain_limit
SEAT = R_G - R_H
ZERO = np.zeros(3)
RIMMED = dict(rim_half_axis_superior=0.0156, rim_half_axis_anterior=0.0119)
COMPLEX_STEP = 1e-30


def pushed(depth):
    """Head centre pushed straight into the fossa along -z_J by `depth`."""
    return np.array([0.0, 0.0, -(SEAT + depth)])


def log_law(penetration, modulus=S, thickness=B, limit=LIMIT):
    """Elastic pressure of eq. 5, -s ln(1 - u/b), continued linearly past the strain limit."""
    strain = penetration / thickness
    if strain <= limit:
        return -modulus * math.log1p(-strain)
    return -modulus * math.log1p(-limit) + modulus / (1.0 - limit) * (strain - limit)


def onset_step(penetration, onset_depth=DEFAULT.onset_depth):
    """The damping's C1 switch H(u / u_on) = 3t^2 - 2t^3 on [0, 1]."""
    t = min(max(penetration / onset_depth, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def cap_half_angle(distance):
    """alpha_0 of the cap: the law of cosines in the triangle glenoid centre, head centre,
    intersection circle (|r_HH + r_h m| = r_g)."""
    return math.acos((R_G ** 2 - R_H ** 2 - distance ** 2) / (2.0 * R_H * distance))


def axisymmetric_force(depth):
    """Straight push at rest: F_z by 1-D adaptive quadrature of eq. 5 in the polar angle."""
    distance = SEAT + depth

    def integrand(alpha):
        radius = math.sqrt(distance ** 2 + R_H ** 2 + 2 * distance * R_H * math.cos(alpha))
        normal_along_axis = (distance + R_H * math.cos(alpha)) / radius
        return (2 * math.pi * R_H ** 2 * log_law(radius - R_G) * normal_along_axis
                * math.sin(alpha))

    return quad(integrand, 0.0, cap_half_angle(distance), epsabs=0.0, epsrel=1e-13,
                limit=200)[0]


def cap_oracle(params, centre, velocity, omega, azimuths=128):
    """(area, F, K, D) of eq. 5 without a rim, for a pose where the integrand is analytic
    on the cap (strain below the limit, penetration below the onset depth: H(t) = 3t^2 -
    2t^3, pressure > 0). Coordinates: the cap's disc rho = sin(alpha) in a frame of its own,
    dA = r_h^2 rho / sqrt(1 - rho^2) d rho d phi; scipy's adaptive Gauss-Kronrod in rho,
    the periodic trapezoid rule in phi. K and D by the complex step of the integrand at
    fixed head direction m (Leibniz: the integrand vanishes on the cap boundary)."""
    r_h, r_g, b = params.humeral_head_radius, params.glenoid_radius, params.cartilage_thickness
    distance = np.linalg.norm(centre)
    axis = centre / distance
    first = np.array([0.3, -0.5, 0.8]) - (np.array([0.3, -0.5, 0.8]) @ axis) * axis
    first /= np.linalg.norm(first)
    second = np.cross(axis, first)
    phi = 2 * np.pi * np.arange(azimuths) / azimuths
    steps = np.zeros((7, 2, 3), complex)           # none, then r_HH + i h e_j, v + i h e_j
    for j in range(3):
        steps[1 + j, 0, j] = steps[4 + j, 1, j] = 1j * COMPLEX_STEP

    def ring(rho):
        arm = r_h * (math.sqrt(1 - rho ** 2) * axis[:, None]
                     + rho * (np.cos(phi) * first[:, None] + np.sin(phi) * second[:, None]))
        point = centre[None, :, None] + steps[:, 0, :, None] + arm[None]
        radius = np.sqrt((point * point).sum(axis=1))
        normal = point / radius[:, None]
        penetration = radius - r_g
        surface_velocity = velocity[None, :, None] + steps[:, 1, :, None] + np.cross(
            omega, arm, axis=0)[None]
        rate = (normal * surface_velocity).sum(axis=1)
        onset = penetration / params.onset_depth
        assert np.all(penetration.real < min(params.strain_limit * b, params.onset_depth))
        pressure = (-params.aggregate_modulus * np.log1p(-penetration / b)
                    + params.damping_coefficient * rate * onset ** 2 * (3 - 2 * onset))
        assert np.all(pressure.real > 0.0)
        force = -2 * np.pi * (pressure[:, None] * normal).mean(axis=2)
        return r_h ** 2 * rho / math.sqrt(1 - rho ** 2) * np.concatenate([
            [2 * np.pi], force[0].real, (force[1:4].imag / COMPLEX_STEP).T.ravel(),
            (force[4:7].imag / COMPLEX_STEP).T.ravel()])

    rho_max = math.sin(cap_half_angle(distance))
    total, _ = quad_vec(ring, 0.0, rho_max, epsabs=0.0, epsrel=1e-14, limit=500)
    return total[0], total[1:4], total[4:13].reshape(3, 3), total[13:].reshape(3, 3)


def relative(actual, expected):
    return np.max(np.abs(np.asarray(actual) - expected)) / np.max(np.abs(expected))


def finite_difference(function, point, step):
    columns = []
    for j in range(3):
        offset = np.zeros(3)
        offset[j] = step
        columns.append((function(point + offset) - function(point - offset)) / (2 * step))
    return np.array(columns).T


MOVING = [  # (centre, velocity, omega): off-axis, sliding, spinning, pushing in or out
    (np.array([0.5e-3, -0.4e-3, -(SEAT + 0.9e-3)]), np.array([2e-3, -1e-3, -1e-2]),
     np.array([0.3, -0.5, 0.2])),
    (np.array([-0.8e-3, 1.1e-3, -(SEAT + 0.3e-3)]), np.array([-4e-3, 0.0, 3e-3]),
     np.array([-1.0, 0.4, 0.6])),
]


@pytest.mark.parametrize("centre, velocity, omega", MOVING)
def test_wrench_and_jacobians_match_quadrature_in_other_coordinates(centre, velocity, omega):
    """Where eq. 5's integrand is analytic (damping onset wider than the penetration) the
    kernel's Gauss rule converges spectrally: at 12 rings F, K = dF/dr and D = dF/dv
    agree with the oracle to <= 1e-12 of their largest entry (measured ~3e-15); at the
    default 6 rings to ~1e-9."""
    smooth = ContactParameters(onset_depth=5e-3, surface_resolution=12)
    area, force, stiffness, damping = cap_oracle(smooth, centre, velocity, omega)
    state = evaluate_contact(smooth, centre, velocity, omega)
    assert relative(state.force, force) < 1e-12
    assert relative(state.stiffness, stiffness) < 1e-12
    assert relative(state.damping, damping) < 1e-12
    assert state.contact_area == pytest.approx(area, rel=1e-12)
    scale = np.linalg.norm(centre) * np.linalg.norm(force)   # M = -r x F nearly cancels
    assert np.max(np.abs(state.moment + np.cross(centre, force))) < 1e-12 * scale
    default = evaluate_contact(ContactParameters(onset_depth=5e-3), centre, velocity, omega)
    assert relative(default.force, force) < 1e-8
    assert relative(default.stiffness, stiffness) < 1e-8


@pytest.mark.parametrize("depth", [0.1e-3, 0.5e-3, 1.1e-3])
def test_straight_push_force_is_axial_and_matches_quadrature(depth):
    """At the default 6 rings to 1e-6 (the measured spectral error is ~1e-8); at 12 rings
    to 1e-12 of the adaptive 1-D quadrature."""
    reference = axisymmetric_force(depth)
    state = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
    assert abs(state.force[0]) < 1e-12 * state.force[2]
    assert abs(state.force[1]) < 1e-12 * state.force[2]
    assert state.force[2] == pytest.approx(reference, rel=1e-6)
    fine = evaluate_contact(ContactParameters(surface_resolution=12), pushed(depth), ZERO, ZERO)
    assert fine.force[2] == pytest.approx(reference, rel=1e-12)
    assert state.peak_strain == pytest.approx(depth / B, rel=1e-12)


def test_small_penetration_matches_the_closed_form_to_first_order():
    """Straight push by d at rest. With q = |x|^2 the cap integral becomes one over the
    penetration u: F = (2 pi r_h / D) int_0^d p(u) (L - (2 r_g (d - u) + d^2 - u^2) / (2 D))
    du, D = r_g - r_h + d, L = r_g + d. With p = s (u/b + u^2 / (2 b^2)) (the log law to
    second order): F = pi s R d^2 / b [1 + d (1/r_g + 1/(3 b) - 4 / (3 (r_g - r_h)))
    + O(d^2)], R = r_h r_g / (r_g - r_h) (the linear foundation's leading term). The
    kernel against it to (1000 d)^2 (the O(d^2) remainder, ~3e-7 at d = 1 um)."""
    radius = R_H * R_G / SEAT
    first_order = 1.0 / R_G + 1.0 / (3.0 * B) - 4.0 / (3.0 * SEAT)       # -541.5 1/m
    for depth in (1e-6, 1e-5):
        force = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO).force[2]
        closed_form = math.pi * S * radius * depth ** 2 / B * (1.0 + first_order * depth)
        assert abs(force / closed_form - 1.0) < (1000.0 * depth) ** 2


def test_convergence_with_resolution_is_spectral():
    depth = 1.0e-3
    reference = axisymmetric_force(depth)
    errors = []
    for rings in (3, 4, 5, 6):
        params = ContactParameters(surface_resolution=rings)
        errors.append(abs(evaluate_contact(params, pushed(depth), ZERO, ZERO).force[2]
                          - reference) / reference)
    # Gauss-Legendre on the exact cap: the error drops by > 10x per added ring.
    assert all(later < earlier / 10 for earlier, later in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-8


def test_peak_pressure_is_the_closed_form_of_eq5_at_the_pole():
    """The cap's pole penetrates by the push depth d: p = -s ln(1 - d/b) + c du/dt H(d/u_on),
    to rounding (1e-12)."""
    for depth in (0.2e-3, 0.6e-3, 1.5e-3):
        rest = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
        assert rest.peak_pressure == pytest.approx(log_law(depth), rel=1e-12)
        pushing = evaluate_contact(DEFAULT, pushed(depth), np.array([0.0, 0.0, -0.01]), ZERO)
        expected = log_law(depth) + C * 0.01 * onset_step(depth)
        assert pushing.peak_pressure == pytest.approx(expected, rel=1e-12)
    beyond = evaluate_contact(DEFAULT, pushed(0.9 * B), ZERO, ZERO)
    assert beyond.peak_pressure == pytest.approx(log_law(0.9 * B), rel=1e-12)
    onset = DEFAULT.onset_depth / 2                                     # H(1/2) = 1/2
    half = evaluate_contact(DEFAULT, pushed(onset), np.array([0.0, 0.0, -0.01]), ZERO)
    assert half.peak_pressure == pytest.approx(log_law(onset) + 0.5 * C * 0.01, rel=1e-12)


def test_contact_area_is_the_analytic_cap_area():
    depth = 0.8e-3
    state = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
    expected = 2 * math.pi * R_H ** 2 * (1 - math.cos(cap_half_angle(SEAT + depth)))
    assert state.contact_area == pytest.approx(expected, rel=1e-12)


def test_moment_and_centre_of_pressure_follow_from_the_force():
    """M_HH = -r_HH x F (every pressure acts through the glenoid centre) to 1e-12 of
    |r_HH| |F|; the centre of pressure is on the glenoid sphere, against F."""
    centre, velocity, omega = MOVING[0]
    state = evaluate_contact(ContactParameters(**RIMMED), centre, velocity, omega)
    scale = np.linalg.norm(centre) * np.linalg.norm(state.force)
    assert np.max(np.abs(state.moment + np.cross(centre, state.force))) < 1e-12 * scale
    np.testing.assert_allclose(state.center_of_pressure,
                               -R_G * state.force / np.linalg.norm(state.force), rtol=1e-12)


POSES = [np.array([0.0, 0.0, -(SEAT + 0.6e-3)]),
         np.array([0.5e-3, -0.4e-3, -(SEAT + 0.9e-3)]),
         np.array([-0.8e-3, 1.1e-3, -(SEAT + 0.3e-3)])]


@pytest.mark.parametrize("centre", POSES)
def test_elastic_stiffness_matches_finite_differences_at_default_resolution(centre):
    state = evaluate_contact(DEFAULT, centre, ZERO, ZERO)
    numeric = finite_difference(lambda r: evaluate_contact(DEFAULT, r, ZERO, ZERO).force,
                                centre, 1e-8)
    assert relative(state.stiffness, numeric) < 1e-4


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
    assert relative(state.stiffness, stiffness) < 1e-4
    assert relative(state.damping, damping) < 1e-4


def test_rim_jacobian_matches_finite_differences_when_resolved():
    # The rim's C1 ramp: algebraic convergence, 96 rings resolve the 4-mm transition.
    params = ContactParameters(surface_resolution=96, rim_transition_width=0.004, **RIMMED)
    centre = np.array([0.5e-3, 1.0e-3, -(SEAT + 0.8e-3)])
    state = evaluate_contact(params, centre, ZERO, ZERO)
    numeric = finite_difference(lambda r: evaluate_contact(params, r, ZERO, ZERO).force,
                                centre, 1e-8)
    assert relative(state.stiffness, numeric) < 1e-4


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
    damping = evaluate_contact(DEFAULT, centre, np.array([0, 0, -0.01]), ZERO).damping
    assert np.all(np.linalg.eigvalsh(0.5 * (damping + damping.T)) <= 0.0)   # dissipative


def test_overcompression_is_finite_c1_and_flagged():
    limit_depth = LIMIT * B
    assert not evaluate_contact(DEFAULT, pushed(0.5 * limit_depth), ZERO, ZERO).overcompressed
    far = evaluate_contact(DEFAULT, pushed(1.2 * B), ZERO, ZERO)     # u > b
    assert far.overcompressed and np.all(np.isfinite(far.force))
    # C1 across the limit: the pole's pressure and its slope continuous at eps_L.
    tiny = 1e-7 * B
    peak = [evaluate_contact(DEFAULT, pushed(limit_depth + k * tiny), ZERO, ZERO).peak_pressure
            for k in (-2, -1, 1, 2)]
    slope_below, slope_above = (peak[1] - peak[0]) / tiny, (peak[3] - peak[2]) / tiny
    assert slope_above == pytest.approx(S / (B * (1 - LIMIT)), rel=1e-5)
    assert slope_below == pytest.approx(slope_above, rel=1e-5)
    assert peak[2] - peak[1] == pytest.approx(2 * tiny * slope_above, rel=1e-5)


def test_head_outside_the_fossa_gives_zero_force_and_a_flag():
    rimmed = ContactParameters(**RIMMED)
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
        assert np.all(state.stiffness == 0.0) and state.peak_strain == 0.0


def test_pressure_grid_peaks_at_the_deepest_point():
    depth = 0.9e-3
    grid = CompiledContact(DEFAULT, 0.004, 9).grid(pushed(depth), ZERO, ZERO)
    state = evaluate_contact(DEFAULT, pushed(depth), ZERO, ZERO)
    assert grid[4, 4] == pytest.approx(state.peak_pressure, rel=1e-12)
    np.testing.assert_allclose(grid, grid.T, rtol=1e-12)
    np.testing.assert_allclose(grid, grid[::-1, ::-1], rtol=1e-12)
    assert grid.max() == grid[4, 4]


@pytest.mark.parametrize("rim", [{}, RIMMED], ids=["no rim", "rim"])
def test_pressure_grid_matches_eq5_at_the_head_point_found_by_root_finding(rim):
    """Each grid point: the head point on its glenoid normal by Brent's method on
    |t n - r_HH| = r_h, eq. 5 there in closed form (rim: full cartilage inside the ramp,
    none outside the rim); to 1e-12 of the grid's peak."""
    params = ContactParameters(rim_transition_width=1e-4, **rim)
    spacing, size = 0.003, 9
    centre, velocity, omega = MOVING[0]
    grid = CompiledContact(params, spacing, size).grid(centre, velocity, omega)
    expected = np.zeros((size, size))
    for i in range(size):
        for j in range(size):
            x, y = spacing * (j - 4), spacing * (i - 4)
            if rim and math.hypot(x / 0.0119, y / 0.0156) > 1 - 0.05:
                continue                    # the ramp and beyond (within 5 % of the rim)
            normal = np.array([x, y, -math.sqrt(R_G ** 2 - x * x - y * y)]) / R_G
            reach = brentq(lambda t: np.linalg.norm(t * normal - centre) - R_H, R_G - 0.01,
                           R_G + 0.01, xtol=1e-18, rtol=1e-15)
            penetration = reach - R_G
            if penetration <= 0.0:
                continue
            rate = normal @ (velocity + np.cross(omega, reach * normal - centre))
            expected[i, j] = max(log_law(penetration) + C * rate * onset_step(penetration),
                                 0.0)
    covered = expected > 0.0
    assert covered.sum() >= 9
    assert np.max(np.abs(grid[covered] - expected[covered])) < 1e-12 * expected.max()
    if rim:                                 # the points beyond the rim read zero
        x = spacing * (np.arange(size) - 4)
        beyond = np.hypot(x[None, :] / 0.0119, x[:, None] / 0.0156) > 1.0
        assert beyond.any() and np.all(grid[beyond] == 0.0)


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
