"""Write controller_samples.npz: the controller's samples of the paper run before the motion
became an FMU of its own, the oracle of tests/test_motion_wiring.py.

    hht run scenarios/abduction_6dof.yaml --out run.mcap        # at commit dba74c0
    python -m tests.data.controller_samples run.mcap

Keeps every logged step from the start to 3 s (601 samples: the arm at rest, then the
abduction through the Inman rhythm's rounded corner at 30 deg, t = 2.7 s) of the
controller's inputs (the arm state and the contact wrench it sampled) and of its outputs
(the held sample: muscle forces and the desired GH angles it computed itself from its own
copy of the profile), with the variable names.
"""
import sys
from pathlib import Path

import numpy as np

from orchestrator.mcap_log import read_log

UNTIL = 3.0            # s
OUTPUTS = ("force_", "desired_gh_angle_")


def main(log_path):
    log = read_log(log_path)
    times, inputs = log.series("/controller/inputs")
    _, outputs = log.series("/controller/outputs")
    kept = np.array(times) <= UNTIL + 1e-9
    outputs = {name: values for name, values in outputs.items() if name.startswith(OUTPUTS)}
    np.savez_compressed(
        Path(__file__).with_suffix(".npz"), time=np.array(times)[kept],
        inputs_names=np.array(list(inputs)), inputs=np.array(list(inputs.values())).T[kept],
        outputs_names=np.array(list(outputs)), outputs=np.array(list(outputs.values())).T[kept])


if __name__ == "__main__":
    main(sys.argv[1])
