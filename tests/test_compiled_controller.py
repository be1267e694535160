"""The controller's compiled sample (components/muscle_controller/kernels.py `sample` and
`resultant`, blas_order.py) against the numpy reference (`ComputedTorqueController` with
compiled False: eq. 12, eqs. 9-10 through `common.rigid_body`, eq. 7 through `muscles`,
eq. 13 through DAQP) over the logged states of real runs, sample after sample (the rate
filter's state carried), and its exact sums against math.fsum.

Tolerance: 1e-12 of each quantity's largest magnitude over the run (seen: 0, the same
bits, on x86-64 with FMA and OpenBLAS).
"""
import json
import math
import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numba
import numpy as np
import pytest

from components.common.rigid_body import ArmInertia
from components.common.shoulder import DEGREE, AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from components.common import blas_order
from components.muscle_controller import controller as reference_controller
from components.muscle_controller.controller import (EXTERNAL_FORCE, EXTERNAL_MOMENT,
                                                     ComputedTorqueController,
                                                     ControllerSettings, pack_inputs)
from components.muscle_controller.fmu import VARIABLES
from components.muscle_controller.kernels import correctly_rounded_sum, residual_norm
from components.muscle_controller.static_optimization import OPTIMAL
from components.muscle_controller.static_optimization import residual_norm as fsum_residual

DATA = Path(__file__).parent / "data"
GEOMETRY = shoulder_geometry(0.032, 0.030)
MOTION = PaperMotion(GEOMETRY, AbductionProfile(150.0 * DEGREE, 7.2, 0, 0.5), -0.2, 0, True)
SETTINGS = ControllerSettings(GEOMETRY, ArmInertia(), min_activation=0.01,
                              rate_filter_time_constant=0.05)
GAIN = SETTINGS.gain_lambda


def logged_samples(name, every=1):
    """(time, q, q', contact force, contact moment, desired, scapula) of a logged run's
    controller inputs (the 18 of tests/data/*.npz), the desired motion from the paper
    run's MotionProfile."""
    data = np.load(DATA / f"{name}.npz")
    times, inputs = (data["time"], data["inputs"]) if "inputs" in data else (
        data["time"], data["controller_inputs"])
    for time, x in list(zip(times, inputs))[::every]:
        motion = MOTION(time)
        yield (float(time), np.r_[x[0:3], x[6:9]], np.r_[x[3:6], x[9:12]], x[12:15],
               x[15:18], (np.array(motion.gh_angles), np.array(motion.gh_angle_rates),
                          np.array(motion.gh_angle_accelerations)),
               np.array(motion.scapula[:3]))


def worst_relative(pairs, scale=None) -> float:
    """max |compiled - reference| / max |reference| (or `scale`) over the run."""
    compiled, reference = (np.array(values) for values in zip(*pairs))
    scale = np.max(np.abs(reference)) if scale is None else scale
    return float(np.max(np.abs(compiled - reference)) / scale)


@pytest.mark.parametrize("run, every", [("paper_run_states", 1), ("controller_samples", 2)])
def test_the_compiled_sample_equals_the_reference(run, every):
    """Every logged state of the paper run (0-7.7 s, every 12.5 ms) and of its first 3 s
    (every 10 ms, rest and the rhythm's corner): the low-passed rates, the rotation torque
    of eqs. 9-10, W_g, B, W (eq. 7, 13), the forces, B f, W f and |q_r - q_rd| to 1e-12
    of their scale, the residual |W_g f - tau| to 1e-12 of tau's, the same QP status."""
    reference = ComputedTorqueController(SETTINGS)
    compiled = ComputedTorqueController(ControllerSettings(**{**SETTINGS.__dict__,
                                                              "compiled": True}))
    kernel = compiled.compiled_sample
    pairs = {name: [] for name in ("rates", "torque", "torque_map", "force_map", "moment_map",
                                   "forces", "force", "moment", "tracking", "residual")}
    for time, q, rates, force, moment, desired, scapula in logged_samples(run, every):
        expected = reference.command(time, q, rates, force, moment, desired, scapula)
        actual = compiled.sample(time, pack_inputs(q, rates, force, moment, desired,
                                                   scapula))
        assert actual.status == expected.status == OPTIMAL
        measured = reference.filtered_rates
        v = (desired[2] - 2.0 * GAIN * (measured - desired[1])
             - GAIN ** 2 * (q[:3] - desired[0]))                                  # eq. 12
        torque, rotation_map, muscles, _ = reference.reference_feedforward(
            q, rates, force, moment, v, scapula)
        for name, reference_value, value in (
                ("rates", measured, compiled.filtered_rates), ("torque", torque, kernel.torque),
                ("torque_map", rotation_map @ muscles.moment_map, kernel.torque_map),
                ("force_map", muscles.force_map, kernel.force_map),
                ("moment_map", muscles.moment_map, kernel.moment_map),
                ("forces", expected.forces, actual.forces),
                ("force", expected.force, actual.force),
                ("moment", expected.moment, actual.moment),
                ("tracking", expected.tracking_error, actual.tracking_error),
                ("residual", expected.torque_residual, actual.torque_residual)):
            pairs[name].append((np.copy(value), np.copy(reference_value)))
    assert len(pairs["torque"]) > 300
    torque_scale = np.max(np.abs([reference for _, reference in pairs["torque"]]))
    for name, values in pairs.items():
        scale = torque_scale if name == "residual" else None    # |W f - tau|: rounding
        assert worst_relative(values, scale) <= 1e-12, name


