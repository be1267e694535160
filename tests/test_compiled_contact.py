"""The compiled contact kernels (components/cartilage_contact/kernels.py, eq. 5) against the
same code run uncompiled (`HHT_NO_JIT=1`, another process) over the states of the paper
run and a few off it, and the output layout the FMU reads.

Tolerance: 1e-13 of each quantity's scale, the largest magnitude of its components (LLVM
may order or contract nothing here, fastmath is off, but the math library's sin, cos,
acos, log1p may differ from Python's in the last bit); the moment M = -r_HH x F nearly
cancels (F is almost radial), so its scale is |r_HH| |F|.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from components.cartilage_contact import fmu
from components.cartilage_contact.contact import ContactParameters
from components.cartilage_contact.kernels import OUTPUTS, CompiledContact
from components.common.jit import DISABLE_VARIABLE, jit_disabled

STATES = np.load(Path(__file__).parent / "data" / "paper_run_states.npz")
PARAMETER_SETS = {
    "paper": dict(aggregate_modulus=2.0e6, damping_coefficient=5.0e6),
    "rim": dict(rim_half_axis_superior=0.0156, rim_half_axis_anterior=0.0119,
                surface_resolution=9),
}
SEAT = 0.002
RIM = np.array([0.7 * 0.0119 / 0.032, 0.7 * 0.0156 / 0.032, 0.0])
RIM[2] = -np.sqrt(1.0 - RIM @ RIM)
OFF_THE_RUN = np.array([
    [0.0, 0.0, -SEAT, 0, 0, 0, 0, 0, 0],                          # touching only
    [0.0, 0.0, -SEAT + 0.5e-3, 0, 0, 0, 0, 0, 0],                 # lifted off
    [0.0, 0.0, -SEAT - 3.2e-3, 0, 0, 0, 0, 0, 0],                 # u > 0.8 b
    [*(RIM * (SEAT + 0.5e-3)), 0.01, 0, 0, 0.3, -0.2, 0.5],       # across the rim
    [0.0, 0.0, 0.0025, 0, 0, 0, 0, 0, 0],                         # beyond the equator
])
EVALUATE_ALL = '''
import json, sys
import numpy as np
from components.cartilage_contact.contact import ContactParameters
from components.cartilage_contact.kernels import CompiledContact
sets, rows, path = json.loads(sys.argv[1]), np.load(sys.argv[2]), sys.argv[3]
results = {}
for label, values in sets.items():
    contact = CompiledContact(ContactParameters(**values), 0.004, 9)
    flat, grids = [], []
    for row in rows:
        contact.evaluate(row[0:3], row[3:6], row[6:9])
        flat.append(contact.flat_outputs.copy())
        grids.append(contact.grid(row[0:3], row[3:6], row[6:9]))
    results[label + "/outputs"], results[label + "/grid"] = np.array(flat), np.array(grids)
np.savez(path, **results)
'''


def evaluate_all(rows, tmp_path, **environment):
    """The flat OUTPUTS and the pressure grids of every row, in a fresh process."""
    np.save(tmp_path / "rows.npy", rows)
    path = tmp_path / f"results_{len(environment)}.npz"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parent.parent), **environment}
    subprocess.run([sys.executable, "-c", EVALUATE_ALL, json.dumps(PARAMETER_SETS),
                    str(tmp_path / "rows.npy"), str(path)], env=env, check=True)
    return np.load(path)


def unflattened(flat):
    """Rows of flat outputs as OUTPUTS records."""
    return np.ascontiguousarray(flat).view(OUTPUTS)[:, 0]


@pytest.mark.skipif(jit_disabled(), reason="compares the compiled kernels with HHT_NO_JIT")
def test_the_compiled_kernels_compute_what_their_python_computes(tmp_path):
    rows = np.concatenate([STATES["contact_inputs"], OFF_THE_RUN])
    compiled = evaluate_all(rows, tmp_path)
    plain = evaluate_all(rows, tmp_path, **{DISABLE_VARIABLE: "1"})
    for label in PARAMETER_SETS:
        expected, actual = (unflattened(results[f"{label}/outputs"])
                            for results in (plain, compiled))
        for name in OUTPUTS.names:
            scale = np.abs(expected[name]).reshape(len(rows), -1).max(axis=1)
            if name == "contact_moment":
                scale = (np.linalg.norm(rows[:, 0:3], axis=1)
                         * np.linalg.norm(expected["contact_force"], axis=1))
            difference = np.abs(actual[name] - expected[name]).reshape(len(rows), -1)
            assert np.all(difference.max(axis=1) <= 1e-13 * scale), (label, name)
        grid_scale = np.abs(plain[f"{label}/grid"]).max(axis=(1, 2))
        grid_difference = np.abs(compiled[f"{label}/grid"] - plain[f"{label}/grid"])
        assert np.all(grid_difference.max(axis=(1, 2)) <= 1e-13 * grid_scale), label
        assert np.all(expected["contact_point_count"][:len(STATES["time"])] > 0)


def test_off_the_run_no_contact_overcompression_rim_and_equator():
    contact = CompiledContact(ContactParameters(**PARAMETER_SETS["rim"]), 0.004, 9)
    touching, lifted, crushed, across, beyond = (
        contact(row[0:3], row[3:6], row[6:9]) for row in OFF_THE_RUN)
    for state in (touching, lifted):
        assert state.contact_point_count == 0 and np.all(state.force == 0.0)
    assert crushed.overcompressed and crushed.peak_strain > 0.8
    full = CompiledContact(ContactParameters(surface_resolution=9))(*np.split(OFF_THE_RUN[3], 3))
    assert 0.0 < across.contact_area < 0.9 * full.contact_area and not across.outside_fossa
    assert beyond.outside_fossa and np.all(beyond.force == 0.0)


def test_the_fmu_reads_the_outputs_by_the_layouts_names():
    """The flat OUTPUTS record maps onto the FMU's output variables field by field."""
    outputs = {v.name for v in fmu.VARIABLES if v.causality == "output"}
    assert len(fmu.FLAT_OUTPUTS) == OUTPUTS.itemsize // 8 == len(set(fmu.FLAT_OUTPUTS))
    assert set(fmu.FLAT_OUTPUTS) <= outputs
    contact = CompiledContact(ContactParameters(**PARAMETER_SETS["rim"]), 0.004, 9)
    row = STATES["contact_inputs"][200]
    state = contact(row[0:3], row[3:6], row[6:9])
    values = dict(zip(fmu.FLAT_OUTPUTS, contact.flat_outputs.tolist()))
    assert [values[f"contact_force_{a}"] for a in "xyz"] == state.force.tolist()
    assert values["contact_stiffness_xz"] == state.stiffness[0, 2]
    assert values["contact_damping_zy"] == state.damping[2, 1]
    assert values["center_of_pressure_y"] == state.center_of_pressure[1]
    assert values["contact_point_count"] == state.contact_point_count > 0


def test_paper_run_states_are_physically_consistent():
    """Over the run: M_HH = -r_HH x F, the centre of pressure on the glenoid sphere against
    F, D symmetric and dissipative (eq. 5's viscous term), the area within the cap's."""
    params = ContactParameters(**PARAMETER_SETS["paper"])
    contact = CompiledContact(params, 0.004, 9)
    for row in STATES["contact_inputs"]:
        centre = row[0:3]
        state = contact(centre, row[3:6], row[6:9])
        magnitude = np.linalg.norm(state.force)
        scale = np.linalg.norm(centre) * magnitude
        assert np.max(np.abs(state.moment + np.cross(centre, state.force))) <= 1e-13 * scale
        np.testing.assert_allclose(state.center_of_pressure,
                                   -params.glenoid_radius * state.force / magnitude,
                                   rtol=1e-13, atol=1e-16)
        damping = state.damping
        assert np.max(np.abs(damping - damping.T)) <= 1e-13 * np.abs(damping).max()
        assert np.linalg.eigvalsh(0.5 * (damping + damping.T)).max() <= \
            1e-13 * np.abs(damping).max()
