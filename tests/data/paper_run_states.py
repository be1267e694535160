"""Write paper_run_states.npz: logged states of the paper run, the compiled kernels' test inputs.

    hht run scenarios/abduction_6dof.yaml --out run.mcap
    python -m tests.data.paper_run_states run.mcap

Keeps every 5th logged step (309 of 1541) of the contact's, the arm's and the controller's
inputs and the arm's outputs, with the variable names; the run is the numpy version's
(commit 5202086), so the states are real ones the kernels must reproduce.
"""
import sys
from pathlib import Path

import numpy as np

from orchestrator.mcap_log import read_log

TOPICS = ("/contact/inputs", "/arm/inputs", "/arm/outputs", "/controller/inputs")
EVERY = 5


def main(log_path):
    log = read_log(log_path)
    arrays = {}
    for topic in TOPICS:
        times, series = log.series(topic)
        key = topic.strip("/").replace("/", "_")
        arrays[f"{key}_names"] = np.array(list(series))
        arrays[key] = np.array(list(series.values())).T[::EVERY]
        arrays["time"] = np.array(times)[::EVERY]
    np.savez_compressed(Path(__file__).with_suffix(".npz"), **arrays)


if __name__ == "__main__":
    main(sys.argv[1])
