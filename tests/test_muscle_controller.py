"""Muscle paths, static optimisation (eq. 13) and the computed-torque controller."""
import math

import cvxpy as cp
import numpy as np
import pytest

from components.arm_dynamics.plant import ArmPlant, PlantSettings, ScapulaMotion, StepLoads
from components.common.motion import HANGING_GH_ANGLES
from components.common.rigid_body import ArmInertia, humerus_orientation
from components.common.shoulder import DEGREE, AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from components.muscle_controller.controller import ComputedTorqueController, ControllerSettings
from components.muscle_controller.muscles import (MUSCLES, BodyPoses, line_path, muscle_geometry,
                                                  muscle_lines, muscle_properties)
from components.muscle_controller.static_optimization import (FALLBACK, OPTIMAL,
                                                              StaticOptimization)
from components.muscle_controller.wrapping import Cylinder, wrap_cylinder, wrap_double

GEOMETRY = shoulder_geometry(0.032, 0.030)
SEATED = GEOMETRY.seated_head_in_joint
PCSA, MAX_FORCE, SHARE = muscle_properties()
ABDUCTION = PaperMotion(GEOMETRY, AbductionProfile(), 0.0, 0, True)   # 150 deg from t = 0


def motion_inputs(motion, time):
    """The controller's motion inputs at `time`: (q_rd, q'_rd, q''_rd), (beta, beta', beta'')."""
    sample = motion(time)
    return ((sample.gh_angles, sample.gh_angle_rates, sample.gh_angle_accelerations),
            sample.scapula[:3])


def test_eleven_muscles_from_fifteen_lines():
    assert len(muscle_lines()) == 15 and len(MUSCLES) == 11
    np.testing.assert_allclose(SHARE.sum(axis=0), 1.0)
    assert PCSA[MUSCLES.index("pectoralis_major")] == pytest.approx(36.20e-4, rel=1e-3)
    assert PCSA[MUSCLES.index("latissimus_dorsi")] == pytest.approx(14.32e-4, rel=1e-3)
    np.testing.assert_allclose(MAX_FORCE / PCSA, 33.0e4, rtol=7e-3)     # 33 N/cm^2 (rounded data)


def test_thorax_and_clavicle_points_reproduce_the_data_at_rest():
    poses = BodyPoses(GEOMETRY, 0.0, [0.0, 0.0, 0.0], SEATED)
    from components.common.shoulder import shoulder_data
    for item in shoulder_data()["muscles"]["lines"]:
        for point in item["points"]:
            if point["body"] in ("thorax", "clavicle"):
                position = poses.point(point["body"], np.array(point["p_local_m"]))
                np.testing.assert_allclose(position, point["p_scapGH_m"], atol=2e-5)


def test_cylinder_wrap_is_the_analytic_geodesic():
    cylinder = Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.02)
    start, end = np.array([0.05, 0.0, -0.01]), np.array([-0.05, 0.0, 0.03])
    wrap = wrap_cylinder(start, end, cylinder)
    tangent = math.sqrt(0.05 ** 2 - 0.02 ** 2)
    arc = 0.02 * (math.pi - 2 * math.acos(0.02 / 0.05))
    assert wrap.active
    assert wrap.length == pytest.approx(math.hypot(2 * tangent + arc, 0.04), rel=1e-12)
    assert wrap.entry[1] > 0 and wrap.exit[1] > 0            # counter-clockwise: over +y
    flipped = wrap_cylinder(start, end, Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), -0.02))
    assert flipped.entry[1] < 0
    clear = wrap_cylinder(np.array([0.05, 0.03, 0.0]), np.array([-0.05, 0.03, 0.0]), cylinder)
    assert not clear.active
    # a start just off the surface, the end beyond it: counter-clockwise would be a 296 deg
    # turn (the middle deltoid's insertion sits on its stub like this): kept straight
    start, end = np.array([0.0, 0.0201, 0.0]), np.array([0.002, 0.035, 0.01])
    near = wrap_cylinder(start, end, cylinder)
    assert not near.active and near.length == pytest.approx(np.linalg.norm(end - start))


