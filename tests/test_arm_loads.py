"""The arm's loads as a list (issue 19): any number of external wrenches in the FMU's load
slots, each held or linearised with its Jacobians (DESIGN §3's interface-Jacobian model
per load), combined into one step's loads (`kernels.step_loads`) whose wrench
(`arm_equations.linear_wrench` + the held one) is the sum of the loads' at any head state;
the slots are interchangeable."""
import numpy as np
import pytest

from components.arm_dynamics import kernels
from components.arm_dynamics.fmu import LOAD_SLOTS
from components.common import arm_equations
from orchestrator.instance import FmuInstance

RNG = np.random.default_rng(19)
AXES = "xyz"
FORCE, MOMENT, POINT, RATE = (slice(start, start + 3) for start in (
    kernels.SLOT_FORCE, kernels.SLOT_MOMENT, kernels.SLOT_POINT, kernels.SLOT_RATE))
STIFFNESS, DAMPING = (slice(start, start + 9) for start in (kernels.SLOT_STIFFNESS,
                                                             kernels.SLOT_DAMPING))


def random_slot(linearised=True):
    """One slot's inputs: F0, M0, K, D (row-major), r0, v0 (no Jacobians if held)."""
    scale = 1.0 if linearised else 0.0
    return np.concatenate([RNG.normal(0.0, 100.0, 3), RNG.normal(0.0, 5.0, 3),
                           scale * RNG.normal(0.0, 1e5, 9), scale * RNG.normal(0.0, 1e3, 9),
                           RNG.normal(0.0, 2e-3, 3), RNG.normal(0.0, 1e-2, 3)])


def slot_wrench(row, point, rate, position, velocity):
    """One load's force and moment at (r, v), independently of the kernels: held, or
    F0 + K (r - r0) + D (v - v0) through the glenoid centre, M = M0 + r0 x F0 - r x F."""
    force, moment = row[FORCE], row[MOMENT]
    if not (row[STIFFNESS].any() or row[DAMPING].any()):
        return force, moment
    total = (force + row[STIFFNESS].reshape(3, 3) @ (position - point)
             + row[DAMPING].reshape(3, 3) @ (velocity - rate))
    return total, moment + np.cross(point, force) - np.cross(position, total)


@pytest.mark.parametrize("kinds", ["H...", ".L..", "HL..", "L.H.", "LL..", "LHLH", "LLL.",
                                   "...."])
@pytest.mark.parametrize("from_inputs", [True, False])
def test_combined_slots_give_the_sum_of_the_loads_at_any_head_state(kinds, from_inputs):
    """H held, L linearised, . unconnected; the Jacobians belong to the slot's r0, v0
    (`from_inputs`) or the arm's state at the step's start. To 1e-12 of the largest of the
    loads' own wrenches (the sum cancels)."""
    state = RNG.normal(0.0, 1e-2, 12)
    rows = np.zeros((LOAD_SLOTS, kernels.SLOT_SIZE))
    for k, kind in enumerate(kinds):
        if kind != ".":
            rows[k] = random_slot(kind == "L")
    loads = kernels.step_loads(rows, state, np.full(LOAD_SLOTS, from_inputs))
    assert loads[arm_equations.COUPLED] == float("L" in kinds)
    for _ in range(5):
        position, velocity = RNG.normal(0.0, 2e-3, 3), RNG.normal(0.0, 1e-2, 3)
        force, moment = arm_equations.linear_wrench(loads, position, velocity)
        force = force + loads[arm_equations.HELD_FORCE:arm_equations.HELD_FORCE + 3]
        moment = moment + loads[arm_equations.HELD_MOMENT:arm_equations.HELD_MOMENT + 3]
        parts = [slot_wrench(row, *((row[POINT], row[RATE]) if from_inputs else
                                    (state[3:6], state[9:12])), position, velocity)
                 for row in rows]
        for actual, expected, each in ((force, sum(p[0] for p in parts), [p[0] for p in parts]),
                                       (moment, sum(p[1] for p in parts), [p[1] for p in parts])):
            scale = max(np.abs(each).max(), 1e-300)
            assert np.abs(actual - expected).max() <= 1e-12 * scale


