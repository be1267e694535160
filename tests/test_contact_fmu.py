"""The built CartilageContact FMU under fmpy: validation, contract, replay, bad input."""
import math
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from components.cartilage_contact.contact import ContactParameters, evaluate_contact
from orchestrator.instance import FmuInstance

SEAT = 0.002
FORCE = ["contact_force_x", "contact_force_y", "contact_force_z"]
CONTRACT_INPUTS = [f"{p}_{a}" for p in ("head_position", "head_velocity",
                                        "humerus_angular_velocity") for a in "xyz"]
CONTRACT_OUTPUTS = ([f"contact_{q}_{a}" for q in ("force", "moment") for a in "xyz"]
                    + [f"contact_{q}_{i}{j}" for q in ("stiffness", "damping")
                       for i in "xyz" for j in "xyz"]
                    + ["contact_area", "peak_pressure", "peak_strain", "contact_point_count",
                       "overcompressed"] + [f"center_of_pressure_{a}" for a in "xyz"])
CONTRACT_PARAMETERS = ["humeral_head_radius", "glenoid_radius", "aggregate_modulus",
                       "cartilage_thickness", "damping_coefficient", "surface_resolution",
                       "rim_half_axis_superior", "rim_half_axis_anterior"]


@pytest.fixture(scope="module")
def fmu(built_fmus):
    return built_fmus / "CartilageContact.fmu"


def model_description(fmu):
    with zipfile.ZipFile(fmu) as archive:
        return ET.fromstring(archive.read("modelDescription.xml"))


def test_fmu_passes_fmpy_validation(fmu):
    assert validate_fmu(str(fmu)) == []


def test_contract_names_units_and_dependencies(fmu):
    root = model_description(fmu)
    variables = {v.get("name"): v for v in root.find("ModelVariables")}
    causality = {name: v.get("causality") for name, v in variables.items()}
    assert all(causality[n] == "input" for n in CONTRACT_INPUTS)
    assert all(causality[n] == "output" for n in CONTRACT_OUTPUTS)
    assert all(causality[n] == "parameter" for n in CONTRACT_PARAMETERS)
    assert variables["contact_force_z"].find("Real").get("unit") == "N"
    assert variables["contact_stiffness_xy"].find("Real").get("unit") == "N/m"
    assert variables["damping_coefficient"].find("Real").get("unit") == "Pa.s/m"
    # nominal values (FMI 2.0 §2.2.7) give hosts the scale for absolute tolerances
    assert variables["contact_force_z"].find("Real").get("nominal") == "100.0"
    assert variables["head_position_x"].find("Real").get("nominal") == "0.001"
    assert variables["contact_stiffness_xy"].find("Real").get("nominal") == "100000.0"
    assert variables["humerus_angular_velocity_x"].find("Real").get("nominal") is None
    assert all(variables[n].get("initial") == "calculated" for n in CONTRACT_OUTPUTS)
    position_index = str(list(variables).index("head_position_x") + 1)
    unknowns = root.find("ModelStructure/Outputs")
    assert len(unknowns) == sum(1 for c in causality.values() if c == "output")
    names = list(variables)
    for unknown in unknowns:
        output = names[int(unknown.get("index")) - 1]
        if output.startswith("linearization_head_"):     # echoes its own input only
            own = output.replace("linearization_", "")
            assert unknown.get("dependencies") == str(names.index(own) + 1)
        else:
            assert position_index in unknown.get("dependencies").split()
    capabilities = root.find("CoSimulation")
    assert capabilities.get("canGetAndSetFMUstate") == "true"
    assert capabilities.get("canSerializeFMUstate") == "true"


def press_inputs(times):
    """Head pushed in and out of the fossa with a small circular drift."""
    signal = np.zeros(len(times), dtype=[("time", float)] + [(n, float) for n in CONTRACT_INPUTS])
    signal["time"] = times
    depth = 0.6e-3 * (1 - np.cos(2 * np.pi * times))
    signal["head_position_x"] = 0.3e-3 * np.sin(2 * np.pi * times)
    signal["head_position_z"] = -(SEAT + depth)
    signal["head_velocity_x"] = 0.3e-3 * 2 * np.pi * np.cos(2 * np.pi * times)
    signal["head_velocity_z"] = -0.6e-3 * 2 * np.pi * np.sin(2 * np.pi * times)
    signal["humerus_angular_velocity_y"] = 0.5
    return signal