def test_double_cylinder_wrap_is_the_analytic_geodesic():
    """Two parallel cylinders (radius R, axes 2d apart), the ends 2L apart and h apart along
    the axes: the alternation converges to the unrolled geodesic, over both tops (equal
    signs) or crossing between them (opposite signs)."""
    R, d, L, h = 0.02, 0.03, 0.08, 0.04
    start, end = np.array([-L, 0.0, 0.0]), np.array([L, 0.0, h])
    axis = np.array([0.0, 0.0, 1.0])

    def path(first_sign, second_sign):
        return wrap_double(start, end, Cylinder([-d, 0.0, 0.0], axis, first_sign * R),
                           Cylinder([d, 0.0, 0.0], axis, second_sign * R))
    tangent = math.sqrt((L - d) ** 2 - R ** 2)
    over = 2 * (tangent + R * (math.pi / 2 - math.acos(R / (L - d)))) + 2 * d
    crossing = 2 * (tangent + R * (math.pi - math.acos(R / (L - d)) - math.acos(R / d))
                    + math.sqrt(d ** 2 - R ** 2))
    points, length = path(-1, -1)
    assert length == pytest.approx(math.hypot(over, h), rel=1e-12)
    for point, centre in zip(points, (-d, -d, d, d)):       # tangent points on the surfaces
        assert math.hypot(point[0] - centre, point[1]) == pytest.approx(R, rel=1e-12)
    assert path(1, -1)[1] == pytest.approx(math.hypot(crossing, h), rel=1e-12)


def test_the_extrapolated_double_wrap_equals_the_plain_alternation(monkeypatch):
    """Aitken's extrapolation in wrap_double changes the path by < 1e-12 m along the
    abduction (latissimus dorsi's two cylinders), against alternation alone, with fewer
    single wraps."""
    from components.common.shoulder import INMAN, scapula_rotation
    from components.muscle_controller import wrapping
    single_wrap, calls = wrapping.wrap_cylinder, []

    def counted(*args):
        calls.append(1)
        return single_wrap(*args)
    monkeypatch.setattr(wrapping, "wrap_cylinder", counted)

    def geometries():
        rows = []
        for elevation in np.radians(np.arange(0.0, 150.01, 5.0)):
            beta = scapula_rotation(elevation, INMAN)[0]
            angles = np.array([elevation - beta, 0.05, -0.2 * elevation])
            muscles = muscle_geometry(GEOMETRY, beta, angles, SEATED)
            rows.append(np.concatenate([muscles.lengths, muscles.moments.ravel()]))
        return np.array(rows)
    extrapolated, extrapolated_calls = geometries(), len(calls)
    monkeypatch.setattr(wrapping, "EXTRAPOLATED_RATIO", 0.0)
    assert np.abs(geometries() - extrapolated).max() < 1e-12
    assert extrapolated_calls < 0.75 * (len(calls) - extrapolated_calls)


def test_muscle_paths_are_continuous_under_external_rotation():
    """With theta_3 = -0.2 HT the modulo-2-pi arc once made the DeltAcrom path jump from
    0.14 to 0.25 m at 92 deg; every line's length must change by < 1 mm per 0.1 deg."""
    from components.common.shoulder import INMAN, scapula_rotation
    from components.muscle_controller.muscles import muscle_lines
    geometry = shoulder_geometry(0.032, 0.030)
    assert "DeltAcrom" in [line.name for line in muscle_lines()]
    lengths = []
    for elevation in np.radians(np.arange(0.0, 150.01, 0.1)):
        beta = scapula_rotation(elevation, INMAN)[0]
        angles = np.array([elevation - beta, 0.0, -0.2 * elevation])
        lengths.append(muscle_geometry(geometry, beta, angles,
                                       geometry.seated_head_in_joint).lengths)
    assert np.abs(np.diff(lengths, axis=0)).max() < 1e-3


@pytest.mark.parametrize("elevation_deg", [0.0, 45.0, 90.0, 110.0])
def test_moment_arms_two_ways_agree(elevation_deg):
    angles = np.array([elevation_deg * DEGREE, 0.05, -0.1])
    beta = 0.3
    geometry = muscle_geometry(GEOMETRY, beta, angles, SEATED)
    _, u1, u2, u3 = humerus_orientation(GEOMETRY, angles)
    e_matrix = np.column_stack([u1, u2, u3])
    step = 1e-6
    for i, line in enumerate(muscle_lines()):
        derivative = []
        for k in range(3):
            plus, minus = angles.copy(), angles.copy()
            plus[k] += step
            minus[k] -= step
            derivative.append((line_path(line, BodyPoses(GEOMETRY, beta, plus, SEATED)).length
                               - line_path(line, BodyPoses(GEOMETRY, beta, minus, SEATED)).length)
                              / (2 * step))
        moment_arm = e_matrix.T @ (GEOMETRY.joint_axes_in_scapula @ geometry.moments[:, i])
        assert np.abs(np.array(derivative) + moment_arm).max() < 1e-6, line.name