def test_a_single_linearised_load_keeps_its_point_and_jacobians():
    """The paper's coupling (one contact, the muscles held): the loads array holds the
    contact's F0, K, D, r0, v0 as they are and its M0 to rounding, the muscles' wrench
    held."""
    contact, muscles = random_slot(True), random_slot(False)
    rows = np.zeros((LOAD_SLOTS, kernels.SLOT_SIZE))
    rows[0], rows[1] = muscles, contact
    loads = kernels.step_loads(rows, np.zeros(12), np.full(LOAD_SLOTS, True))
    for start, value in ((arm_equations.LINEAR_FORCE, contact[FORCE]),
                         (arm_equations.STIFFNESS, contact[STIFFNESS]),
                         (arm_equations.DAMPING, contact[DAMPING]),
                         (arm_equations.POINT, contact[POINT]),
                         (arm_equations.RATE, contact[RATE]),
                         (arm_equations.HELD_FORCE, muscles[FORCE]),
                         (arm_equations.HELD_MOMENT, muscles[MOMENT])):
        assert np.array_equal(loads[start:start + value.size], value)
    moment = loads[arm_equations.LINEAR_MOMENT:arm_equations.LINEAR_MOMENT + 3]
    lever = np.linalg.norm(contact[POINT]) * np.linalg.norm(contact[FORCE])
    assert np.abs(moment - contact[MOMENT]).max() <= 1e-15 * lever


def slot_inputs(slot, force, moment, stiffness, damping):
    values = {f"load_{slot}_force_{a}": float(f) for a, f in zip(AXES, force)}
    values.update({f"load_{slot}_moment_{a}": float(m) for a, m in zip(AXES, moment)})
    for name, matrix in (("stiffness", stiffness), ("damping", damping)):
        values.update({f"load_{slot}_{name}_{i}{j}": float(matrix[r, c])
                       for r, i in enumerate(AXES) for c, j in enumerate(AXES)})
    return values


def run_arm(fmu, placements, steps=200):
    """0.2 s of the arm under a pressing spring-damper (linearised about the arm's own state
    each step) and a held muscle-like wrench, placed in the slots `placements` gives:
    {slot: fraction of the spring}, with the held wrench in slot `placements['held']`."""
    arm = FmuInstance(fmu, "arm")
    arm.initialize({"integrator": 1})
    stiffness, damping = -2e5 * np.eye(3), -2e3 * np.eye(3)
    seated = np.array([0.0, 0.0, -0.002])
    rows = []
    for k in range(steps):
        position = np.array([arm.get(f"head_position_{a}") for a in AXES])
        velocity = np.array([arm.get(f"head_velocity_{a}") for a in AXES])
        spring = stiffness @ (position - seated) + damping @ velocity
        inputs = {}
        for slot, fraction in placements.items():
            if slot == "held":
                continue
            force = fraction * spring          # through the glenoid centre: M = -r x F
            inputs.update(slot_inputs(slot, force, -np.cross(position, force),
                                      fraction * stiffness, fraction * damping))
        inputs.update(slot_inputs(placements["held"], [5.0, 30.0, -60.0], [0.5, -1.0, 0.2],
                                  np.zeros((3, 3)), np.zeros((3, 3))))
        arm.set(inputs)
        arm.fmu.doStep(0.001 * k, 0.001)
        rows.append([arm.get(f"head_position_{a}") for a in AXES]
                    + [arm.get(f"gh_angle_{i}") for i in (1, 2, 3)])
    arm.close()
    return np.array(rows)


def test_a_load_split_over_two_slots_or_moved_to_another_moves_the_arm_alike(built_fmus):
    fmu = built_fmus / "ArmDynamics.fmu"
    one = run_arm(fmu, {2: 1.0, "held": 1})
    split = run_arm(fmu, {2: 0.5, 3: 0.5, "held": 1})
    moved = run_arm(fmu, {LOAD_SLOTS: 1.0, "held": 3})
    scale = np.abs(one).max(axis=0)
    assert np.abs(one[:, :3] - one[0, :3]).max() > 1e-5       # the head moves on the spring
    assert np.all(np.abs(split - one).max(axis=0) <= 1e-12 * scale)
    assert np.all(np.abs(moved - one).max(axis=0) <= 1e-12 * scale)