def test_fmpy_simulation_with_time_varying_inputs_equals_the_physics(fmu):
    times = np.linspace(0.0, 1.0, 101)
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=1.0, output_interval=0.01,
                          input=press_inputs(times), output=FORCE + ["peak_strain"])
    params = ContactParameters()
    peak = 0.0
    for row in result[1:]:
        # fmpy applies the inputs at the start of a step and records at its end.
        k = int(round(row["time"] * 100)) - 1
        inputs = press_inputs(times[k:k + 1])
        state = evaluate_contact(params, [inputs[f"head_position_{a}"][0] for a in "xyz"],
                                 [inputs[f"head_velocity_{a}"][0] for a in "xyz"],
                                 [inputs[f"humerus_angular_velocity_{a}"][0] for a in "xyz"])
        np.testing.assert_allclose([row[n] for n in FORCE], state.force, rtol=1e-12, atol=1e-9)
        peak = max(peak, row["contact_force_z"])
    assert peak > 100.0


def FmuSession(fmu, instance_name="test", parameters=None):
    instance = FmuInstance(fmu, instance_name)
    instance.initialize(parameters)
    return instance


def run_steps(session, signal, start, stop):
    outputs = []
    for k in range(start, stop):
        session.set({n: signal[n][k] for n in CONTRACT_INPUTS})
        session.fmu.doStep(signal["time"][k], 0.01)
        outputs.append(session.get_many(FORCE + ["peak_pressure", "contact_stiffness_zz"]))
    return np.array(outputs)


def test_state_save_restore_mid_run_replays_bit_identically(fmu):
    signal = press_inputs(np.linspace(0.0, 1.0, 101))
    session = FmuSession(fmu)
    run_steps(session, signal, 0, 40)
    saved = session.fmu.getFMUstate()
    serialized = session.fmu.serializeFMUstate(saved)
    first = run_steps(session, signal, 40, 100)
    session.fmu.setFMUstate(saved)
    again = run_steps(session, signal, 40, 100)
    assert np.array_equal(first, again)
    fresh = FmuSession(fmu, instance_name="fresh")
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(serialized))
    assert np.array_equal(first, run_steps(fresh, signal, 40, 100))
    session.close()
    fresh.close()


@pytest.mark.parametrize("name, value", [
    ("glenoid_radius", 0.029), ("cartilage_thickness", 0.0), ("aggregate_modulus", -1.0),
    ("surface_resolution", 1), ("damping_coefficient", float("nan")),
])
def test_bad_parameter_gives_error_status_naming_it(fmu, name, value):
    session = FmuSession(fmu, parameters={name: value})
    with pytest.raises(Exception, match="discard"):
        session.fmu.doStep(0.0, 0.01)
    errors = session.errors()
    assert errors and all(name in e for e in errors)
    assert not any("Fatal" in text for _, text in session.messages)
    session.close()


def test_nan_input_gives_error_status_naming_it(fmu):
    session = FmuSession(fmu)
    session.set({"head_position_y": math.nan})
    with pytest.raises(Exception, match="discard"):
        session.fmu.doStep(0.0, 0.01)
    assert any("head_position_y" in e for e in session.errors())
    session.close()


def test_overcompression_is_logged_as_a_warning(fmu):
    session = FmuSession(fmu)
    session.set({"head_position_z": -(SEAT + 0.9 * 0.00355)})
    session.fmu.doStep(0.0, 0.01)
    assert session.get("overcompressed") is True
    assert any(status == 1 and "strain_limit" in text for status, text in session.messages)
    session.close()


def test_many_instances_in_one_process(fmu):
    # Guards the entry-script fix for pythonfmu 0.7's findClass reference bug (build.py).
    sessions = [FmuSession(fmu, instance_name=f"c{k}") for k in range(6)]
    for k, session in enumerate(sessions):
        session.set({"head_position_z": -(SEAT + 1e-4 * (k + 1))})
    forces = [session.get("contact_force_z") for session in sessions]
    assert all(b > a > 0.0 for a, b in zip(forces, forces[1:]))
    for session in sessions:
        session.close()
