"""`hht press`: drive the built CartilageContact FMU through a quasi-static straight push.

The smallest end-to-end job: build the FMU, instantiate it through fmpy, push the humeral
head into the fossa along -z_J and print what the FMU reports (paper eq. 5).
"""
from __future__ import annotations

from orchestrator.build import ensure_built
from orchestrator.instance import FmuInstance

COLUMNS = ("depth_mm", "force_N", "area_cm2", "peak_MPa", "strain_%", "samples")


def press_table(max_depth_mm: float, steps: int, out) -> None:
    fmu = ensure_built("CartilageContact")
    contact = FmuInstance(fmu, "contact")
    contact.initialize()
    seated = -(contact.get("glenoid_radius") - contact.get("humeral_head_radius"))
    print(" ".join(f"{c:>9s}" for c in COLUMNS), file=out)
    for k in range(steps + 1):
        depth = max_depth_mm * 1e-3 * k / steps
        contact.set({"head_position_z": seated - depth})
        contact.fmu.doStep(float(k), 1.0)
        row = (depth * 1e3, contact.get("contact_force_z"), contact.get("contact_area") * 1e4,
               contact.get("peak_pressure") * 1e-6, contact.get("peak_strain") * 100,
               contact.get("contact_point_count"))
        print(" ".join(f"{v:9.3f}" if isinstance(v, float) else f"{v:9d}" for v in row),
              file=out)
    contact.close()
