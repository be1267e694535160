"""ArmDynamics physics (`common.arm_equations`, `arm_dynamics.kernels`; paper eqs. 1-4, 6):
analytic solutions, conservation, an independent Newton-Euler path in hyper-dual numbers,
Lagrange's mass matrix from the kinetic energy, the W-method's Jacobian against finite
differences."""
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from components.arm_dynamics.plant import ArmPlant, PlantSettings, ScapulaMotion, StepLoads
from components.cartilage_contact.contact import ContactParameters, evaluate_contact
from components.common import arm_equations
from components.common.motion import DesiredMotion
from components.common.rigid_body import ArmInertia, gh_angle_jacobian_condition
from components.common.shoulder import (DEGREE, INMAN_REST, INMAN_ROUNDING, INMAN_START,
                                        AbductionProfile, shoulder_geometry)
from tests import hyperdual as hd

GEOMETRY = shoulder_geometry(0.032, 0.030)
INERTIA = ArmInertia()
PROFILE = AbductionProfile()
SEATED = GEOMETRY.seated_head_in_joint


def settings(**changes):
    options = dict(geometry=GEOMETRY, inertia=INERTIA)
    options.update(changes)
    return PlantSettings(**options)


def on_the_profile(plant, time):
    """The plant at `time`, its scapula on PROFILE's rhythm there (exact at `time`)."""
    plant.time, plant.scapula = time, ScapulaMotion(time, (*PROFILE.scapula(time), 0.0, 0.0, 0.0, 0.0))
    return plant


def initial_state(angles=(0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0), offset=(0.0, 0.0, 0.0)):
    state = np.zeros(12)
    state[:3], state[6:9] = angles, rates
    state[3:6] = SEATED + np.asarray(offset)
    return state


# ----- an independent forward kinematics in hyper-dual arithmetic -----------------------
def hd_matmul(a, b):
    return [[sum((a[i][k] * b[k][j] for k in range(3)), hd.HyperDual(0.0)) for j in range(3)]
            for i in range(3)]


def hd_matvec(a, v):
    return [sum((a[i][k] * v[k] for k in range(3)), hd.HyperDual(0.0)) for i in range(3)]


