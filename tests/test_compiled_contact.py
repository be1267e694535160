"""Compiled contact kernels (components/cartilage_contact/kernels.py) against the numpy
reference (`evaluate_contact`, `PressureGrid`, eq. 5) over states of the paper run.

Tolerance: 1e-12 of each quantity's scale, the largest magnitude of its components (the
kernel sums the samples in another order than BLAS does; the differences seen are ~5e-14).
The moment M = -r_HH x F nearly cancels (F is almost radial), so its scale is |r_HH| |F|.
"""
from pathlib import Path

import numpy as np
import pytest

from components.cartilage_contact.contact import (ContactParameters, PressureGrid,
                                                  evaluate_contact)
from components.cartilage_contact.kernels import CompiledContact

STATES = np.load(Path(__file__).parent / "data" / "paper_run_states.npz")
PAPER = ContactParameters(aggregate_modulus=2.0e6, damping_coefficient=5.0e6)
RIMMED = ContactParameters(rim_half_axis_superior=0.0156, rim_half_axis_anterior=0.0119,
                           surface_resolution=9)
FIELDS = ("force", "stiffness", "damping", "contact_area", "peak_pressure", "peak_strain",
          "center_of_pressure")


def run_states():
    rows = STATES["contact_inputs"]
    return rows[:, 0:3], rows[:, 3:6], rows[:, 6:9]


def assert_same(reference, compiled):
    for name in FIELDS:
        expected, actual = np.asarray(getattr(reference, name)), np.asarray(getattr(compiled,
                                                                                     name))
        scale = np.max(np.abs(expected))
        assert np.max(np.abs(actual - expected)) <= 1e-12 * scale, name
    moment_scale = np.linalg.norm(reference.force) * 0.003
    assert np.max(np.abs(compiled.moment - reference.moment)) <= 1e-12 * moment_scale
    assert compiled.contact_point_count == reference.contact_point_count
    assert compiled.overcompressed == reference.overcompressed
    assert compiled.outside_fossa == reference.outside_fossa


@pytest.mark.parametrize("params", [PAPER, RIMMED], ids=["paper", "rim"])
def test_compiled_contact_equals_the_numpy_reference_over_the_paper_run(params):
    compiled = CompiledContact(params, 0.004, 9)
    reference_grid = PressureGrid(params, 0.004, 9)
    loaded = 0
    for position, velocity, omega in zip(*run_states()):
        reference = evaluate_contact(params, position, velocity, omega)
        loaded += reference.contact_point_count > 0
        assert_same(reference, compiled(position, velocity, omega))
        expected = reference_grid(position, velocity, omega)
        assert np.max(np.abs(compiled.grid(position, velocity, omega) - expected)) <= \
            1e-12 * np.max(np.abs(expected))
    assert loaded == len(STATES["time"])            # every state of the run is in contact


def test_compiled_contact_off_the_run_no_contact_overcompression_and_rim():
    compiled = CompiledContact(RIMMED, 0.004, 9)
    zero = np.zeros(3)
    seat = -(RIMMED.glenoid_radius - RIMMED.humeral_head_radius)
    rim = np.array([0.7 * 0.0119 / 0.032, 0.7 * 0.0156 / 0.032, 0.0])
    rim[2] = -np.sqrt(1.0 - rim @ rim)                 # the deepest point 1 % inside the rim
    cases = [(np.array([0.0, 0.0, seat]), zero, zero),                      # touching only
             (np.array([0.0, 0.0, seat + 0.5e-3]), zero, zero),             # lifted off
             (np.array([0.0, 0.0, seat - 3.2e-3]), zero, zero),             # u > 0.8 b
             (rim * (-seat + 0.5e-3), np.array([0.01, 0, 0]),             # across the rim
              np.array([0.3, -0.2, 0.5])),
             (np.array([0.0, 0.0, 0.0025]), zero, zero)]                    # beyond the equator
    for position, velocity, omega in cases:
        assert_same(evaluate_contact(RIMMED, position, velocity, omega),
                    compiled(position, velocity, omega))
    assert compiled(*cases[2]).overcompressed and compiled(*cases[1]).contact_point_count == 0
    across = evaluate_contact(RIMMED, *cases[3])
    full = evaluate_contact(ContactParameters(surface_resolution=9), *cases[3])
    assert 0.0 < across.contact_area < 0.9 * full.contact_area and not across.outside_fossa
