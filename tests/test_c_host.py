"""Each FMU's binary in a C host of our own (tests/c_host/fmi2_host.c, built with gcc): load,
instantiate, set up, initialize, step, terminate, free, unload, exit, 20 times each in
fresh processes, as a C tool (the FMU compliance checker, OMSimulator's CLI) runs it.
pythonfmu's binary does not link libpython (it takes the host's): a C host preloads it
(docs/other-tools.md), as here. Before orchestrator/unload_hook.py every FMU but HandLoad
aborted at exit (pythonfmu's use-after-free: 20 of 20 runs each)."""
import os
import shutil
import subprocess
import sysconfig
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

from orchestrator.build import discover

RUNS = 20
STEPS = 4                               # communication steps of the DefaultExperiment's size
HOST_SOURCE = Path(__file__).with_name("c_host") / "fmi2_host.c"
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or not LIBPYTHON.exists(),
                                reason="needs gcc and a shared libpython")


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    program = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    subprocess.run(["gcc", "-O1", "-Wall", "-Werror", "-o", str(program), str(HOST_SOURCE),
                    "-ldl"], check=True)
    return program


def unpacked(fmu, folder):
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    root = ET.parse(folder / "modelDescription.xml").getroot()
    step = root.find("DefaultExperiment").get("stepSize")
    return root.get("guid"), step


def run_host(host, fmu, folder, runs=1):
    """The C host's runs of `fmu` (unpacked into `folder`), each in a fresh process, one
    at a time as they are asked for."""
    guid, step = unpacked(fmu, folder)
    identifier = fmu.stem
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment.update(LD_PRELOAD=str(LIBPYTHON),
                       PYTHONPATH=sysconfig.get_paths()["purelib"])
    command = [str(host), str(folder / "binaries" / "linux64" / f"{identifier}.so"),
               (folder / "resources").as_uri(), guid, identifier, str(STEPS), step]
    return (subprocess.run(command, env=environment, capture_output=True, text=True,
                           timeout=600) for _ in range(runs))


@pytest.mark.parametrize("identifier", [c.model_identifier for c in discover()])
def test_every_fmi_call_of_the_life_cycle_succeeds_in_a_c_host(host, built_fmus, tmp_path,
                                                               identifier):
    completed, = run_host(host, built_fmus / f"{identifier}.fmu", tmp_path)
    assert "done: status 0" in completed.stdout, completed.stdout[-500:] + completed.stderr
    assert completed.returncode == 0, completed.stderr.strip()[-300:]       # a clean exit


@pytest.mark.slow

@pytest.mark.parametrize("identifier", [c.model_identifier for c in discover()])
def test_every_fmu_exits_cleanly_from_a_c_host_20_times(host, built_fmus, tmp_path,
                                                        identifier):
    runs = run_host(host, built_fmus / f"{identifier}.fmu", tmp_path, RUNS)
    for run, completed in enumerate(runs, start=1):
        assert "done: status 0" in completed.stdout, completed.stdout[-500:]   # every call OK
        assert completed.returncode == 0, (f"run {run} of {RUNS}: exit {completed.returncode}"
                                           f" after the FMU was unloaded: "
                                           f"{completed.stderr.strip()[-300:]}")