def test_the_known_other_loads_enter_the_feedforward_as_the_contact_does():
    """An external wrench (the hand load's) in its own inputs: the same sample as the
    reference given contact + external (eqs. 9-10)."""
    reference = ComputedTorqueController(SETTINGS)
    compiled = ComputedTorqueController(ControllerSettings(**{**SETTINGS.__dict__,
                                                              "compiled": True}))
    external_force, external_moment = np.array([3.0, -35.0, 4.0]), np.array([0.5, 0.2, -1.0])
    for time, q, rates, force, moment, desired, scapula in logged_samples(
            "paper_run_states", 40):
        inputs = pack_inputs(q, rates, force, moment, desired, scapula)
        inputs[EXTERNAL_FORCE:EXTERNAL_FORCE + 3] = external_force
        inputs[EXTERNAL_MOMENT:EXTERNAL_MOMENT + 3] = external_moment
        expected = reference.command(time, q, rates, force + external_force,
                                     moment + external_moment, desired, scapula)
        actual = compiled.sample(time, inputs)
        assert actual.status == expected.status
        assert np.max(np.abs(actual.forces - expected.forces)) <= \
            1e-12 * np.max(np.abs(expected.forces))


def test_the_fmu_inputs_are_declared_in_the_packed_order():
    """fmu.SAMPLE_INPUTS packs the declared inputs as `controller.ANGLES` ... say."""
    names = [v.name for v in VARIABLES if v.causality == "input"]
    layout = {"ANGLES": "gh_angle_1", "ANGLE_RATES": "gh_angle_rate_1",
              "HEAD_POSITION": "head_position_x", "HEAD_VELOCITY": "head_velocity_x",
              "CONTACT_FORCE": "contact_force_x", "CONTACT_MOMENT": "contact_moment_x",
              "EXTERNAL_FORCE": "external_force_x", "EXTERNAL_MOMENT": "external_moment_x",
              "DESIRED_ANGLES": "desired_gh_angle_1",
              "DESIRED_RATES": "desired_gh_angle_rate_1",
              "DESIRED_ACCELERATIONS": "desired_gh_angle_acceleration_1",
              "SCAPULA_MOTION": "scapula_upward_rotation"}
    assert len(names) == reference_controller.INPUTS_SIZE
    for constant, first in layout.items():
        assert names[getattr(reference_controller, constant)] == first, constant


HARD_SUMS = [[1e-16, 1.0, 1e16], [1.0, 1e100, 1.0, -1e100], [0.1] * 10 + [-1.0],
             [1e308, -1e308, 1e-308], [2.0 ** 53, 1.0, -2.0 ** -53], [-0.0, 0.0],
             [1.0, -1.0, 2.0 ** -1074], [3.0, 2.0 ** -52, 2.0 ** -105], []]


@pytest.mark.parametrize("values", HARD_SUMS)
def test_the_compiled_sum_is_math_fsum_on_hard_cases(values):
    assert correctly_rounded_sum(np.array(values, dtype=float)) == math.fsum(values)


def test_the_compiled_sum_and_residual_are_math_fsums():
    """Random sums over 60 decades with cancellation, and |W f - tau| of random maps
    (static_optimization.residual_norm): equal bits, both rounded once."""
    rng = np.random.default_rng(17)
    for _ in range(3000):
        values = rng.normal(size=rng.integers(1, 14)) * 10.0 ** rng.integers(-30, 30, 13)[
            :1].item()
        values = np.concatenate([values, -values[:rng.integers(0, values.size)] * (
            1 + rng.normal(scale=1e-12))])
        rng.shuffle(values)
        assert correctly_rounded_sum(values) == math.fsum(values.tolist())
    for _ in range(500):
        moment_map = rng.normal(scale=0.03, size=(3, 11))
        forces = rng.uniform(0.0, 800.0, 11)
        torque = moment_map @ forces + rng.normal(scale=1e-12, size=3)
        assert residual_norm(moment_map, forces, torque) == fsum_residual(moment_map, forces,
                                                                          torque)


