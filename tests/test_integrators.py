"""The arm's integrators: order under refinement, stiff stability, error control."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from components.arm_dynamics.integrator import (IntegrationStats, Rkf45, Rosenbrock23,
                                                integrate)


def oscillator(time, state):
    """A nonlinear, non-autonomous test problem (Duffing-type, forced)."""
    position, velocity = state
    return np.array([velocity, -4.0 * position - position ** 3 - 0.3 * velocity
                     + math.cos(2.0 * time)])


def exact_jacobian(time, state):
    return np.array([[0.0, 1.0], [-4.0 - 3.0 * state[0] ** 2, -0.3]])


def linearization_with(scale):
    return lambda time, state: (oscillator(time, state), scale * exact_jacobian(time, state))


def fixed_step_error(method, step, end=2.0):
    start = np.array([0.5, 0.0])
    state, _ = integrate(method, 0.0, start, end, step, 1e9, 1e9, step, IntegrationStats())
    reference = solve_ivp(oscillator, (0.0, end), start, method="DOP853", rtol=1e-13,
                          atol=1e-13).y[:, -1]
    return np.abs(state - reference).max()


@pytest.mark.parametrize("jacobian_scale", [1.0, 0.5, 0.0])
def test_rosenbrock23_is_second_order_with_any_jacobian(jacobian_scale):
    """A W-method keeps its order with an approximate J (here exact, halved and zero)."""
    method = Rosenbrock23(oscillator, linearization_with(jacobian_scale))
    errors = [fixed_step_error(method, step) for step in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.8) & (orders < 2.3)), orders


def test_rkf45_is_fourth_order():
    errors = [fixed_step_error(Rkf45(oscillator), step) for step in (0.04, 0.02, 0.01)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.5)), orders


RATE = -1.0e4
# y' = RATE (y - 1) + cos t: a stiff relaxation onto a slowly forced equilibrium, the
# structure of the head on the cartilage (stiff contact in r, r'; slow loads in t)
PARTICULAR = (-RATE / (1 + RATE ** 2), 1 / (1 + RATE ** 2))       # y_p = A cos t + B sin t


def relaxation(time, state):
    return RATE * (state - 1.0) + math.cos(time)


def relaxation_exact(time, start=2.0):
    a, b = PARTICULAR
    return (1.0 + a * math.cos(time) + b * math.sin(time)
            + (start - 1.0 - a) * math.exp(RATE * time))


def test_rosenbrock23_steps_over_a_stiff_mode_that_holds_rkf45_back():
    """The L-stable W-method's sub-step is set by accuracy (~240 over 1 s, |h lambda| up
    to 100), RKF45's by its stability interval (|h lambda| < ~3: ~3500)."""
    stiff = Rosenbrock23(relaxation, lambda t, y: (relaxation(t, y), np.array([[RATE]])))
    results = {}
    for name, method in (("rosenbrock23", stiff), ("rkf45", Rkf45(relaxation))):
        stats = IntegrationStats()
        state, _ = integrate(method, 0.0, np.array([2.0]), 1.0, 1e-5, 1e-6, 1e-8, 0.01, stats)
        results[name] = (abs(state[0] - relaxation_exact(1.0)), stats.accepted + stats.rejected)
    assert results["rosenbrock23"][0] < 1e-6 and results["rkf45"][0] < 1e-6
    assert results["rosenbrock23"][1] < 300
    assert results["rkf45"][1] > 10 * results["rosenbrock23"][1]


def test_rosenbrock23_global_error_follows_the_tolerance_as_tol_to_the_two_thirds():
    """Error per step control of a second-order method: global error ~ tol^(2/3), i.e.
    ~21.5x per factor 100 of tolerance (accepted within 10-45x)."""
    start = np.array([0.5, 0.0])
    reference = solve_ivp(oscillator, (0.0, 2.0), start, method="DOP853", rtol=1e-13,
                          atol=1e-13).y[:, -1]
    errors = []
    for tolerance in (1e-4, 1e-6, 1e-8):
        method = Rosenbrock23(oscillator, linearization_with(1.0))
        state, _ = integrate(method, 0.0, start, 2.0, 1e-3, tolerance, tolerance, 0.1,
                             IntegrationStats())
        errors.append(np.abs(state - reference).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 10) & (ratios < 45)), ratios