def abduction_moment_arm(muscle, elevation_deg):
    angles = np.array([elevation_deg * DEGREE, 0.0, 0.0])
    geometry = muscle_geometry(GEOMETRY, 0.0, angles, SEATED)
    _, u1, _, _ = humerus_orientation(GEOMETRY, angles)
    moment = GEOMETRY.joint_axes_in_scapula @ geometry.moment_map[:, MUSCLES.index(muscle)]
    return float(u1 @ moment)


def test_abduction_moment_arms_lie_in_published_ranges():
    # Scapular-plane abduction moment arms, in vitro: middle deltoid ~15-35 mm rising with
    # elevation, supraspinatus ~15-30 mm (Liu et al. 1997, Clin Biomech 12:32; Ackland et al.
    # 2008, J Anat 213:383; values recalled from the papers' figures, ranges widened).
    for elevation in (15.0, 45.0, 75.0):
        assert 0.012 < abduction_moment_arm("deltoid_middle", elevation) < 0.040
        assert 0.012 < abduction_moment_arm("supraspinatus", elevation) < 0.035
    assert abduction_moment_arm("deltoid_middle", 75.0) > abduction_moment_arm(
        "deltoid_middle", 15.0)
    # adductors: latissimus dorsi and pectoralis major (low elevation), teres major
    for muscle in ("latissimus_dorsi", "pectoralis_major", "teres_major"):
        assert abduction_moment_arm(muscle, 15.0) < 0.0


def test_desired_axial_rotation_follows_the_elevation_and_its_derivatives():
    """theta_3d = ratio x HT(t) of the MotionProfile's paper source: value, rate and
    acceleration against central differences."""
    profile = AbductionProfile(start_time=0.5)
    desired = PaperMotion(GEOMETRY, profile, -0.2, 0, True).desired
    time, h = 3.0, 1e-5
    angles, rates, accelerations = desired(time)
    assert angles[2] == pytest.approx(-0.2 * profile.elevation(time)[0], rel=1e-14)
    before, after = desired(time - h), desired(time + h)
    assert rates == pytest.approx((after[0] - before[0]) / (2 * h), rel=1e-7, abs=1e-12)
    assert accelerations == pytest.approx((after[1] - before[1]) / (2 * h), rel=1e-6,
                                          abs=1e-10)
    # at rest before 0.5 s: the arm hangs vertically
    assert desired(0.2)[0] == pytest.approx(np.array(HANGING_GH_ANGLES), abs=1e-15)


def test_muscle_tone_is_a_lower_bound_of_every_force():
    optimization = StaticOptimization(PCSA, MAX_FORCE, min_activation=0.01)
    for moment_map, torque in random_cases(50):
        solution = optimization.solve(moment_map, torque)
        assert solution.status == OPTIMAL
        assert np.all(solution.forces >= 0.01 * MAX_FORCE * (1 - 1e-9))
        assert np.linalg.norm(moment_map @ solution.forces - torque) < 1e-8


