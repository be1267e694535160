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


def test_replay_ends_with_a_verdict_against_the_stated_tolerance(log, capsys):
    """Exit 0 with PASS when every output is within the relative tolerance (default 0:
    bit-identical), 1 with FAIL naming the worst outputs otherwise, 2 for a negative one."""
    assert main(["replay", str(log), "--component", "contact"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "PASS: all 120 outputs bit-identical"
    stiffer = ["replay", str(log), "--component", "contact", "--set", "aggregate_modulus=3e6"]
    assert main(stiffer) == 1
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.startswith("FAIL: ") and "not bit-identical" in line
    differences = replay(log, "contact", overrides=["aggregate_modulus=3e6"])[0]
    worst = max(d.max_rel for d in differences)
    assert worst > 0.1 and line.split("worst relative differences: ")[1].split(",")[0] \
        == next(f"{d.name} {d.max_rel:.3g}" for d in differences if d.max_rel == worst)
    assert main([*stiffer, "--tolerance", repr(worst * 1.001)]) == 0
    assert capsys.readouterr().out.splitlines()[-1].startswith("PASS: all 120 outputs within")
    assert main([*stiffer, "--tolerance", repr(worst * 0.999)]) == 1
    assert main([*stiffer, "--ignore", "contact_*", "--ignore", "pressure_grid_*"]) == 1
    assert "ignored)" in capsys.readouterr().out
    assert main([*stiffer, "--ignore", "*"]) == 2                 # nothing left to judge
    assert "leaves none of the 120 outputs" in capsys.readouterr().err
    assert main([*stiffer, "--tolerance", "-1"]) == 2
    assert "--tolerance" in capsys.readouterr().err
