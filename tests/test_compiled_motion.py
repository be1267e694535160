"""The MotionProfile's compiled sample (components/motion_profile/kernels.paper_sample, the
formulas of common.motion and common.shoulder compiled into one kernel) against the same
code run as plain Python (HHT_NO_JIT=1, in a subprocess): every output within 1e-13 of its
largest value over the run on a dense time grid (rest, the motion, its end, beyond), for the
paper scenario and other parameters; the error where theta_2 cannot reach an elevation; the
outputs in the FMU's order. The formulas themselves are tested against independent oracles
in tests/test_motion.py (hyper-dual forward kinematics) and tests/test_shoulder.py."""
import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from components.common.motion import (DATA_SCAPULAR_PLANE, TERRIER_SCAPULAR_PLANE,
                                      THORAX_SCAPULAR_PLANE)
from components.common.shoulder import (DE_GROOT_BRAND, DEGREE, INMAN, AbductionProfile,
                                        rotation_y, shoulder_geometry)
from components.motion_profile.fmu import VARIABLES
from components.motion_profile.paper import PaperMotion
from components.motion_profile.sample import OUTPUT_NAMES

GEOMETRY = shoulder_geometry(0.032, 0.030)
ROOT = Path(__file__).resolve().parent.parent
# (final elevation deg, duration s, rhythm, start s, axial ratio, plane, scapula moves)
CASES = {
    "paper scenario": (150.0, 7.2, INMAN, 0.5, -0.2, THORAX_SCAPULAR_PLANE, True),
    "data-set plane, de Groot": (90.0, 7.2, DE_GROOT_BRAND, 0.0, 0.0, DATA_SCAPULAR_PLANE,
                                 True),
    "Terrier plane, fixed scapula": (90.0, 3.0, INMAN, 0.2, 0.3, TERRIER_SCAPULAR_PLANE,
                                     False),
    "thorax plane, de Groot, fast": (120.0, 1.5, DE_GROOT_BRAND, 1.0, 0.0,
                                     THORAX_SCAPULAR_PLANE, True),
}


def paper_motion(final_deg, duration, rhythm, start, ratio, plane, moves, geometry=GEOMETRY):
    profile = AbductionProfile(final_deg * DEGREE, duration, rhythm, start)
    return PaperMotion(geometry, profile, ratio, plane, moves)


def run_times(duration, start):
    """A dense grid from 0 to 1 s past the end, the motion's ends included, and the
    engine's 5-ms communication points (integer nanoseconds)."""
    stop = start + duration + 1.0
    dense = np.linspace(0.0, stop, 601)
    engine = np.round(np.arange(0.0, stop, 0.005) * 1e9) / 1e9
    return np.concatenate([dense, engine[::7], [start, start + duration]])


PLAIN_PYTHON = """
import json, sys
import numpy as np
from tests.test_compiled_motion import CASES, paper_motion, run_times
result = {}
for name, case in CASES.items():
    motion = paper_motion(*case)
    result[name] = [motion.values(t).tolist() for t in run_times(case[1], case[3])]
json.dump(result, sys.stdout)
"""


@pytest.fixture(scope="module")
def plain_python():
    """{case: outputs} of every case run with HHT_NO_JIT=1 (the kernels as plain Python)."""
    environment = {**os.environ, "HHT_NO_JIT": "1", "PYTHONPATH": str(ROOT)}
    output = subprocess.run([sys.executable, "-c", PLAIN_PYTHON], cwd=ROOT, env=environment,
                            capture_output=True, text=True, check=True).stdout
    return {name: np.array(values) for name, values in json.loads(output).items()}


def assert_close(got, want, tolerance):
    """Each output (column) within `tolerance` of its largest value (an output that is 0
    throughout, e.g. beta of a fixed scapula, is exactly 0)."""
    scale = np.abs(want).max(axis=0)
    for k, name in enumerate(OUTPUT_NAMES):
        if scale[k] == 0.0:
            assert np.all(got[:, k] == 0.0), name
        else:
            assert np.max(np.abs(got[:, k] - want[:, k])) <= tolerance * scale[k], name


@pytest.mark.parametrize("case", list(CASES))
def test_the_compiled_kernel_is_the_plain_python_code_to_1e_13(plain_python, case):
    """Same operations in the same order, so the same numbers but for the math library:
    numba's sin, cos, acos, atan2, exp and log1p may round otherwise than CPython's (1 ulp),
    which the jets carry into q''_rd with factors of order 10: 1e-13 of each output's
    largest value."""
    motion, times = paper_motion(*CASES[case]), run_times(CASES[case][1], CASES[case][3])
    assert_close(np.array([motion.values(t) for t in times]), plain_python[case], 1e-13)


def test_two_runs_give_the_same_bits():
    """Run-to-run identity on one machine: the paper scenario sampled twice."""
    motion = paper_motion(*CASES["paper scenario"])
    times = run_times(7.2, 0.5)
    first, second = (np.array([motion.values(t) for t in times]) for _ in range(2))
    assert np.array_equal(first.view(np.int64), second.view(np.int64))


def test_theta_1_stays_in_minus_pi_to_pi():
    """theta_1 is one atan2 (of the turn from the rotated rest shaft to the target), so it
    needs no wrapping: within [-pi, pi] over every case."""
    for case in CASES.values():
        motion = paper_motion(*case)
        assert all(-math.pi <= motion.values(t)[0] <= math.pi for t in run_times(case[1],
                                                                                  case[3]))


def test_an_elevation_theta_2_cannot_reach_is_a_value_error_naming_it():
    """A humerus whose rest shaft lies near x_S (R_SH0 = R_y(1.45): theta_2 turns it over a
    cone of half-angle 7 deg about x_S) cannot follow every elevation: the sample raises a
    ValueError naming the elevation (to 1e-14) exactly where the target shaft in S, R_TS(beta)^T
    (cos(HT) y_T - sin(HT) d) (numpy), has |y_S| above the cone's radius, and gives finite
    outputs elsewhere."""
    from components.common.motion import UP, elevation_direction
    geometry = dataclasses.replace(GEOMETRY, humerus_rest_in_scapula=rotation_y(1.45))
    motion = paper_motion(150.0, 2.0, INMAN, 0.0, 0.0, THORAX_SCAPULAR_PLANE, True, geometry)
    profile, direction = motion.profile, elevation_direction(geometry)
    rest = geometry.humerus_rest_in_scapula[:, 2]
    failures = 0
    for t in np.linspace(0.0, 2.5, 251):
        elevation, beta = profile.elevation(t)[0], profile.scapula(t)[0]
        target = geometry.scapula_orientation(beta).T @ (math.cos(elevation) * UP
                                                          - math.sin(elevation) * direction)
        if abs(target[1]) > math.hypot(rest[1], rest[2]):
            failures += 1
            with pytest.raises(ValueError) as raised:
                motion.values(t)
            words = str(raised.value).split()
            assert words[0] == "elevation" and " ".join(words[2:]) == ("rad is out of reach "
                                                                      "of theta_2")
            assert float(words[1]) == pytest.approx(elevation, rel=1e-14)
        else:
            assert np.all(np.isfinite(motion.values(t)))
    assert 0 < failures < 251


def test_the_outputs_are_named_in_the_fmus_order():
    """The kernel's output order (sample.OUTPUT_NAMES) is the FMU's, and its outputs by
    name are the MotionSample's."""
    assert list(OUTPUT_NAMES) == [v.name for v in VARIABLES if v.causality == "output"]
    motion = paper_motion(*CASES["paper scenario"])
    assert motion.outputs(2.0) == motion(2.0).outputs()