def random_cases(count, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        moment_map = rng.normal(scale=0.03, size=(3, 11))
        feasible = rng.uniform(0.0, 0.6, 11) * MAX_FORCE
        yield moment_map, moment_map @ feasible


def test_static_optimisation_equals_an_independent_solver_and_satisfies_kkt():
    optimization = StaticOptimization(PCSA, MAX_FORCE)
    problem, forces, moment_map_parameter, torque_parameter = optimization.cvxpy_problem()
    assert problem.is_dpp()
    weights = 1.0 / PCSA ** 2
    for moment_map, torque in random_cases(200):
        solution = optimization.solve(moment_map, torque)
        assert solution.status == OPTIMAL
        moment_map_parameter.value, torque_parameter.value = moment_map, torque
        problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11,
                      tol_feas=1e-11)
        reference = forces.value
        scale = np.abs(reference).max()
        assert np.abs(solution.forces - reference).max() < 1e-6 * scale
        # KKT: stationarity 2 E f = W^T mu + lambda_lower - lambda_upper with the signs
        # of the multipliers of the active bounds, complementarity, feasibility.
        f = solution.forces
        assert np.abs(moment_map @ f - torque).max() < 1e-8 * np.abs(torque).max()
        assert np.all(f >= -1e-9 * MAX_FORCE) and np.all(f <= MAX_FORCE * (1 + 1e-9))
        gradient = 2 * weights * f
        free = (f > 1e-7 * MAX_FORCE) & (f < MAX_FORCE * (1 - 1e-7))
        multipliers, *_ = np.linalg.lstsq(moment_map[:, free].T, gradient[free], rcond=None)
        bound_multipliers = gradient - moment_map.T @ multipliers
        assert np.abs(bound_multipliers[free]).max() < 1e-6 * np.abs(gradient).max()
        lower = f <= 1e-7 * MAX_FORCE
        upper = f >= MAX_FORCE * (1 - 1e-7)
        assert np.all(bound_multipliers[lower] >= -1e-6 * np.abs(gradient).max())
        assert np.all(bound_multipliers[upper] <= 1e-6 * np.abs(gradient).max())


def test_an_infeasible_request_falls_back_without_crashing():
    optimization = StaticOptimization(PCSA, MAX_FORCE)
    moment_map, torque = next(random_cases(1))
    solution = optimization.solve(moment_map, 1e4 * torque)
    assert solution.status == FALLBACK
    assert np.all(solution.forces >= -1e-9) and np.all(solution.forces <= MAX_FORCE * (1 + 1e-9))
    assert solution.torque_residual > 0.0


def test_a_larger_pcsa_takes_a_larger_share_with_the_same_torque():
    """pcsa_scale: doubling the middle deltoid's PCSA (its weight in eq. 13 and f_max)
    raises its force and lowers the others' stress sum, for the same joint torque."""
    inertia = ArmInertia()
    q = np.concatenate([[0.6, 0.05, -0.1], SEATED])
    middle, commands = MUSCLES.index("deltoid_middle"), []
    for scale in (1.0, 2.0):
        scales = tuple(scale if m == "deltoid_middle" else 1.0 for m in MUSCLES)
        controller = ComputedTorqueController(ControllerSettings(
            GEOMETRY, inertia, pcsa_scale=scales))
        assert controller.optimization.pcsa[middle] == pytest.approx(scale * PCSA[middle])
        assert controller.optimization.max_force[middle] == pytest.approx(
            scale * MAX_FORCE[middle])
        commands.append(controller.command(3.0, q, np.zeros(6), np.zeros(3), np.zeros(3),
                                           *motion_inputs(ABDUCTION, 3.0)))
    plain, doubled = commands
    assert plain.status == doubled.status == OPTIMAL
    assert doubled.forces[middle] > 1.1 * plain.forces[middle]      # measured: 1.19x
    others = np.arange(len(MUSCLES)) != middle
    assert (np.sum((doubled.forces[others] / PCSA[others]) ** 2)
            < np.sum((plain.forces[others] / PCSA[others]) ** 2))
    assert np.allclose(doubled.moment, plain.moment, atol=1e-6)    # same torque delivered


def closed_loop(stability_constraint, duration=7.2, step=0.005):
    """The 3-DOF arm under the controller, both following ABDUCTION as the MotionProfile
    FMU hands it to them (the controller samples it, the arm expands the scapula's)."""
    inertia = ArmInertia()
    plant = ArmPlant(PlantSettings(GEOMETRY, inertia, translations_locked=True,
                                   max_substep=step),
                     np.concatenate([HANGING_GH_ANGLES, SEATED, np.zeros(6)]))
    controller = ComputedTorqueController(ControllerSettings(
        GEOMETRY, inertia, stability_constraint=stability_constraint))
    errors, statuses, forces, cone_margins = [], [], [], []
    for k in range(int(round(duration / step))):
        command = controller.command(plant.time, plant.state[:6], plant.state[6:], np.zeros(3),
                                     np.zeros(3), *motion_inputs(ABDUCTION, plant.time))
        plant.scapula = ScapulaMotion(plant.time, ABDUCTION.scapula(plant.time))
        loads = StepLoads(held_force=command.force, held_moment=command.moment)
        reaction = plant.reaction(loads)
        on_glenoid = -reaction
        cone_margins.append(-on_glenoid[2] - math.hypot(on_glenoid[0] / (0.0119 / 0.03),
                                                        on_glenoid[1] / (0.0156 / 0.03)))
        plant.advance(step, loads)
        errors.append(command.tracking_error)
        statuses.append(command.status)
        forces.append(command.forces)
    return np.array(errors), np.array(statuses), np.array(forces), np.array(cone_margins)


