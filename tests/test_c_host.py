"""Each FMU's binary in a C host of our own (tests/c_host/fmi2_host.c, built with gcc): load,
instantiate, set up, initialize, step, terminate, free, unload, exit, 20 times each in
fresh processes, as a C tool (the FMU compliance checker, OMSimulator's CLI) runs it.
pythonfmu's binary does not link libpython (it takes the host's): a C host preloads it
(docs/other-tools.md), as here."""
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


@pytest.mark.parametrize("identifier", [c.model_identifier for c in discover()])
def test_every_fmu_runs_and_exits_cleanly_in_a_c_host_20_times(host, built_fmus, tmp_path,
                                                               identifier):
    guid, step = unpacked(built_fmus / f"{identifier}.fmu", tmp_path)
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    environment.update(LD_PRELOAD=str(LIBPYTHON),
                       PYTHONPATH=sysconfig.get_paths()["purelib"])
    command = [str(host), str(tmp_path / "binaries" / "linux64" / f"{identifier}.so"),
               (tmp_path / "resources").as_uri(), guid, identifier, str(STEPS), step]
    for run in range(1, RUNS + 1):
        completed = subprocess.run(command, env=environment, capture_output=True, text=True,
                                   timeout=600)
        assert "done: status 0" in completed.stdout, completed.stdout[-500:]   # every call OK
        assert completed.returncode == 0, (f"run {run} of {RUNS}: exit {completed.returncode}"
                                           f" after the FMU was unloaded: "
                                           f"{completed.stderr.strip()[-300:]}")
