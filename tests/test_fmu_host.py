"""What a host needs: the real FMUs under fmpy in a Python that lacks a module, and complete
FMU states (a restored state replays bit-identically)."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from orchestrator.instance import FmuInstance

# os._exit after a finished simulation: the interpreter's teardown after pythonfmu FMUs
# aborts now and then ("corrupted double-linked list", pythonfmu issue #228; `hht` exits
# the same way, orchestrator/cli.py console_main), which is not what these tests are about.
SIMULATE = ("import os, sys; from fmpy import simulate_fmu; "
            "simulate_fmu({fmu!r}, stop_time=0.02); sys.stdout.flush(); os._exit(0)")


def host_without(module, tmp_path):
    """A PYTHONPATH folder where `import module` fails as if it were not installed."""
    folder = tmp_path / f"no_{module}"
    folder.mkdir()
    (folder / f"{module}.py").write_text(
        f"raise ModuleNotFoundError(\"No module named '{module}'\", name={module!r})\n")
    return {"PYTHONPATH": str(folder), "PATH": "/usr/bin:/bin"}


def simulate(fmu, environment, tmp_path):
    return subprocess.run([sys.executable, "-c", SIMULATE.format(fmu=str(fmu))],
                          env=environment, cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)


def test_a_module_that_fails_to_import_is_named_with_the_pip_line(built_fmus, tmp_path):
    """fmpy said only "Failed to instantiate model" (pythonfmu logs the exception only with
    debug logging on): fmpy's log at its default level (stdout) now names the module and
    what to install. (A daqp that is found but fails to import: tests/test_bare_host.py has
    the modules that are not there at all.)"""
    result = simulate(built_fmus / "MuscleController.fmu", host_without("daqp", tmp_path),
                      tmp_path)
    assert result.returncode != 0
    assert "Failed to instantiate model" in result.stderr
    logged = [line for line in result.stdout.splitlines()
              if line.startswith("[ERROR] MuscleController FMU: the host Python")]
    assert len(logged) == 1, result.stdout
    assert "No module named 'daqp'" in logged[0] and 'pip install "daqp>=0.5"' in logged[0]


def test_the_missing_module_reaches_the_fmi_logger_with_debug_logging(built_fmus, tmp_path):
    script = textwrap.dedent(f"""
        from fmpy import simulate_fmu
        seen = []
        try:
            simulate_fmu({str(built_fmus / 'MuscleController.fmu')!r}, stop_time=0.02,
                         debug_logging=True, logger=lambda *a: seen.append(a[-1].decode()))
        except Exception:
            pass
        print("LOGGED:", " | ".join(seen))
    """)
    result = subprocess.run([sys.executable, "-c", script], env=host_without("daqp", tmp_path),
                            cwd=tmp_path, capture_output=True, text=True, timeout=120)
    logged = result.stdout.split("LOGGED:", 1)[1]
    assert "No module named 'daqp'" in logged and 'pip install "daqp>=0.5"' in logged, logged


@pytest.mark.parametrize("name, module", [("ArmDynamics", "yaml"),
                                          ("MuscleController", "yaml"),
                                          ("MuscleController", "cvxpy"),
                                          ("CartilageContact", "yaml")])
def test_the_fmus_run_without_pyyaml_and_cvxpy(built_fmus, tmp_path, name, module):
    result = simulate(built_fmus / f"{name}.fmu", host_without(module, tmp_path), tmp_path)
    assert result.returncode == 0, result.stderr


INPUTS = {
    "ArmDynamics": lambda k: {"load_1_force_y": 40.0 + k, "load_1_moment_z": 0.5,
                              "load_2_force_z": 80.0},
    "CartilageContact": lambda k: {"head_position_z": -0.0022 - 1e-5 * k,
                                   "head_velocity_z": -1e-3, "humerus_angular_velocity_y": 0.3},
    "MuscleController": lambda k: {"gh_angle_1": 0.01 * k, "gh_angle_rate_1": 0.3,
                                   "head_position_z": -0.0021, "contact_force_z": 100.0 + k,
                                   "contact_moment_x": 300.0 * (k % 3),
                                   "desired_gh_angle_1": 0.012 * k, "desired_gh_angle_rate_1": 0.36,
                                   "scapula_upward_rotation": 0.004 * k,
                                   "scapula_upward_rotation_rate": 0.1},
}
PARAMETERS = {"MuscleController": {"rate_filter_time_constant": 0.05, "min_activation": 0.01},
              "ArmDynamics": {"integrator": 1}, "CartilageContact": {}}
WALL_CLOCK = {"qp_solve_time"}


@pytest.mark.parametrize("name", sorted(INPUTS))
@pytest.mark.parametrize("serialized", [False, True])
def test_a_restored_state_replays_every_output_bit_for_bit(built_fmus, name, serialized):
    """fmi2SetFMUstate, then the same steps: every output (wall-clock ones aside) equal to
    the bit, also through fmi2SerializeFMUstate into a fresh instance."""
    fmu = built_fmus / f"{name}.fmu"
    first = FmuInstance(fmu, "first")
    outputs = [v.name for v in first.description.modelVariables
               if v.causality == "output" and v.name not in WALL_CLOCK]
    step = 0.005

    def drive(instance, start, count):
        rows = []
        for k in range(start, start + count):
            instance.set(INPUTS[name](k))
            instance.fmu.doStep(step * k, step)
            rows.append(instance.get_many(outputs))
        return rows

    first.initialize(PARAMETERS[name])
    drive(first, 0, 6)
    state = first.fmu.getFMUstate()
    expected = drive(first, 6, 12)
    if serialized:
        data = first.fmu.serializeFMUstate(state)
        replay = FmuInstance(fmu, "second")
        replay.initialize(PARAMETERS[name])
        replay.fmu.setFMUstate(replay.fmu.deSerializeFMUstate(data))
    else:
        replay = first
        first.fmu.setFMUstate(state)
    replayed = drive(replay, 6, 12)
    for instance in {id(first): first, id(replay): replay}.values():
        assert instance.errors() == []
        instance.close()
    for row, again in zip(expected, replayed):
        differing = [n for n, a, b in zip(outputs, row, again)
                     if np.asarray(a).tobytes() != np.asarray(b).tobytes()]
        assert differing == []
