"""The built ArmDynamics FMU: validation, contract, state replay, bad parameters."""
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from components.common.shoulder import AbductionProfile, shoulder_geometry
from components.motion_profile.paper import PaperMotion
from orchestrator.instance import FmuInstance

OUTPUTS = ([f"gh_angle_{k}" for k in (1, 2, 3)] + [f"gh_angle_rate_{k}" for k in (1, 2, 3)]
           + [f"{p}_{a}" for p in ("head_position", "head_velocity", "humerus_angular_velocity",
                                   "joint_reaction_force") for a in "xyz"]
           + ["hht_superior", "hht_anterior", "hht_lateral", "thoracohumeral_elevation"])
SCAPULA = [f"scapula_upward_rotation{s}" for s in ("", "_rate", "_acceleration", "_jerk",
                                                   "_snap", "_crackle", "_pop")]
INPUTS = [f"load_{k}_{q}_{a}" for k in (1, 2, 3, 4) for q in ("force", "moment")
          for a in "xyz"] + [f"load_{k}_{q}_{i}{j}" for k in (1, 2, 3, 4)
                             for q in ("stiffness", "damping") for i in "xyz" for j in "xyz"] \
    + SCAPULA
# the paper's abduction from t = 0 (MotionProfile's physics), the source of the scapula inputs
MOTION = PaperMotion(shoulder_geometry(0.032, 0.030), AbductionProfile(), -0.2, 0, True)


@pytest.fixture(scope="module")
def fmu(built_fmus):
    return built_fmus / "ArmDynamics.fmu"


def session(fmu, parameters=None, name="arm"):
    instance = FmuInstance(fmu, name)
    instance.initialize(parameters)
    return instance


def test_validates_and_declares_the_contract(fmu):
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    variables = {v.get("name"): v for v in root.find("ModelVariables")}
    assert all(variables[n].get("causality") == "output" for n in OUTPUTS)
    assert all(variables[n].get("causality") == "input" for n in INPUTS)
    names = list(variables)
    dependencies = {names[int(u.get("index")) - 1]: u.get("dependencies")
                    for u in root.find("ModelStructure/Outputs")}
    assert dependencies["head_position_z"] == ""            # state only: no algebraic loop
    held = {str(names.index(f"load_{k}_{q}_{a}") + 1) for k in (1, 2, 3, 4)
            for q in ("force", "moment") for a in "xyz"}
    assert set(dependencies["joint_reaction_force_y"].split()) == held


def drive(instance, steps, start=0, scapula_moves=True):
    rows = []
    for k in range(start, start + steps):
        t = 0.005 * k
        instance.set({"load_1_force_z": -200.0 * (1 + np.sin(t)), "load_1_moment_x": 3.0 * t})
        if scapula_moves:
            instance.set(dict(zip(SCAPULA, MOTION.scapula(t))))
        instance.fmu.doStep(t, 0.005)
        rows.append(instance.get_many(OUTPUTS))
    return np.array(rows)


def test_state_round_trip_replays_bit_identically(fmu):
    """Over 0.25 s of the abduction into the Inman rhythm's corner (HT 0 -> 4 deg at
    1.4 s): the scapula's Taylor polynomial is part of the state."""
    arm = session(fmu, {"translations_locked": True})
    drive(arm, 260)
    saved = arm.fmu.getFMUstate()
    blob = arm.fmu.serializeFMUstate(saved)
    first = drive(arm, 30, 260)
    arm.fmu.setFMUstate(saved)
    assert np.array_equal(drive(arm, 30, 260), first)
    arm.fmu.setFMUstate(saved)                  # the in-memory state restores again
    assert np.array_equal(drive(arm, 30, 260), first)
    other = session(fmu, {"translations_locked": True}, name="other")
    other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(blob))
    assert np.array_equal(drive(other, 30, 260), first)
    still = session(fmu, {"translations_locked": True}, name="still")
    drive(still, 260, scapula_moves=False)      # the scapula inputs left at 0: it rests
    column = OUTPUTS.index("gh_angle_1")
    assert not np.array_equal(drive(still, 30, 260, scapula_moves=False)[:, column],
                              first[:, column])
    for instance in (arm, other, still):
        instance.close()


