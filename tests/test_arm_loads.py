"""The arm's loads as a list (issue 19): any number of external wrenches, each held or
linearised with its Jacobians (plant.StepLoads.combine, DESIGN §3's interface-Jacobian
model per load), and the FMU's load slots, which are interchangeable."""
import numpy as np
import pytest

from components.arm_dynamics.fmu import LOAD_SLOTS
from components.arm_dynamics.plant import StepLoads, Wrench
from orchestrator.instance import FmuInstance

RNG = np.random.default_rng(19)
AXES = "xyz"


def random_wrench(linearised=True):
    scale = 1.0 if linearised else 0.0
    return Wrench(RNG.normal(0.0, 100.0, 3), RNG.normal(0.0, 5.0, 3),
                  scale * RNG.normal(0.0, 1e5, (3, 3)), scale * RNG.normal(0.0, 1e3, (3, 3)),
                  RNG.normal(0.0, 2e-3, 3), RNG.normal(0.0, 1e-2, 3))


def wrench_at(wrench, position, velocity):
    """One load's force and moment at (r, v): held, or F0 + K (r - r0) + D (v - v0) through
    the glenoid centre, M = M0 + r0 x F0 - r x F."""
    if not wrench.linearised:
        return wrench.force, wrench.moment
    force = (wrench.force + wrench.stiffness @ (position - wrench.head_position)
             + wrench.damping @ (velocity - wrench.head_velocity))
    return force, (wrench.moment + np.cross(wrench.head_position, wrench.force)
                   - np.cross(position, force))


@pytest.mark.parametrize("linear, held", [(0, 1), (1, 0), (1, 2), (2, 0), (3, 2)])
def test_combined_loads_equal_the_sum_of_the_loads_at_any_head_state(linear, held):
    wrenches = [random_wrench(True) for _ in range(linear)] + \
        [random_wrench(False) for _ in range(held)]
    combined = StepLoads.combine(wrenches)
    for _ in range(5):
        position, velocity = RNG.normal(0.0, 2e-3, 3), RNG.normal(0.0, 1e-2, 3)
        force, moment = combined.linear_wrench(position, velocity)
        force, moment = force + combined.held_force, moment + combined.held_moment
        parts = [wrench_at(w, position, velocity) for w in wrenches]
        expected_force = sum(p[0] for p in parts)
        expected_moment = sum(p[1] for p in parts)
        assert np.allclose(force, expected_force, rtol=1e-12, atol=1e-12 * np.abs(
            expected_force).max())
        assert np.allclose(moment, expected_moment, rtol=1e-12, atol=1e-12 * np.abs(
            expected_moment).max())
    assert combined.coupled == (linear > 0)


def test_a_single_linearised_load_is_taken_as_it_is():
    """The paper's coupling (one contact) is bit-identical to before the list."""
    contact, muscles = random_wrench(True), random_wrench(False)
    combined = StepLoads.combine([muscles, contact, Wrench(np.zeros(3), np.zeros(3))])
    assert combined.linear_force is contact.force and combined.stiffness is contact.stiffness
    assert np.array_equal(combined.held_force, muscles.force)


def slot_row(wrench) -> np.ndarray:
    """One load slot's inputs as the FMU reads them: F, M, K, D (row-major), r0, v0."""
    return np.concatenate([wrench.force, wrench.moment, wrench.stiffness.ravel(),
                           wrench.damping.ravel(), wrench.head_position, wrench.head_velocity])


@pytest.mark.parametrize("kinds", ["H...", ".L..", "HL..", "L.H.", "LL..", "LHLH", "LLL.",
                                   "...."])
@pytest.mark.parametrize("from_inputs", [True, False])
def test_the_compiled_slots_combine_as_the_reference(kinds, from_inputs):
    """kernels.step_loads (the FMU's path) against StepLoads.combine + pack_loads: the same
    bits with at most one linearised load (the paper's), 1e-12 relative with more (the
    kernel's 3 x 3 products go through BLAS). H held, L linearised, . unconnected."""
    from components.arm_dynamics import kernels
    state = RNG.normal(0.0, 1e-2, 12)
    rows = np.zeros((LOAD_SLOTS, 30))
    wrenches = []
    for k, kind in enumerate(kinds):
        if kind == ".":
            continue
        wrench = random_wrench(kind == "L")
        rows[k] = slot_row(wrench)
        if not from_inputs:          # the reference's Wrench at the arm's own state
            wrench.head_position, wrench.head_velocity = state[3:6].copy(), state[9:12].copy()
        wrenches.append(wrench)
    compiled = kernels.step_loads(rows, state, np.full(LOAD_SLOTS, from_inputs))
    reference = kernels.pack_loads(StepLoads.combine(wrenches))
    if kinds.count("L") <= 1:
        assert np.array_equal(compiled, reference)
    else:
        scale = np.abs(reference).max()
        assert np.allclose(compiled, reference, rtol=1e-12, atol=1e-12 * scale)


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
