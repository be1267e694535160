"""Each FMU alone in another tool, as `fmpy simulate X.fmu` runs it (its DefaultExperiment,
no inputs connected): the arm with nothing holding its head warns in the host's log at the
default level; with a load, or with the translations locked, it does not."""
import subprocess
import sys

import pytest

from components.arm_dynamics.fmu import ArmDynamics

WARNING = "no load on the humerus"


def warnings_of_a_step(**inputs):
    """The warnings the arm logs over its first step (in process: pythonfmu's queue)."""
    arm = ArmDynamics(instance_name="arm")
    for name, value in inputs.items():
        arm.write(name, value)
    arm.enter_initialization_mode()
    arm.exit_initialization_mode()
    assert arm.do_step(0.0, 0.0025)
    return [m.msg for m in arm.log_queue if m.status == 1], arm


def test_the_arm_alone_warns_that_nothing_holds_its_head():
    warnings, arm = warnings_of_a_step()
    assert len(warnings) == 1 and warnings[0].startswith("arm: " + WARNING), warnings
    assert "translations_locked = true" in warnings[0]
    assert arm.do_step(0.0025, 0.0025)                     # once, not every step
    assert len([m for m in arm.log_queue if m.status == 1]) == 1


@pytest.mark.parametrize("inputs", [{"load_2_force_y": 60.0}, {"translations_locked": True},
                                    {"load_1_stiffness_zz": 1e5}])
def test_a_loaded_or_locked_arm_does_not_warn(inputs):
    assert warnings_of_a_step(**inputs)[0] == []


def test_fmpy_shows_the_warning_at_its_default_log_level(built_fmus, tmp_path):
    """fmpy simulate without --debug-logging: pythonfmu alone would drop the warning."""
    script = ("import os, sys; from fmpy import simulate_fmu; "
              f"simulate_fmu({str(built_fmus / 'ArmDynamics.fmu')!r}, stop_time=0.01); "
              "sys.stdout.flush(); os._exit(0)")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    shown = [line for line in result.stdout.splitlines() if WARNING in line]
    assert len(shown) == 1 and shown[0].startswith("[WARNING]"), result.stdout
