"""The contact patch: where the humeral head sphere penetrates the glenoid sphere.

Paper §2.4 bounds the search for penetrating head points by the intersection of two quadric
surfaces (Wilf & Manor 1993). For two spheres that intersection is a circle, so the patch on
the head is the spherical cap of half-angle alpha_0 about e = r_HH / |r_HH|:

    |r_HH + r_h m| > r_g   <=>   m . e > cos(alpha_0) = (r_g^2 - r_h^2 - D^2) / (2 r_h D),

with D = |r_HH| and m the unit vector from the head centre to the head surface point.
The cap is sampled with Gauss-Legendre rings in alpha (on exactly [0, alpha_0], so the
quadrature error falls spectrally with resolution) and equally spaced points in the azimuth
beta. All vectors are in the joint frame J (origin at the glenoid sphere centre).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..common.vectors import cross


@dataclass(frozen=True)
class CapSamples:
    """Sample points of the penetrated head cap.

    directions: (3, N) unit vectors m from the head centre; weights: (N,) head-surface area
    of each sample [m^2] (sum = cap area). Column 0 is the cap's pole (the deepest point)
    with weight 0: it carries the peak values, not the integral.
    """

    directions: np.ndarray
    weights: np.ndarray


@lru_cache(maxsize=16)
def unit_rule(rings: int, azimuths: int):
    """Per-sample ring coordinate s in [0, 1] (alpha = alpha_0 s), azimuth cosine and sine,
    and unit weight (Gauss-Legendre in s times 2 pi / azimuths), ring-major (cached)."""
    nodes, weights = np.polynomial.legendre.leggauss(rings)
    beta = 2.0 * np.pi * (np.arange(azimuths) + 0.5) / azimuths
    return (np.repeat(0.5 * (nodes + 1.0), azimuths), np.tile(np.cos(beta), rings),
            np.tile(np.sin(beta), rings), np.repeat(np.pi * weights / azimuths, azimuths))


def cap_half_angle(head_distance, humeral_head_radius, glenoid_radius):
    """Half-angle alpha_0 [rad] of the penetrated cap; 0 when the head does not penetrate."""
    if head_distance <= 0.0:
        return 0.0
    cos_alpha = ((glenoid_radius ** 2 - humeral_head_radius ** 2 - head_distance ** 2)
                 / (2.0 * humeral_head_radius * head_distance))
    return math.acos(min(max(cos_alpha, -1.0), 1.0))


def orthonormal_frame(axis):
    """Two unit vectors completing unit `axis` to a right-handed orthonormal frame."""
    x, y, z = axis
    if abs(x) < 0.9:                       # first = axis x (1, 0, 0), normalised
        norm = math.sqrt(y * y + z * z)
        first = np.array([0.0, z / norm, -y / norm])
    else:                                  # first = axis x (0, 1, 0), normalised
        norm = math.sqrt(x * x + z * z)
        first = np.array([-z / norm, 0.0, x / norm])
    return first, cross(axis, first)


def sample_cap(axis, half_angle, humeral_head_radius, rings, azimuths) -> CapSamples:
    """Gauss(alpha) x uniform(beta) samples of the cap of `half_angle` about unit `axis`."""
    ring, cos_b, sin_b, unit_weight = unit_rule(rings, azimuths)
    alpha = half_angle * ring
    sin_a = np.sin(alpha)
    first, second = orthonormal_frame(axis)
    directions = np.empty((3, rings * azimuths + 1))
    directions[:, 0] = axis
    directions[:, 1:] = (np.outer(axis, np.cos(alpha))
                         + np.outer(first, sin_a * cos_b) + np.outer(second, sin_a * sin_b))
    weights = np.empty(rings * azimuths + 1)
    weights[0] = 0.0
    weights[1:] = (humeral_head_radius ** 2 * half_angle) * unit_weight * sin_a
    return CapSamples(directions, weights)
