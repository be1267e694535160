"""The arm's integrators (`arm_dynamics.integrator`: RKF45 and the Rosenbrock 2(3) W-method,
numba kernels) on the arm itself, against scipy's DOP853 at 1e-13 on the same right-hand
side (`kernels.derivative`): the orders under step refinement, error control, failures.
The W-method's advantage on the stiff contact is tests/test_arm_dynamics.py's."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from components.arm_dynamics import integrator, kernels
from components.arm_dynamics.integrator import IntegrationError, IntegrationStats
from components.common import arm_equations
from components.common.rigid_body import ArmInertia
from components.common.shoulder import shoulder_geometry

GEOMETRY = shoulder_geometry(0.032, 0.030)
END = 0.2                                        # s


def problem(coupled):
    """(model, loads, y0): the arm swinging on a moving scapula, its head on a linear
    spring-damper about the seat (K = -2e4 N/m, D = -50 N s/m: |h lambda| < 1 at the
    largest step) with the Jacobians handed over (`coupled`) or the force held, and a held
    muscle-like wrench."""
    model = arm_equations.pack(GEOMETRY, ArmInertia())
    arm_equations.set_scapula(model, 0.0, (0.1, 0.3, -0.5, 2.0, 0.0, 0.0, 0.0))
    seated = GEOMETRY.seated_head_in_joint
    state = np.zeros(12)
    state[:3], state[6:9] = (0.6, 0.05, -0.1), (0.4, -0.1, 0.2)
    state[3:6], state[9:12] = seated + (1e-4, -2e-4, -3e-4), (1e-3, 2e-3, -1e-3)
    stiffness, damping = -2e4 * np.eye(3), -50.0 * np.eye(3)
    loads = np.zeros(arm_equations.LOADS_SIZE)
    force = stiffness @ (state[3:6] - seated) + damping @ state[9:12]
    loads[arm_equations.HELD_FORCE:arm_equations.HELD_FORCE + 3] = (5.0, 30.0, -60.0)
    loads[arm_equations.HELD_MOMENT:arm_equations.HELD_MOMENT + 3] = (0.5, -1.0, 0.2)
    loads[arm_equations.LINEAR_FORCE:arm_equations.LINEAR_FORCE + 3] = force
    loads[arm_equations.LINEAR_MOMENT:arm_equations.LINEAR_MOMENT + 3] = -np.cross(
        state[3:6], force)                                 # through the glenoid centre
    if coupled:
        loads[arm_equations.STIFFNESS:arm_equations.STIFFNESS + 9] = stiffness.ravel()
        loads[arm_equations.DAMPING:arm_equations.DAMPING + 9] = damping.ravel()
        loads[arm_equations.POINT:arm_equations.POINT + 3] = state[3:6]
        loads[arm_equations.RATE:arm_equations.RATE + 3] = state[9:12]
        loads[arm_equations.COUPLED] = 1.0
    return model, loads, state


def reference(model, loads, state):
    return solve_ivp(lambda t, y: kernels.derivative(model, loads, t, y), (0.0, END), state,
                     method="DOP853", rtol=1e-13, atol=1e-15).y[:, -1]


def error_at(rosenbrock, coupled, step=None, tolerance=None):
    """max |y(END) - reference| of fixed steps `step` (tolerances that accept every step)
    or of adaptive steps at `tolerance`."""
    model, loads, state = problem(coupled)
    if step is not None:
        settings = (step, 1e9, 1e9, step)
    else:
        settings = (1e-3, tolerance, tolerance, 0.1)
    end_state, _ = integrator.advance(model, loads, rosenbrock, 0.0, state, END,
                                      *settings, IntegrationStats())
    return np.abs(end_state - reference(model, loads, state)).max()


@pytest.mark.parametrize("coupled", [True, False], ids=["contact-jacobian", "no-jacobian"])
def test_the_w_method_is_second_order_with_its_approximate_jacobian(coupled):
    """A W-method keeps its order with an approximate J: the contact part only
    (`kernels.linearization`), or none (the wrench held: J = [[0, I], [0, 0]])."""
    errors = [error_at(True, coupled, step) for step in (0.01, 0.005, 0.0025)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 1.8) & (orders < 2.4)), orders


def test_rkf45_is_fourth_order():
    errors = [error_at(False, False, step) for step in (0.01, 0.005, 0.0025)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.5)), orders


def test_the_w_methods_global_error_follows_the_tolerance_as_tol_to_the_two_thirds():
    """Error per step control of a second-order method: global error ~ tol^(2/3), i.e.
    ~21.5x per factor 100 of tolerance (accepted within 10-45x)."""
    errors = [error_at(True, True, tolerance=tolerance) for tolerance in (1e-4, 1e-6, 1e-8)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 10) & (ratios < 45)), ratios


def test_a_step_below_the_minimum_fails_naming_the_time():
    model, loads, state = problem(True)
    with pytest.raises(IntegrationError, match=r"step size .* below minimum at t = 0 s"):
        integrator.advance(model, loads, True, 0.0, state, END, 1e-3, 1e-30, 1e-30, 0.1,
                           IntegrationStats(), min_step=1e-6)