def hd_rotation(axis, angle):
    c, s = hd.cos(angle), hd.sin(angle)
    one, zero = hd.HyperDual(1.0), hd.HyperDual(0.0)
    if axis == "x":
        return [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    if axis == "y":
        return [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    return [[c, -s, zero], [s, c, zero], [zero, zero, one]]


def hd_constant(matrix):
    return [[hd.HyperDual(x) for x in row] for row in np.asarray(matrix)]


def hd_scapula_rotation(time):
    """Inman rhythm of the abduction profile, re-derived (quintic + softplus)."""
    tau = time / PROFILE.duration
    elevation = PROFILE.final_elevation * tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    x = (elevation - INMAN_START) / INMAN_ROUNDING
    soft = x + hd.log1p(hd.exp(-x)) if x > 0.0 else hd.log1p(hd.exp(x))
    return INMAN_ROUNDING * (soft - INMAN_REST) / 3.0


def hd_pose(time, q, scapula_moves=True):
    """(HH position, COM position, R_TH) in T as hyper-dual functions of time and q."""
    beta = hd_scapula_rotation(time) if scapula_moves else hd.HyperDual(0.0)
    scapula = hd_matmul(hd_constant(GEOMETRY.scapula_rest_in_thorax), hd_rotation("y", -beta))
    pivot_t = GEOMETRY.gh_rest_in_thorax + GEOMETRY.scapula_rest_in_thorax @ GEOMETRY.pivot_in_scapula
    local = hd_matvec(hd_constant(GEOMETRY.joint_axes_in_scapula), q[3:6])
    arm = [GEOMETRY.joint_origin_in_scapula[i] - GEOMETRY.pivot_in_scapula[i] + local[i]
           for i in range(3)]
    head = [pivot_t[i] + v for i, v in enumerate(hd_matvec(scapula, arm))]
    humerus = hd_matmul(scapula, hd_matmul(hd_rotation("y", -q[0]), hd_matmul(
        hd_rotation("x", q[1]), hd_matmul(hd_constant(GEOMETRY.humerus_rest_in_scapula),
                                          hd_rotation("z", q[2])))))
    com = [head[i] + v for i, v in enumerate(hd_matvec(humerus, list(INERTIA.center_of_mass)))]
    return head, com, humerus


def along_path(time, q, q_rate, q_acceleration, scapula_moves=True, time_rate=1.0):
    tau = hd.HyperDual(0.0, 1.0, 1.0, 0.0)
    path = [q[i] + q_rate[i] * tau + 0.5 * q_acceleration[i] * tau * tau for i in range(6)]
    return hd_pose(time + time_rate * tau, path, scapula_moves)


def vee(matrix):
    return np.array([matrix[2][1] - matrix[1][2], matrix[0][2] - matrix[2][0],
                     matrix[1][0] - matrix[0][1]]) / 2.0


def newton_euler_generalized_force(time, q, q_rate, q_acceleration, scapula_moves=True):
    """Generalised force needed for q'' by Newton-Euler on hyper-dual kinematics."""
    head, com, humerus = along_path(time, q, q_rate, q_acceleration, scapula_moves)
    rotation = np.array(hd.parts(humerus, "a"))
    rotation_rate, rotation_curvature = np.array(hd.parts(humerus, "b")), np.array(hd.parts(humerus, "d"))
    omega_skew = rotation_rate @ rotation.T
    omega = vee(omega_skew)
    alpha = vee(rotation_curvature @ rotation.T - omega_skew @ omega_skew)
    com_acceleration = np.array(hd.parts(com, "d"))
    offset = np.array(hd.parts(com, "a")) - np.array(hd.parts(head, "a"))
    inertia = (rotation * np.asarray(INERTIA.inertia)) @ rotation.T
    force = INERTIA.mass * (com_acceleration - np.array([0.0, -INERTIA.gravity, 0.0]))
    moment = inertia @ alpha + np.cross(omega, inertia @ omega) + np.cross(offset, force)
    generalized = np.zeros(6)
    for i in range(6):
        unit = np.zeros(6)
        unit[i] = 1.0
        head_i, _, humerus_i = along_path(time, q, unit, np.zeros(6), scapula_moves, 0.0)
        velocity = np.array(hd.parts(head_i, "b"))
        angular = vee(np.array(hd.parts(humerus_i, "b")) @ rotation.T)
        generalized[i] = velocity @ force + angular @ moment
    return generalized, com_acceleration


def model_at(time, scapula_moves=True, inertia=INERTIA):
    """The kernels' model, its scapula on PROFILE's rhythm exact at `time` (or at rest)."""
    model = arm_equations.pack(GEOMETRY, inertia)
    beta = PROFILE.scapula(time) if scapula_moves else (0.0, 0.0, 0.0)
    arm_equations.set_scapula(model, time, (*beta, 0.0, 0.0, 0.0, 0.0))
    return model


def primary(time, state, scapula_moves=True):
    """(M, h) of eq. 6 from the kernel (`arm_equations.dynamics`)."""
    mass_matrix, _, bias, *_ = arm_equations.dynamics(
        model_at(time, scapula_moves), np.zeros(arm_equations.LOADS_SIZE), time, state)
    return mass_matrix, bias


def kinetic_energy(model, time, state):
    return arm_equations.outputs(model, time, state)[2]


# ----- tests ---------------------------------------------------------------------------
def test_hyperdual_derivatives_are_exact():
    x = hd.HyperDual(0.7, 1.0, 1.0, 0.0)
    y = hd.sin(x) * hd.exp(x) / (1.0 + x)
    f = lambda t: math.sin(t) * math.exp(t) / (1 + t)
    h = 1e-4
    assert y.a == pytest.approx(f(0.7), rel=1e-15)
    assert y.b == pytest.approx((f(0.7 + h) - f(0.7 - h)) / (2 * h), rel=1e-7)
    assert y.d == pytest.approx((f(0.7 + h) - 2 * f(0.7) + f(0.7 - h)) / h ** 2, rel=1e-5)


@pytest.mark.parametrize("seed", range(5))
def test_equations_agree_with_independent_newton_euler(seed):
    rng = np.random.default_rng(seed)
    time = rng.uniform(0.5, 6.5)
    q = np.concatenate([rng.uniform(-0.5, 1.8, 3), SEATED + rng.normal(size=3) * 1e-3])
    q_rate = np.concatenate([rng.normal(size=3), rng.normal(size=3) * 1e-2])
    q_acceleration = np.concatenate([rng.normal(size=3) * 3, rng.normal(size=3) * 0.1])
    mass_matrix, bias = primary(time, np.concatenate([q, q_rate]))
    reference, _ = newton_euler_generalized_force(time, q, q_rate, q_acceleration)
    # two formulations, the same numbers to rounding (measured 5e-16 of the largest)
    assert np.abs(mass_matrix @ q_acceleration + bias - reference).max() <= 1e-13 * np.abs(
        reference).max()


@pytest.mark.parametrize("seed", range(3))
def test_the_mass_matrix_is_the_hessian_of_the_kinetic_energy(seed):
    """Lagrange (eq. 1): T = q'^T M q' / 2 + b(t, q)^T q' + T0, so M_ij = d2T / dq'_i dq'_j,
    which a central second difference of the reported kinetic energy gives exactly for a
    quadratic (steps of 1 rad/s, 1 m/s: rounding only, measured 6e-16 of M)."""
    rng = np.random.default_rng(seed)
    time = rng.uniform(0.5, 6.5)
    state = np.concatenate([rng.uniform(-0.5, 1.8, 3), SEATED + rng.normal(size=3) * 1e-3,
                            rng.normal(size=6)])
    model = model_at(time)
    mass_matrix = primary(time, state)[0]
    hessian = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            corners = []
            for a, b in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                shifted = state.copy()
                shifted[6 + i] += a
                shifted[6 + j] += b
                corners.append(a * b * kinetic_energy(model, time, shifted))
            hessian[i, j] = sum(corners) / 4.0
    assert np.abs(hessian - mass_matrix).max() <= 1e-13 * np.abs(mass_matrix).max()


def test_mass_matrix_is_spd_and_the_angles_regular_over_the_abduction():
    rng = np.random.default_rng(7)
    motion = DesiredMotion(GEOMETRY, PROFILE, -0.2)          # the scenario's trajectory
    for time in np.linspace(0.0, PROFILE.duration, 73):
        angles = motion(time)[0]
        state = np.concatenate([angles, SEATED, rng.normal(size=6)])
        mass_matrix, _ = primary(time, state)
        assert np.abs(mass_matrix - mass_matrix.T).max() <= 1e-15 * np.abs(mass_matrix).max()
        eigenvalues = np.linalg.eigvalsh(mass_matrix)
        assert eigenvalues.min() > 1e-3 and eigenvalues.max() / eigenvalues.min() < 1e4
        assert gh_angle_jacobian_condition(GEOMETRY, angles) > 0.98    # ~ cos(theta_2)
    # ... the sequence degenerates only as the middle angle nears 90 deg, outside the motion
    # (not exactly: the shaft axis is 3 deg off Z_S in the rest pose).
    middle = np.linspace(0.0, math.pi, 1801)
    determinants = [gh_angle_jacobian_condition(GEOMETRY, [1.0, m, 0.0]) for m in middle]
    assert abs(middle[int(np.argmin(determinants))] - math.pi / 2) < 5 * DEGREE
    assert min(determinants) < 0.06


def test_release_from_rest_conserves_energy_over_ten_seconds():
    plant = ArmPlant(settings(translations_locked=True,
                              relative_tolerance=1e-12, absolute_tolerance=1e-14,
                              max_substep=1e-2), initial_state((0.6, 0.3, 0.4)))
    start = sum(plant.energy())
    for _ in range(100):
        plant.advance(0.1, StepLoads())
    kinetic, potential = plant.energy()
    assert kinetic > 0.1
    assert abs(kinetic + potential - start) < 1e-8 * abs(start)


def hanging_equilibrium(inertia):
    model = model_at(0.0, scapula_moves=False, inertia=inertia)

    def height(angles):
        state = np.concatenate([angles, [0.0], SEATED, np.zeros(6)])
        return arm_equations.outputs(model, 0.0, state)[3]
    return minimize(height, [0.0, 0.0], method="Nelder-Mead",
                    options=dict(xatol=1e-12, fatol=1e-14, maxiter=4000)).x


def crossing_times(times, signal):
    crossings = []
    for k in range(1, len(signal)):
        if signal[k - 1] < 0.0 <= signal[k]:
            fraction = -signal[k - 1] / (signal[k] - signal[k - 1])
            crossings.append(times[k - 1] + fraction * (times[k] - times[k - 1]))
    return np.array(crossings)


def test_small_oscillations_have_the_compound_pendulum_period():
    inertia = ArmInertia(inertia=(0.116, 0.116, 0.005755))
    equilibrium = hanging_equilibrium(inertia)
    plant = ArmPlant(settings(inertia=inertia, translations_locked=True,
                              relative_tolerance=1e-11, absolute_tolerance=1e-13),
                     initial_state((equilibrium[0] + 0.01, equilibrium[1], 0.0)))
    times, signal = [], []
    for k in range(2500):
        plant.advance(0.002, StepLoads())
        times.append(plant.time)
        signal.append(plant.state[0] - equilibrium[0])
    period = np.diff(crossing_times(np.array(times), np.array(signal))).mean()
    pivot_inertia = 0.116 + inertia.mass * inertia.center_of_mass_distance ** 2
    analytic = 2 * math.pi * math.sqrt(pivot_inertia / (
        inertia.mass * inertia.gravity * inertia.center_of_mass_distance))
    assert period == pytest.approx(analytic, rel=1e-3)


def spring_run(direction_in_joint, stiffness, inertia, duration=0.4, step=1e-3):
    """Head on a linear spring (interface-Jacobian loads), no gravity, scapula fixed."""
    plant = ArmPlant(settings(inertia=inertia, relative_tolerance=1e-10,
                              absolute_tolerance=1e-13),
                     initial_state(offset=1e-4 * np.asarray(direction_in_joint)))
    times, signal = [], []
    while plant.time < duration - 1e-12:
        position, velocity = plant.state[3:6].copy(), plant.state[9:12].copy()
        loads = StepLoads(linear_force=-stiffness * (position - SEATED),
                          stiffness=-stiffness * np.eye(3), head_position=position,
                          head_velocity=velocity)
        plant.advance(step, loads)
        times.append(plant.time)
        signal.append((plant.state[3:6] - SEATED) @ direction_in_joint)
    return 2 * math.pi / np.diff(crossing_times(np.array(times), np.array(signal))).mean()


def test_head_on_a_spring_oscillates_at_the_coupled_analytic_frequencies():
    inertia = ArmInertia(inertia=(0.116, 0.116, 0.005755), gravity=0.0)
    stiffness = 2.0e5
    model = model_at(0.0, scapula_moves=False)
    joint = arm_equations.base_motion(model, 0.0)[1]
    shaft = joint.T @ arm_equations.outputs(model, 0.0, initial_state())[1][:, 2]
    transverse = np.cross(shaft, [1.0, 0.0, 0.0])
    transverse /= np.linalg.norm(transverse)
    axial_frequency = spring_run(shaft, stiffness, inertia)
    assert axial_frequency == pytest.approx(math.sqrt(stiffness / inertia.mass), rel=5e-3)
    coupled = math.sqrt(stiffness / inertia.mass * (
        1 + inertia.mass * inertia.center_of_mass_distance ** 2 / 0.116))
    assert spring_run(transverse, stiffness, inertia) == pytest.approx(coupled, rel=5e-3)


def test_three_dof_reaction_balances_newtons_law():
    plant = on_the_profile(ArmPlant(settings(translations_locked=True), initial_state(
        (0.9, 0.05, -0.1), (0.4, -0.2, 0.3))), 3.1)
    loads = StepLoads(held_force=np.array([-40.0, 120.0, -300.0]),
                      held_moment=np.array([2.0, -15.0, 4.0]))
    reaction = plant.reaction(loads)
    acceleration = plant.derivative(loads)(plant.time, plant.state)[6:]
    assert np.all(acceleration[3:] == 0.0)
    _, com_acceleration = newton_euler_generalized_force(
        plant.time, plant.state[:6], plant.state[6:], acceleration)
    joint = arm_equations.base_motion(plant.model, plant.time)[1]
    gravity = np.array([0.0, -INERTIA.gravity, 0.0])
    weight = INERTIA.mass * INERTIA.gravity
    residual = (INERTIA.mass * com_acceleration
                - joint @ (loads.held_force + reaction) - INERTIA.mass * gravity)
    assert np.abs(residual).max() <= 1e-12 * (weight + np.linalg.norm(loads.held_force))
    assert np.linalg.norm(reaction) > 100.0


def pressed_plant(**options):
    """The arm, no gravity, scapula still, head 0.3 mm into the cartilage; `options`
    change the plant settings (default tolerances 1e-9 / 1e-12)."""
    options = {"relative_tolerance": 1e-9, "absolute_tolerance": 1e-12, **options}
    return ArmPlant(settings(inertia=ArmInertia(gravity=0.0), **options),
                    initial_state(offset=(0.0, 0.0, -0.3e-3)))


def press(plant, step, steps, coupled):
    """Head pushed into the real contact by 400 N along -z_J, the contact evaluated at
    every exchange (its K and D handed over if `coupled`); HHT history, None if it fails."""
    contact = ContactParameters()
    history = []
    for _ in range(steps):
        position, velocity = plant.state[3:6].copy(), plant.state[9:12].copy()
        omega = plant.observables()[0]
        loads = StepLoads.from_contact(evaluate_contact(contact, position, velocity, omega),
                                       position, velocity, (0.0, 0.0, -400.0), coupled=coupled)
        try:
            plant.advance(step, loads)
        except Exception:
            return None
        history.append(plant.state[5] - SEATED[2])
        if not np.isfinite(history[-1]) or abs(history[-1]) > 0.01:
            return None
    return np.array(history)


def pressed_head(step, coupled, duration=0.06):
    """HHT history of the pressed head at tight tolerances, exchanged every `step`."""
    return press(pressed_plant(), step, int(round(duration / step)), coupled)


def test_interface_jacobian_coupling_is_stable_where_the_held_wrench_is_not():
    reference = pressed_head(5e-5, coupled=True)
    coupled = pressed_head(1e-3, coupled=True)
    held = pressed_head(1e-3, coupled=False)
    sampled = reference[19::20]                         # reference at the 1 ms points
    scale = np.abs(sampled).max()
    assert np.abs(coupled - sampled).max() < 0.01 * scale
    assert held is None or np.abs(held - sampled).max() > 0.01 * scale


def test_the_w_methods_contact_jacobian_matches_finite_differences():
    """Plant.linearization: the contact columns of d f / d y (r and r') against central
    differences of the full right-hand side, on a loaded, moving, rotating arm. What it
    leaves out (dh/dr, dh/dr': centripetal, Coriolis and base-motion terms, ~ omega^2 and
    omega) is below 1e-3 of each column (measured 2e-5 for r, 2e-4 for r')."""
    contact = ContactParameters()
    plant = on_the_profile(ArmPlant(settings(integrator="rosenbrock23"), initial_state(
        (0.6, 0.05, -0.1), (0.4, -0.1, 0.2), (0.1e-3, 0.2e-3, -0.3e-3))), 2.3)
    plant.state[9:12] = (1e-3, -2e-3, 5e-3)
    position, velocity = plant.state[3:6].copy(), plant.state[9:12].copy()
    omega = plant.observables()[0]
    loads = StepLoads.from_contact(evaluate_contact(contact, position, velocity, omega),
                                   position, velocity, (10.0, 120.0, -300.0), (1.0, -8.0, 2.0))
    f, jacobian = plant.linearization(loads)(plant.time, plant.state)
    derivative = plant.derivative(loads)
    assert np.allclose(f, derivative(plant.time, plant.state), rtol=1e-12, atol=0.0)
    for columns, delta in ((range(3, 6), 1e-8), (range(9, 12), 1e-7)):
        for j in columns:
            step = np.zeros(12)
            step[j] = delta
            column = (derivative(plant.time, plant.state + step)
                      - derivative(plant.time, plant.state - step)) / (2 * delta)
            assert np.abs(column - jacobian[:, j]).max() < 1e-3 * np.abs(column).max(), j
    assert np.all(jacobian[:6, 6:] == np.eye(6)) and not np.any(jacobian[:, [0, 1, 2, 6, 7, 8]][6:])


def test_the_w_method_settles_the_pressed_head_in_a_third_of_the_rkf45_sub_steps():
    """The head pressed into the cartilage by 400 N, exchanged every 2.5 ms for 0.1 s at
    the paper scenario's tolerances: the W-method settles where the 50-us RKF45 reference
    does (measured 3.5e-8 relative) in at most 2.25 sub-steps per exchange (77), RKF45 in
    more than 3x as many (256)."""
    reference = pressed_head(5e-5, coupled=True, duration=0.1)
    counts = {}
    for integrator in ("rosenbrock23", "rkf45"):
        plant = pressed_plant(relative_tolerance=3e-3, absolute_tolerance=3e-5,
                              max_substep=2.5e-3, integrator=integrator)
        settled = press(plant, 2.5e-3, 40, coupled=True)[-1]
        counts[integrator] = plant.stats.accepted + plant.stats.rejected
        assert settled == pytest.approx(reference[-1], rel=1e-3), integrator
    assert counts["rosenbrock23"] <= 90
    assert counts["rkf45"] > 3 * counts["rosenbrock23"]
