"""The paper's SSP in two SSP masters no one here wrote, libcosim (libcosimpy) and Ecos
(ecospy), without edits: both apply its parameter bindings and give the same HHT.

SSP 1.0 applies every ParameterBinding of a component; Ecos applies only the parameter sets
of the name `init(parameter_set=...)` is given (alternatives by name), so every component's
inline set is named orchestrator.ssp.PARAMETER_SET. Both masters step every FMU at 1 ms
(no multi-rate: the controller's step_multiple, our annotation, is theirs to ignore) and
transfer every connection once per step, so they run the same scheme.
"""
import ctypes
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from orchestrator.ssp import PARAMETER_SET, export_ssp

STEP = 1e-3                    # s
STEPS = 500                    # 0.5 s: the arm at rest on the cartilage before the motion
HHT = ("hht_superior", "hht_anterior", "hht_lateral")
AGREEMENT = 1e-7               # m: 1e-4 mm


def load_ecos():
    """ecospy, its libecosc.so needing libtbb.so.12 (pip package tbb, in the venv's lib)."""
    library = Path(sys.prefix) / "lib" / "libtbb.so.12"
    if library.exists():
        ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)
    import ecospy
    return ecospy


@pytest.fixture(scope="module")
def paper_ssp(built_fmus, tmp_path_factory):
    return export_ssp("scenarios/abduction_6dof.yaml",
                      tmp_path_factory.mktemp("ecos") / "abduction_6dof.ssp",
                      ["experiment.stop_time=0.5"])


def ecos_series(ssp, parameter_set):
    ecospy = load_ecos()
    rows = []
    with ecospy.EcosSimulation(ssp_path=str(ssp), step_size=STEP) as simulation:
        simulation.init(parameter_set=parameter_set)
        applied = simulation.get_real("arm::initial_hht_y")     # the FMU's default: 0
        for _ in range(STEPS):
            simulation.step()
            rows.append([simulation.get_real(f"arm::{name}") for name in HHT])
        simulation.terminate()
    return applied, np.array(rows)


def libcosim_series(ssp):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(STEP * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    arm = execution.slave_index_from_instance_name("arm")
    references = {v.name: v.valueReference for v in read_model_description(
        "fmus/ArmDynamics.fmu").modelVariables}
    rows = []
    for _ in range(STEPS):
        execution.step()
        rows.append(observer.last_real_values(arm, [references[name] for name in HHT]))
    return np.array(rows)


def test_ecos_and_libcosim_give_the_same_hht_from_the_paper_ssp(paper_ssp):
    applied, ecos = ecos_series(paper_ssp, PARAMETER_SET)
    assert applied == pytest.approx(0.506e-3, rel=1e-15)     # the scenario's binding
    libcosim = libcosim_series(paper_ssp)
    # the head stays seated near its initial offset (0.506 mm superior), moving by um
    assert np.all(np.abs(ecos[:, 0] - 0.506e-3) < 0.05e-3), ecos[:, 0].min()
    assert np.ptp(ecos[:, 0]) > 1e-9                          # it does move
    # measured: 8.6e-18 m (the same scheme; without the shared name Ecos applied no
    # parameter and the head left the joint, 287 mm off by 0.5 s)
    np.testing.assert_allclose(ecos, libcosim, rtol=0, atol=AGREEMENT)
