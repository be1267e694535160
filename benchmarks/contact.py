"""Contact force + Jacobians: cap quadrature (default and 4x resolution) vs brute force.

Brute force: the same eq. 5 integrand summed over an equal-area (Fibonacci) sampling of the
whole humeral head, the way a mesh-based contact without the quadric search would do it.
"""
from __future__ import annotations

import math

import numpy as np

from components.cartilage_contact.contact import (AZIMUTHS_PER_RING, ContactParameters,
                                                  evaluate_contact, integrate_samples)
from components.cartilage_contact.patch import CapSamples

from .common import microseconds_per_call


def whole_head_samples(count: int, radius: float) -> CapSamples:
    index = np.arange(count) + 0.5
    polar = np.arccos(1.0 - 2.0 * index / count)
    azimuth = math.pi * (1.0 + 5 ** 0.5) * index
    directions = np.stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth),
                           np.cos(polar)])
    return CapSamples(directions, np.full(count, 4.0 * math.pi * radius ** 2 / count))


def main():
    default = ContactParameters()
    centre = np.array([0.3e-3, -0.2e-3, -(0.002 + 1.0e-3)])
    velocity, omega = np.array([1e-3, 0.0, -1e-3]), np.array([0.2, 0.6, 0.1])
    converged = evaluate_contact(ContactParameters(surface_resolution=64), centre, velocity,
                                 omega).force
    print("contact force + Jacobians (one evaluation; head 1.0 mm into the fossa, moving)")
    print(f"{'method':34s} {'samples':>8s} {'us/eval':>9s} {'|F - F_conv|/|F|':>17s}")
    rows = []
    for label, rings in (("cap quadrature, default", default.surface_resolution),
                         ("cap quadrature, 4x resolution", 4 * default.surface_resolution)):
        params = ContactParameters(surface_resolution=rings)
        cost = microseconds_per_call(lambda: evaluate_contact(params, centre, velocity, omega))
        force = evaluate_contact(params, centre, velocity, omega).force
        rows.append((label, AZIMUTHS_PER_RING * rings ** 2, cost, force))
    for count in (4000, 40000):
        samples = whole_head_samples(count, default.humeral_head_radius)
        cost = microseconds_per_call(
            lambda: integrate_samples(default, centre, velocity, omega, samples))
        force = integrate_samples(default, centre, velocity, omega, samples).force
        rows.append(("brute force, whole head", count, cost, force))
    for label, count, cost, force in rows:
        error = np.linalg.norm(force - converged) / np.linalg.norm(converged)
        print(f"{label:34s} {count:8d} {cost:9.1f} {error:17.2e}")
    base = rows[0][2]
    print("ratios to the default cap quadrature: "
          + ", ".join(f"{label.split(',')[0]} {count}: {cost / base:.1f}x"
                      for label, count, cost, _ in rows[1:]))


if __name__ == "__main__":
    main()