def test_the_compiled_fma_rounds_once():
    """LLVM's fma against exact rationals, on products whose plain rounding differs."""
    rng = np.random.default_rng(5)
    triples = [(1.0 + 2.0 ** -30, 1.0 - 2.0 ** -30, -1.0), (0.1, 10.0, -1.0)]
    triples += [tuple(rng.normal(size=3) * 10.0 ** rng.integers(-5, 5, 3)) for _ in range(300)]
    compute = numba.njit(lambda a, b, c: blas_order.fma(a, b, c))
    for a, b, c in triples:
        assert compute(a, b, c) == blas_order.fma(a, b, c) == float(
            Fraction(a) * Fraction(b) + Fraction(c))
    assert compute(*triples[0]) != triples[0][0] * triples[0][1] + triples[0][2]
    for a, b, c in ((0.0, -1.0, -0.0), (0.0, 1.0, -0.0), (2.0, 3.0, -6.0), (math.inf, 1.0, 1.0)):
        expected, plain = compute(a, b, c), blas_order.fma(a, b, c)
        assert expected == plain and math.copysign(1.0, expected) == math.copysign(1.0, plain)


def test_the_ordered_products_are_numpys_to_rounding():
    """blas_order's products against numpy's on the shapes and layouts the kernels use."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        x, wide, share = rng.normal(size=3), rng.normal(size=(3, 15)), rng.normal(size=(15, 11))
        for value, expected in ((blas_order.product(a, b.T), a @ b.T),
                                (blas_order.product(a.T, wide), a.T @ wide),
                                (blas_order.product(wide, share), wide @ share),
                                (blas_order.row_major_product(a, x), a @ x),
                                (blas_order.column_major_product(a.T, x), a.T @ x),
                                (blas_order.dot_product(x, x), x @ x)):
            assert np.max(np.abs(value - expected)) <= 1e-15 * np.max(np.abs(expected))


def arm_products(rng, draw):
    """(blas_order's, numpy's) products of the shapes and layouts of
    `arm_equations.dynamics` and `outputs`: 3 x 3 and 3 x 6 C-ordered, their transposes
    (F-ordered: J_p^T, J_w^T and 2..9-row ones for dgemv_n's 4-row blocks), vector @ matrix."""
    a, b, wide, x = draw(3, 3), draw(3, 3), draw(3, 6), draw(3)
    tall, rows = draw(3, 6).T, draw(3, int(rng.integers(2, 10))).T
    return ((blas_order.product(a, b), a @ b), (blas_order.product(a, b.T), a @ b.T),
            (blas_order.product(a, wide), a @ wide),
            (blas_order.product(tall, wide), tall @ wide),
            (blas_order.product(blas_order.product(tall, a), wide), tall @ a @ wide),
            (blas_order.row_major_product(a, x), a @ x),
            (blas_order.column_major_product(a.T, x), a.T @ x),
            (blas_order.column_major_product(tall, x), tall @ x),
            (blas_order.column_major_product(rows, x), rows @ x),
            (blas_order.column_major_product(b.T, x), x @ b),
            (blas_order.dot_product(x, b[0]), x @ b[0]))


def numpy_sums_in_blas_order():
    """Does numpy's BLAS round 3 x 3 products as blas_order's rules (dgemm, dgemv_t)?"""
    rng = np.random.default_rng(20)
    for _ in range(50):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        if not (np.array_equal(blas_order.product(a, b), a @ b)
                and np.array_equal(blas_order.row_major_product(a, b[0]), a @ b[0])):
            return False
    return True


def test_the_arms_products_are_numpys_to_rounding():
    """The arm's shapes (`arm_products`) to 1e-15 of the largest, on any BLAS."""
    rng = np.random.default_rng(12)
    for _ in range(300):
        for value, expected in arm_products(rng, lambda *shape: rng.normal(size=shape)):
            assert np.max(np.abs(value - expected)) <= 1e-15 * np.max(np.abs(expected))


@pytest.mark.skipif(not numpy_sums_in_blas_order(),
                    reason="numpy's BLAS sums 3 x 3 products otherwise on this machine")
def test_the_arms_products_are_numpys_bits():
    """Where numpy's BLAS is OpenBLAS's x86-64 FMA kernels: the arm's shapes bit for bit
    (signed zeros too) over 3,000 draws of mixed magnitudes (1e-3..1e3) with a quarter of
    the entries exactly 0 (as the Jacobians' blocks), and the plain-Python rules
    (HHT_NO_JIT=1) as the compiled ones on the 6-row dgemv_n."""
    rng = np.random.default_rng(13)

    def draw(*shape):
        values = rng.normal(size=shape) * 10.0 ** rng.integers(-3, 4, size=shape)
        values[rng.random(size=shape) < 0.25] = 0.0
        return values
    for _ in range(3000):
        for value, expected in arm_products(rng, draw):
            assert np.array_equal(np.asarray(value).view(np.int64),
                                  np.asarray(expected).view(np.int64))
    tall, x = draw(3, 6).T, draw(3)
    plain = blas_order.column_major_product.py_func(tall, x)
    assert np.array_equal(plain.view(np.int64), (tall @ x).view(np.int64))


PLAIN_SAMPLE = '''
import json, sys
import numpy as np
from tests.test_compiled_controller import SETTINGS, logged_samples
from components.muscle_controller.controller import ComputedTorqueController, pack_inputs
from components.muscle_controller import kernels
assert not hasattr(kernels.sample, "signatures")
controller = ComputedTorqueController(SETTINGS.__class__(**{**SETTINGS.__dict__, "compiled": True}))
time, q, rates, force, moment, desired, scapula = next(logged_samples("paper_run_states", 200))
command = controller.sample(time, pack_inputs(q, rates, force, moment, desired, scapula))
print(json.dumps(command.forces.tolist()))
'''


def test_the_plain_python_kernels_give_the_compiled_sample():
    """HHT_NO_JIT=1 (the kernels as Python, fma from exact rationals): the same forces."""
    environment = {**os.environ, "HHT_NO_JIT": "1"}
    result = subprocess.run([sys.executable, "-c", PLAIN_SAMPLE], capture_output=True,
                            text=True, check=True, env=environment,
                            cwd=Path(__file__).parent.parent)
    plain = np.array(json.loads(result.stdout.splitlines()[-1]))
    controller = ComputedTorqueController(ControllerSettings(**{**SETTINGS.__dict__,
                                                                "compiled": True}))
    time, q, rates, force, moment, desired, scapula = next(logged_samples(
        "paper_run_states", 200))
    compiled = controller.sample(time, pack_inputs(q, rates, force, moment, desired, scapula))
    assert np.max(np.abs(plain - compiled.forces)) <= 1e-12 * np.max(np.abs(compiled.forces))


@pytest.mark.parametrize("parameters", [{"stability_constraint": True}, {"muscle_set": 1}])
def test_the_fmus_other_paths_sample_as_the_controller_does(parameters):
    """The 3-DOF mode and an imported muscle set (no compiled sample): the FMU's held
    sample at the start from its packed inputs, with a known external load, equals
    `command` of the same controller given contact + external."""
    from components.muscle_controller.fmu import MuscleController
    from components.muscle_controller.muscles import MUSCLES
    time, q, rates, force, moment, desired, scapula = next(logged_samples(
        "paper_run_states", 150))
    external_force, external_moment = np.array([1.0, -20.0, 2.0]), np.array([0.3, -0.1, 0.2])
    slave = MuscleController(instance_name="controller")
    slave.enter_initialization_mode()
    for name, value in {"min_activation": 0.01, **parameters}.items():
        slave.write(name, value)
    names = [v.name for v in VARIABLES if v.causality == "input"]
    inputs = pack_inputs(q, rates, force, moment, desired, scapula)
    inputs[EXTERNAL_FORCE:EXTERNAL_FORCE + 3] = external_force
    inputs[EXTERNAL_MOMENT:EXTERNAL_MOMENT + 3] = external_moment
    for name, value in zip(names, inputs.tolist()):
        slave.write(name, value)
    slave.setup_experiment(time)
    slave.exit_initialization_mode()
    assert slave.failure is None
    controller = ComputedTorqueController(ControllerSettings(**{
        **SETTINGS.__dict__, "rate_filter_time_constant": 0.0, "compiled": True,
        "stability_constraint": parameters.get("stability_constraint", False),
        "muscle_set": parameters.get("muscle_set", 0)}))
    assert controller.compiled_sample is None
    expected = controller.command(time, q, rates, force + external_force,
                                  moment + external_moment, desired, scapula)
    held = np.array([slave.read(f"force_{m}") for m in MUSCLES])
    assert np.max(np.abs(held - expected.forces)) <= 1e-12 * np.max(np.abs(expected.forces))
    assert slave.read("tracking_error") == expected.tracking_error
