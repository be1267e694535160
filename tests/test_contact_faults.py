"""Impossible contact physics stops with its cause (the real CartilageContact FMU via fmpy):
the head leaving the fossa, the cartilage crushed past its model; relaxable on purpose, and
silent in the paper's run."""
import pytest

from components.cartilage_contact.contact import ContactParameters, evaluate_contact
from orchestrator.instance import FmuInstance
from orchestrator.run import run

SEAT = 0.002           # r_g - r_h of the default geometry [m]
STEP = 0.0025


@pytest.fixture
def contact(built_fmus):
    instances = []

    def make(parameters=None):
        instance = FmuInstance(built_fmus / "CartilageContact.fmu", "contact")
        instance.initialize(parameters)
        instances.append(instance)
        return instance
    yield make
    for instance in instances:
        instance.close()


def pressed_to(strain):
    """Head position pressed straight into the fossa to a peak strain u/b (eq. 5: u = |x| -
    r_g at the deepest head point, which lies on the axis, so u = depth - seat)."""
    thickness = ContactParameters().cartilage_thickness
    return {"head_position_z": -(SEAT + strain * thickness)}


def step(instance, time=1.0):
    """fmi2DoStep; True unless the FMU refused it (fmpy raises on fmi2Discard or worse)."""
    try:
        instance.fmu.doStep(time, STEP)
        return True
    except Exception as error:  # noqa: BLE001 - fmpy's FMICallException
        assert "discard" in str(error)
        return False


def test_cartilage_crushed_past_max_strain_stops_naming_strain_and_time(contact):
    instance = contact()
    instance.set(pressed_to(1.2))
    strain = instance.get("peak_strain")
    assert strain == pytest.approx(1.2, rel=1e-9)
    assert not step(instance)
    (message,) = instance.errors()
    assert message.startswith("contact: cartilage crushed past its model at t = 1.0025 s: "
                              "peak strain 1.2 (penetration 4.26 mm through 3.55 mm of "
                              "cartilage) exceeds max_strain 1")
    assert "fault_on_overcompression = false" in message
    assert not step(instance, 1.0025)           # latched: every later step refused


def test_head_leaving_the_fossa_stops_naming_the_head_position(contact):
    instance = contact({"rim_half_axis_superior": 0.0156, "rim_half_axis_anterior": 0.0119})
    # centre pointing 30 deg superior: beyond the 15.6 mm rim of a 32 mm glenoid (29 deg)
    instance.set({"head_position_y": 0.5 * 0.0025, "head_position_z": -0.866 * 0.0025})
    assert instance.get("outside_fossa") is True
    assert not step(instance)
    (message,) = instance.errors()
    assert message.startswith("contact: head left the fossa at t = 1.0025 s: the head centre "
                              "r_HH = (0, 1.25, -2.17) mm points beyond the glenoid rim")
    assert "fault_on_leaving_fossa = false" in message


def test_without_a_rim_the_equator_bounds_the_fossa(contact):
    """arm.initial_hht_z = 0.05 put the head 48 mm out of a rimless glenoid: 50 kN."""
    instance = contact()
    instance.set({"head_position_z": 0.0475})
    assert not step(instance)
    assert "points beyond the glenoid's equator (no rim)" in instance.errors()[0]


def test_faults_are_relaxed_on_purpose(contact):
    relaxed = contact({"fault_on_overcompression": False})
    relaxed.set(pressed_to(1.2))
    assert step(relaxed) and relaxed.errors() == []
    assert any("beyond strain_limit 0.8" in text for status, text in relaxed.messages
               if status == 1)                              # still a warning
    larger = contact({"max_strain": 1.5})
    larger.set(pressed_to(1.2))
    assert step(larger)
    outside = contact({"fault_on_leaving_fossa": False})
    outside.set({"head_position_z": 0.0475})
    assert step(outside) and outside.errors() == []


def test_below_the_limits_a_step_is_accepted(contact):
    instance = contact()
    instance.set(pressed_to(0.95))                   # over strain_limit, under max_strain
    assert step(instance) and instance.errors() == []
    state = evaluate_contact(ContactParameters(), [0.0, 0.0, -(SEAT + 0.95 * 0.00355)],
                             [0.0] * 3, [0.0] * 3)
    # the FMU's output is eq. 5 at the input it was given (the kernel, here called directly)
    assert instance.get("contact_force_z") == pytest.approx(state.force[2], rel=1e-12)


def test_bad_max_strain_is_refused(contact):
    instance = contact({"max_strain": 0.0})
    assert not step(instance)
    assert "max_strain" in instance.errors()[0]


def test_the_paper_run_does_not_trip_and_states_its_limits(tmp_path, built_fmus):
    """The first second of the paper's scenario (rest, then the motion's start) runs clean;
    the whole motion peaks at a strain of 0.23 (tests/test_paper.py runs it to the end)."""
    result = run("scenarios/abduction_6dof.yaml", ["experiment.stop_time=1.0"],
                 tmp_path / "run.mcap")
    assert result.summary.status == "finished"
    parameters = result.scenario.component("contact").parameters
    assert parameters["max_strain"] == 1.0
    assert parameters["fault_on_overcompression"] is True
    assert parameters["fault_on_leaving_fossa"] is True
