"""Writes the motion tables of this folder (run: python scenarios/motions/make_tables.py).

paper_abduction_100hz.sto: the paper's profile (Sarshari et al. 2017 §2.4; scenarios/
abduction_6dof.yaml: 150 deg of thoracohumeral elevation in 7.2 s after 0.5 s of rest)
sampled at 100 Hz over 0-7.7 s, elevation only: the plane and the axial rotation come from
the MotionProfile parameters (elevation_plane, axial_rotation_per_elevation), as for the
analytic source.
"""
from pathlib import Path

import numpy as np

from components.common.shoulder import DEGREE, INMAN, AbductionProfile
from components.motion_profile.table_file import write_opensim_table

FOLDER = Path(__file__).resolve().parent
PAPER = AbductionProfile(150.0 * DEGREE, 7.2, INMAN, 0.5)
RATE, STOP = 100.0, 7.7


def paper_abduction(path=FOLDER / "paper_abduction_100hz.sto") -> Path:
    time = np.round(np.arange(0.0, STOP + 0.5 / RATE, 1.0 / RATE), 12)
    return write_opensim_table(path, time, {"elevation": [PAPER.elevation(t)[0] for t in time]},
                               name="paper_abduction_100hz")


if __name__ == "__main__":
    print(paper_abduction())
