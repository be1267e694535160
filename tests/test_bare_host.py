"""Each FMU in a host Python that has fmpy only (a fresh venv: `pip install fmpy`), as a
user of another FMI tool runs it: first instantiation fails, with every missing module and
the pip line in fmpy's log at its default level (no debug logging); then, after
`pip install -r` of the FMU's own resources/requirements.txt, it gives the project venv's
output. The venv is made once per test session (~50 s: pip from the local wheels).
"""
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

FMUS = ("ArmDynamics", "CartilageContact", "HandLoad", "MotionProfile", "MuscleController")
STOP_TIME = "0.05"               # s: 20 of the DefaultExperiment's 2.5-ms steps
RUNNER = Path(__file__).with_name("fmpy_host_run.py")
WALL_CLOCK_OUTPUTS = {"qp_solve_time"}       # measured time, not a result
RELATIVE_TOLERANCE = 1e-12        # same code in two installs of the same packages


def host_environment():
    """This environment without the worktree on sys.path or user site-packages."""
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    environment["PYTHONNOUSERSITE"] = "1"
    return environment


def pip(python, *arguments):
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                    "--no-compile", *arguments], check=True, env=host_environment(),
                   capture_output=True, text=True)


def run_in(python, folder, fmus, name):
    out = folder / f"{name}.json"
    completed = subprocess.run([str(python), str(RUNNER), STOP_TIME, str(out),
                                *map(str, fmus)], env=host_environment(), cwd=folder,
                               capture_output=True, text=True, timeout=900)
    assert completed.returncode == 0, completed.stderr
    return json.loads(out.read_text()), completed.stdout


def requirement_lines(fmu):
    with zipfile.ZipFile(fmu) as archive:
        return archive.read("resources/requirements.txt").decode().split()


@pytest.fixture(scope="module")
def bare_host(built_fmus, tmp_path_factory):
    """(results and log before the install, results after, the project venv's results)."""
    folder = tmp_path_factory.mktemp("bare_host")
    python = folder / "venv" / "bin" / "python"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder / "venv")],
                   check=True)
    pip(python, "fmpy")
    fmus = [built_fmus / f"{name}.fmu" for name in FMUS]
    before, log = run_in(python, folder, fmus, "before")
    options = []
    for fmu in fmus:                       # each FMU's own resources/requirements.txt
        requirements = folder / f"{fmu.stem}-requirements.txt"
        with zipfile.ZipFile(fmu) as archive:
            requirements.write_bytes(archive.read("resources/requirements.txt"))
        options += ["-r", str(requirements)]
    pip(python, *options)
    after, _ = run_in(python, folder, fmus, "after")
    project, _ = run_in(sys.executable, folder, fmus, "project")
    return before, log, after, project


def test_a_bare_host_refuses_to_instantiate_naming_each_missing_module(bare_host, built_fmus):
    before, log, _, _ = bare_host
    for name in FMUS:
        lines = requirement_lines(built_fmus / f"{name}.fmu")
        if lines == ["numpy>=1.26"]:                     # fmpy brings numpy: runs as is
            assert "outputs" in before[name], before[name]
            continue
        assert before[name] == {"error": "Failed to instantiate model"}, before[name]
        logged = [line for line in log.splitlines() if line.startswith(f"[ERROR] {name} FMU")]
        assert len(logged) == 1, log
        for missing in ("numba", "llvmlite", "scipy") + (("daqp",) if name ==
                                                          "MuscleController" else ()):
            assert f"no module named {missing}" in logged[0]
        assert "pip install " + " ".join(f'"{line}"' for line in lines) in logged[0]


def test_after_pip_install_of_its_requirements_each_fmu_gives_the_project_output(bare_host):
    _, _, after, project = bare_host
    for name in FMUS:
        assert "outputs" in after[name], after[name]
        ours, theirs = after[name]["outputs"], project[name]["outputs"]
        assert ours.keys() == theirs.keys()
        assert ours["time"][-1] == pytest.approx(float(STOP_TIME))
        for column in ours.keys() - WALL_CLOCK_OUTPUTS:
            reference = np.asarray(theirs[column], dtype=float)
            scale = max(np.abs(reference).max(), 1e-300)
            np.testing.assert_allclose(np.asarray(ours[column], dtype=float), reference,
                                       rtol=0, atol=RELATIVE_TOLERANCE * scale,
                                       err_msg=f"{name}.{column}")
