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


# ----- the derivatives of the rhythm, the profile and their composition against oracles -----
def logistic_taylor(x0, order):
    """Taylor coefficients of sigma(x0 + s) = 1 / (1 + e^-x0 e^-s) up to s^order, by the
    reciprocal series of 1 + e^-x0 sum (-s)^n / n! (an independent route to sigma^(k))."""
    import math
    e = math.exp(-x0)
    f = [1.0 + e] + [e * (-1.0) ** n / math.factorial(n) for n in range(1, order + 1)]
    r = [1.0 / f[0]]
    for n in range(1, order + 1):
        r.append(-sum(f[i] * r[n - i] for i in range(1, n + 1)) / f[0])
    return r


def test_the_rhythms_derivatives_are_the_logistic_series_to_1e_12():
    """beta^(k) = sigma^(k-1)(x)
    / (3 w^(k-1)), sigma^(m) = m! a_m of `logistic_taylor`, over -0.3..2.8 rad (the rounded
    corner at 30 deg and the straight parts): each order within 1e-12 of its largest value;
    beta itself is the softplus difference; de Groot & Brand is linear."""
    import math
    from components.common.shoulder import (INMAN_REST, INMAN_ROUNDING, INMAN_START,
                                            SCAPULA_ORDER, rhythm_derivatives)
    w = INMAN_ROUNDING
    elevations = np.linspace(-0.3, 2.8, 311)
    got = np.array([rhythm_derivatives(e, INMAN) for e in elevations])
    want = np.empty_like(got)
    for row, e in zip(want, elevations):
        x = (e - INMAN_START) / w
        a = logistic_taylor(x, SCAPULA_ORDER - 1)
        row[0] = w * (math.log1p(math.exp(x)) - INMAN_REST) / 3.0
        row[1:] = [math.factorial(m) * a[m] / (3.0 * w ** m) for m in range(SCAPULA_ORDER)]
    scale = np.abs(want).max(axis=0)
    assert np.all(np.abs(got - want).max(axis=0) <= 1e-12 * scale), np.abs(got - want).max(
        axis=0) / scale
    linear = rhythm_derivatives(1.0, DE_GROOT_BRAND)
    assert list(linear) == [0.396, 0.396] + [0.0] * (SCAPULA_ORDER - 1)


def test_the_profiles_derivatives_are_the_quintics_to_1e_14():
    """HT^(k) = HT_f s^(k)(tau) / T^k with s^(k) from numpy.polynomial's derivatives of
    10 tau^3 - 15 tau^4 + 6 tau^5, over the motion; at rest before and after (HT_f, 0...)."""
    from numpy.polynomial import polynomial
    profile = AbductionProfile(150.0 * DEGREE, 7.2, INMAN, 0.5)
    final, duration, start = profile.final_elevation, profile.duration, profile.start_time
    quintic = (0.0, 0.0, 0.0, 10.0, -15.0, 6.0)
    times = np.linspace(start, start + duration, 400, endpoint=False)
    got = np.array([profile.elevation_derivatives(t) for t in times])
    want = np.array([[final * polynomial.polyval((t - start) / duration,
                                                 polynomial.polyder(quintic, k)) / duration ** k
                      for k in range(7)] for t in times])
    scale = np.abs(want).max(axis=0)
    assert np.all(np.abs(got - want).max(axis=0) <= 1e-14 * np.maximum(scale, 1e-300))
    assert list(profile.elevation_derivatives(0.2)) == [0.0] * 7
    assert list(profile.elevation_derivatives(start + duration)) == [final] + [0.0] * 6


def polynomial_derivatives(coefficients, x, count):
    """p(x), p'(x), ..., p^(count-1)(x) of a polynomial (ascending coefficients), exactly
    for Fractions."""
    values, current = [], list(coefficients)
    for _ in range(count):
        values.append(sum(c * x ** i for i, c in enumerate(current)))
        current = [i * c for i, c in enumerate(current)][1:] or [0]
    return values


def test_faa_di_bruno_is_the_derivatives_of_a_composed_polynomial_to_1e_13():
    """compose(P^(k)(G(t0)), G^(k)(t0)) = (P o G)^(k)(t0), k = 0..6, for random polynomials P
    and G of degree 6 with rational coefficients and t0, the oracle P o G in exact rational
    arithmetic; within 1e-13 of the largest (P o G)^(k)(t0)."""
    from fractions import Fraction
    from components.common.shoulder import compose
    rng = np.random.default_rng(11)
    for _ in range(20):
        outer_p, inner_p = ([Fraction(int(n), 16) for n in rng.integers(-32, 33, size=7)]
                            for _ in range(2))
        t0 = Fraction(int(rng.integers(-16, 17)), 16)
        composed = [Fraction(0)]
        for coefficient in outer_p[::-1]:                  # Horner: P(G) = (...) G + p_k
            product = [Fraction(0)] * (len(composed) + len(inner_p) - 1)
            for i, a in enumerate(composed):
                for j, b in enumerate(inner_p):
                    product[i + j] += a * b
            product[0] += coefficient
            composed = product
        inner = polynomial_derivatives(inner_p, t0, 7)
        outer = polynomial_derivatives(outer_p, inner[0], 7)
        want = np.array([float(v) for v in polynomial_derivatives(composed, t0, 7)])
        got = compose(np.array([float(v) for v in outer]), np.array([float(v) for v in inner]))
        assert np.all(np.abs(got - want) <= 1e-13 * np.abs(want).max()), (got - want)
