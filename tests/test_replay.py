"""Component replay from a log: the regression check for a swapped component."""
import pytest

from orchestrator.cli import main
from orchestrator.replay import replay
from orchestrator.run import run


@pytest.fixture(scope="module")
def log(tmp_path_factory, built_fmus):
    path = tmp_path_factory.mktemp("replay") / "short.mcap"
    result = run("scenarios/abduction_6dof.yaml", ["experiment.stop_time=0.3"], path)
    assert result.summary.status == "finished"
    return path


def test_replaying_the_contact_reproduces_its_outputs_bit_identically(log):
    differences, times, _, state = replay(log, "contact")
    assert state.startswith("complete, run finished")
    # 0.3 s at rest: a first 2.5-ms step, then the controller's 5-ms samples
    assert len(times) == 62 and len(differences) > 100
    assert all(d.max_abs == 0.0 for d in differences)


def test_a_different_aggregate_modulus_shows_the_expected_differences(log):
    differences = {d.name: d for d in replay(log, "contact", overrides=["aggregate_modulus=3e6"])[0]}
    assert differences["contact_force_z"].max_rel > 0.1          # 1.5x stiffer cartilage
    assert differences["contact_area"].max_abs == 0.0            # geometry only


def test_replay_mistakes_exit_with_status_2(log, capsys, built_fmus):
    assert main(["replay", str(log), "--component", "nope"]) == 2
    assert "no instance 'nope'" in capsys.readouterr().err
    assert main(["replay", str(log), "--component", "contact", "--fmu",
                 str(built_fmus / "ArmDynamics.fmu")]) == 2
    assert "has no input(s)" in capsys.readouterr().err
    assert main(["replay", str(log), "--component", "contact"]) == 0
    assert "bit-identical" in capsys.readouterr().out
