"""Cartilage pressure law: log-law elastic foundation with viscous damping (paper eq. 5).

Pure functions on numpy arrays, SI units. The paper (after Blankevoort et al. 1991 and
Guess et al. 2013) writes, per surface element of the humeral head,

    p = -s ln(1 - u/b) + c du/dt      for u > 0,   p = 0 otherwise,

with s the aggregate modulus [Pa], b the combined cartilage thickness [m], c the damping
coefficient [Pa s/m] and u the penetration [m]. Three corrections of DESIGN §2 are applied:

* the damping opposes the penetration rate (it adds pressure while u increases),
* the damping is switched on by a C1 continuous Heaviside over the first `onset_depth`
  of penetration (the log law itself starts at zero pressure), and the total pressure is
  clamped at zero (no adhesion),
* beyond the strain limit eps_L the log law is continued C1-linearly, so that u -> b
  stays finite; the caller flags that region as over-compressed.
"""
from __future__ import annotations

import numpy as np


def smooth_step(x):
    """C1 continuous Heaviside: 0 for x <= 0, 3x^2 - 2x^3 on [0, 1], 1 for x >= 1.

    Returns (value, slope d value / dx).
    """
    t = np.minimum(np.maximum(x, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)


def elastic_pressure(penetration, aggregate_modulus, cartilage_thickness, strain_limit):
    """Elastic part of eq. 5, -s ln(1 - u/b), continued C1-linearly past `strain_limit`.

    Returns (pressure [Pa], d pressure / d penetration [Pa/m]); both zero for u <= 0.
    """
    strain = np.maximum(penetration, 0.0) / cartilage_thickness
    capped = np.minimum(strain, strain_limit)
    slope_per_strain = aggregate_modulus / (1.0 - capped)
    pressure = -aggregate_modulus * np.log1p(-capped) + slope_per_strain * (strain - capped)
    slope = np.where(penetration > 0.0, slope_per_strain / cartilage_thickness, 0.0)
    return pressure, slope


def contact_pressure(penetration, penetration_rate, aggregate_modulus, cartilage_thickness,
                     damping_coefficient, onset_depth, strain_limit):
    """Total pressure of eq. 5 with the sign-corrected, smoothly switched damping.

    Returns (pressure, dp/du, dp/du_dot), pressure clamped at >= 0; both derivatives are
    zero where the clamp is active.
    """
    p_el, dp_el = elastic_pressure(penetration, aggregate_modulus, cartilage_thickness,
                                   strain_limit)
    onset, onset_slope = smooth_step(penetration / onset_depth)
    viscous = damping_coefficient * penetration_rate
    pressure = p_el + viscous * onset
    loaded = pressure > 0.0
    dp_du = np.where(loaded, dp_el + viscous * onset_slope / onset_depth, 0.0)
    dp_drate = np.where(loaded, damping_coefficient * onset, 0.0)
    return np.where(loaded, pressure, 0.0), dp_du, dp_drate