def test_closed_loop_tracks_the_abduction_within_half_a_degree():
    errors, statuses, forces, _ = closed_loop(False)
    assert math.degrees(math.sqrt(np.mean(errors ** 2))) < 0.5
    assert np.all(statuses == OPTIMAL)
    # bounds hold to DAQP's primal tolerance (~1e-6 in activation f / f_max)
    assert np.all(forces >= -1e-6 * MAX_FORCE) and np.all(forces <= MAX_FORCE * (1 + 1e-6))


def test_three_dof_mode_keeps_the_reaction_inside_the_stability_cone():
    errors, statuses, _, margins = closed_loop(True, duration=7.2)
    feasible = statuses == OPTIMAL
    assert feasible.mean() > 0.9
    # inside the octagon inscribed in the elliptical cone (margin of the ellipse >= 0)
    assert np.all(margins[feasible] >= -1e-6)
    assert math.degrees(math.sqrt(np.mean(errors ** 2))) < 0.5


def test_controller_fmu_validates_replays_and_declares_no_feedthrough(built_fmus):
    import xml.etree.ElementTree as ET
    import zipfile

    from fmpy.validation import validate_fmu

    from orchestrator.instance import FmuInstance
    fmu = built_fmus / "MuscleController.fmu"
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    names = {v.get("name") for v in root.find("ModelVariables")}
    assert {f"force_{m}" for m in MUSCLES} <= names
    assert {"qp_status", "qp_solve_time", "tracking_error", "muscle_moment_z"} <= names
    assert all(u.get("dependencies") == "" for u in root.find("ModelStructure/Outputs"))

    def drive(instance, start, count):
        rows = []
        for k in range(start, start + count):
            instance.set({"gh_angle_1": 0.001 * k, "head_position_z": -0.0021,
                          "contact_force_z": 100.0})
            instance.fmu.doStep(0.005 * k, 0.005)
            rows.append(instance.get_many([f"force_{m}" for m in MUSCLES] + ["muscle_force_z"]))
        return np.array(rows)

    controller = FmuInstance(fmu, "controller")
    controller.initialize()
    drive(controller, 0, 5)
    state = controller.fmu.getFMUstate()
    first = drive(controller, 5, 5)
    controller.fmu.setFMUstate(state)
    assert np.array_equal(drive(controller, 5, 5), first)
    controller.close()
    bad = FmuInstance(fmu, "bad")
    bad.initialize({"gain_lambda": -1.0})
    with pytest.raises(Exception, match="discard"):
        bad.fmu.doStep(0.0, 0.005)
    assert any("gain_lambda" in e for e in bad.errors())
    bad.close()


def test_the_torque_residual_is_correctly_rounded_and_independent_of_memory_layout():
    """|W f - tau| (reported as torque_residual) against exact rational arithmetic (error
    only from rounding each product w f: <= 1e-16 of sum |w f|), and bit for bit the same
    from arrays at other memory offsets and strides (issue 17 item 8: a restored state must
    replay every output bit for bit)."""
    from fractions import Fraction
    from components.muscle_controller.static_optimization import residual_norm
    rng = np.random.default_rng(7)
    for _ in range(20):
        moment_map = rng.normal(scale=0.03, size=(3, 11))
        forces = rng.uniform(0.0, 800.0, size=11)
        torque = moment_map @ forces + rng.normal(scale=1e-6, size=3)
        exact = sum((sum(Fraction(w) * Fraction(f) for w, f in zip(row, forces)) - Fraction(t)) ** 2
                    for row, t in zip(moment_map, torque))
        value = residual_norm(moment_map, forces, torque)
        scale = float(np.max(np.abs(moment_map) @ forces))
        assert abs(value - math.sqrt(float(exact))) <= 2e-16 * scale
        buffer = np.zeros(3 * 11 * 2 + 1)
        shifted = buffer[1:].reshape(3, 22)[:, ::2]          # another offset, strided
        shifted[:] = moment_map
        assert residual_norm(shifted, forces.copy(), torque.copy()) == value
