"""Extent of the glenoid fossa (DESIGN §2): no rim, or an elliptical rim.

The cartilage covers the half of the glenoid sphere that faces the head (z_J < 0). With a
rim, it covers only the glenoid points whose projection on the x_J-y_J plane lies inside the
ellipse of half axes (anterior, superior); the cartilage thins to nothing over
`rim_transition_width` inside the rim (a C1 ramp), so the contact force stays continuous and
its Jacobian stays exact when the patch crosses the rim. Half axes from the EPFL VHP
stability cone (ConeDimensions 11.9 x 15.6 mm, see data/SOURCES in the project data file).
"""
from __future__ import annotations

import numpy as np

from .pressure import smooth_step


def cartilage_coverage(normals, glenoid_radius, half_axis_anterior, half_axis_superior,
                       transition_width):
    """Fraction of cartilage present along each outward glenoid normal n (3, N).

    Returns (coverage (N,), d coverage / d n (3, N)), or (coverage, None) without a rim,
    where the coverage of the hemisphere z_J < 0 is full and its gradient zero.
    """
    facing = normals[2] < 0.0
    if half_axis_anterior <= 0.0 or half_axis_superior <= 0.0:
        return facing.astype(float), None
    scaled_x = glenoid_radius * normals[0] / half_axis_anterior
    scaled_y = glenoid_radius * normals[1] / half_axis_superior
    rim_radius = np.sqrt(scaled_x ** 2 + scaled_y ** 2)          # 1 on the rim
    width = transition_width / min(half_axis_anterior, half_axis_superior)
    ramp, ramp_slope = smooth_step((1.0 - rim_radius) / width)
    coverage = np.where(facing, ramp, 0.0)
    safe_radius = np.where(rim_radius > 0.0, rim_radius, 1.0)
    slope = np.where(facing, -ramp_slope / width / safe_radius, 0.0)
    gradient = np.zeros_like(normals)
    gradient[0] = slope * scaled_x * glenoid_radius / half_axis_anterior
    gradient[1] = slope * scaled_y * glenoid_radius / half_axis_superior
    return coverage, gradient


def inside_fossa(direction, glenoid_radius, half_axis_anterior, half_axis_superior):
    """True when the glenoid point along unit `direction` is cartilage-covered (rim inclusive)."""
    if direction[2] >= 0.0:
        return False
    if half_axis_anterior <= 0.0 or half_axis_superior <= 0.0:
        return True
    return ((glenoid_radius * direction[0] / half_axis_anterior) ** 2
            + (glenoid_radius * direction[1] / half_axis_superior) ** 2) <= 1.0
