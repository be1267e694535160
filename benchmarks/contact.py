"""Contact force + Jacobians (the eq. 5 kernel): cost per evaluation and quadrature error at
the default, 2x and 4x cap resolution, against a converged 64-ring evaluation."""
from __future__ import annotations

import numpy as np

from components.cartilage_contact.contact import AZIMUTHS_PER_RING, ContactParameters
from components.cartilage_contact.kernels import CompiledContact

from .common import microseconds_per_call


def main():
    default = ContactParameters()
    centre = np.array([0.3e-3, -0.2e-3, -(0.002 + 1.0e-3)])
    velocity, omega = np.array([1e-3, 0.0, -1e-3]), np.array([0.2, 0.6, 0.1])
    converged = CompiledContact(ContactParameters(surface_resolution=64))(centre, velocity,
                                                                         omega).force
    print("contact force + Jacobians (one evaluation; head 1.0 mm into the fossa, moving)")
    print(f"{'cap quadrature':22s} {'samples':>8s} {'us/eval':>9s} {'|F - F_conv|/|F|':>17s}")
    for label, factor in (("default", 1), ("2x resolution", 2), ("4x resolution", 4)):
        rings = factor * default.surface_resolution
        contact = CompiledContact(ContactParameters(surface_resolution=rings))
        cost = microseconds_per_call(lambda: contact.evaluate(centre, velocity, omega))
        force = contact(centre, velocity, omega).force
        error = np.linalg.norm(force - converged) / np.linalg.norm(converged)
        print(f"{label:22s} {AZIMUTHS_PER_RING * rings ** 2:8d} {cost:9.1f} {error:17.2e}")
    contact = CompiledContact(default, 0.004, 9)
    cost = microseconds_per_call(lambda: contact.grid(centre, velocity, omega))
    print(f"pressure grid (81 points): {cost:.1f} us")


if __name__ == "__main__":
    main()