def test_abduction_start_raises_the_arm_against_gravity_in_3dof_mode(fmu):
    arm = session(fmu, {"translations_locked": True})
    drive(arm, 10)
    reaction = np.array([arm.get(f"joint_reaction_force_{a}") for a in "xyz"])
    assert np.linalg.norm(reaction) > 100.0
    assert arm.get("hht_superior") == 0.0
    arm.close()


@pytest.mark.parametrize("name, value", [
    ("arm_mass", 0.0), ("glenoid_radius", 0.029), ("integrator", 7),
    ("relative_tolerance", -1.0), ("center_of_mass_distance", float("nan")),
])
def test_bad_parameters_give_an_error_status_naming_them(fmu, name, value):
    arm = session(fmu, {name: value})
    with pytest.raises(Exception, match="discard"):
        arm.fmu.doStep(0.0, 0.005)
    assert arm.errors() and all(name in e for e in arm.errors())
    arm.close()


def test_a_non_finite_input_fails_the_step_naming_it(fmu):
    """The arm's step reads only its inputs and state (outputs are not refreshed first), so
    the inputs are checked on their own before the integration."""
    arm = session(fmu)
    arm.set({"load_2_stiffness_zz": float("inf")})
    with pytest.raises(Exception, match="discard"):
        arm.fmu.doStep(0.0, 0.005)
    assert arm.errors() and "load_2_stiffness_zz" in arm.errors()[0]
    assert "not finite" in arm.errors()[0]
    arm.close()


def test_outputs_follow_parameters_and_inputs_in_initialization_mode(fmu, built_fmus):
    """FMI 2.0: a master may read outputs in initialization mode to propagate initial
    values; they follow what it has set so far (and a later parameter rebuilds them)."""
    arm = FmuInstance(fmu, "arm")
    arm.fmu.setupExperiment(startTime=0.0)
    arm.fmu.enterInitializationMode()
    arm.set({"initial_gh_angle_1": 0.3})
    assert arm.get("gh_angle_1") == 0.3
    arm.set({"initial_gh_angle_1": 0.5})
    assert arm.get("gh_angle_1") == 0.5
    arm.fmu.exitInitializationMode()
    assert arm.get("gh_angle_1") == 0.5
    arm.close()
    controller = FmuInstance(built_fmus / "MuscleController.fmu", "controller")
    controller.fmu.setupExperiment(startTime=0.0)
    controller.fmu.enterInitializationMode()
    unloaded = controller.get("force_deltoid_middle")
    controller.set({"gh_angle_1": 0.4})          # the arm raised 23 deg above its target
    raised = controller.get("force_deltoid_middle")
    controller.fmu.exitInitializationMode()
    assert raised != unloaded and controller.get("force_deltoid_middle") == raised
    controller.close()


@pytest.mark.parametrize("locked", [True, False], ids=["3-DOF", "6-DOF"])
def test_outputs_are_recomputed_only_when_an_input_they_depend_on_changes(locked):
    """The adapter's lazy outputs (in process, the real ArmDynamics class): before the
    first step every input change recomputes them (initial values follow the inputs);
    after it only inputs some output depends on: the held forces, for the 3-DOF joint
    reaction; in 6-DOF, where that reaction is 0, none (not the wrenches the master writes
    after every step)."""
    from components.arm_dynamics.fmu import ArmDynamics
    arm = ArmDynamics(instance_name="arm")
    reference = {variable.name: vr for vr, variable in arm.vars.items()}
    arm.enter_initialization_mode()
    arm.set_boolean([reference["translations_locked"]], [locked])
    arm.exit_initialization_mode()
    calls = []
    compute = arm.compute_outputs
    arm.compute_outputs = lambda inputs: calls.append(inputs) or compute(inputs)

    def set_and_read(name, value):
        arm.set_real([reference[name]], [value])
        arm.get_real([reference["hht_superior"]])
        return len(calls)

    assert set_and_read("load_2_force_z", 50.0) == 1          # before the first step
    assert arm.do_step(0.0, 1e-3)
    after_step = len(calls)                                      # outputs at the new time
    assert set_and_read("load_2_stiffness_zz", -1e5) == after_step
    assert set_and_read("load_1_force_z", -10.0) == after_step + locked
    assert set_and_read("load_2_force_z", 60.0) == after_step + 2 * locked
    if locked:
        assert calls[-1]["load_2_force_z"] == 60.0              # the inputs are current
