"""Writes the synthetic motion tables of the scenarios beyond the paper's abduction (run:
python scenarios/motions/make_motions.py).

SYNTHETIC, NOT MEASURED: each table is a minimum-jerk profile (Flash & Hogan 1985: the
quintic 10 tau^3 - 15 tau^4 + 6 tau^5, zero velocity and acceleration at both ends, the
shape of the paper's own profile) of thoracohumeral angles (ISB Y-X-Y: plane of elevation,
elevation, axial rotation, Wu et al. 2005) sampled at 100 Hz into an OpenSim storage file,
in degrees. They stand in for measured kinematics of activities of daily living, which a
researcher would drop in the same format. Every motion rests 0.5 s with the arm hanging,
moves for 4 s and holds 0.5 s (5 s in all):

* flexion_sagittal_100hz.sto: forward flexion to 120 deg in the sagittal plane (plane of
  elevation 90 deg); no axial column: the GH axial rotation is the scenario's
  axial_rotation_per_elevation x HT;
* abduction_frontal_100hz.sto: abduction to 120 deg in the frontal plane (plane 0);
  axial rotation as above;
* abduction_external_rotation_100hz.sto: a reach in the frontal plane to 90 deg of
  elevation with 60 deg of external rotation (the "ABER" direction), the axial column from
  the hanging arm's own value (its GH theta_3 = 0, the arm's start) down by 60 deg.
"""
from pathlib import Path

import numpy as np

from components.common.motion import HANGING_GH_ANGLES
from components.common.shoulder import DEGREE, shoulder_geometry
from components.motion_profile.table_file import write_opensim_table
from components.motion_profile.thoracohumeral import gh_axial_rotation, isb_humerus_in_thorax

FOLDER = Path(__file__).resolve().parent
RATE, REST, DURATION, STOP = 100.0, 0.5, 4.0, 5.0          # Hz, s, s, s


def minimum_jerk(time):
    """0 -> 1 over [REST, REST + DURATION], held outside."""
    tau = np.clip((time - REST) / DURATION, 0.0, 1.0)
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)


def hanging_axial_rotation() -> float:
    """The ISB axial rotation [rad] of the hanging arm in the frontal plane whose GH theta_3
    is 0 (at zero elevation the axial rotation turns the humerus about the vertical shaft,
    so theta_3 is linear in it with slope +-1)."""
    geometry = shoulder_geometry(0.032, 0.030)

    def theta_3(axial):
        return gh_axial_rotation(geometry, isb_humerus_in_thorax(0.0, 0.0, axial), 0.0,
                                 *HANGING_GH_ANGLES[:2])
    slope = theta_3(1e-3) - theta_3(0.0)
    return -theta_3(0.0) / (slope / 1e-3)


def write_motions(folder=FOLDER) -> list:
    """The tables into `folder`; their paths."""
    time = np.round(np.arange(0.0, STOP + 0.5 / RATE, 1.0 / RATE), 12)
    shape = minimum_jerk(time)
    start = hanging_axial_rotation()
    tables = {
        "flexion_sagittal_100hz": {"elevation": 120.0 * DEGREE * shape,
                                   "plane_of_elevation": np.full(time.size, 90.0 * DEGREE)},
        "abduction_frontal_100hz": {"elevation": 120.0 * DEGREE * shape,
                                    "plane_of_elevation": np.zeros(time.size)},
        "abduction_external_rotation_100hz": {
            "elevation": 90.0 * DEGREE * shape, "plane_of_elevation": np.zeros(time.size),
            "axial_rotation": start - 60.0 * DEGREE * shape},
    }
    return [write_opensim_table(Path(folder) / f"{name}.sto", time, columns,
                                name=f"{name} (synthetic minimum-jerk profile, not measured)")
            for name, columns in tables.items()]


if __name__ == "__main__":
    for path in write_motions():
        print(path)
