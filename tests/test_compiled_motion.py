"""The MotionProfile's compiled paper sample (components/motion_profile/kernels.py) against
its readable reference `paper.PaperMotion` (eq. 12's q_rd by `common.motion.DesiredMotion`,
beta's derivatives by `derivatives`): every output to <= 1e-12 of its scale over the run on
a dense time grid (rest, the motion, its end, beyond) for the paper scenario and other
parameters, the same bits where numpy's BLAS sums 3 x 3 products as the kernel does, and
the reference's error where theta_2 cannot reach an elevation."""
import dataclasses
import math

import numpy as np
import pytest

from components.common.motion import (DATA_SCAPULAR_PLANE, TERRIER_SCAPULAR_PLANE,
                                      THORAX_SCAPULAR_PLANE)
from components.common.shoulder import (DE_GROOT_BRAND, DEGREE, INMAN, AbductionProfile,
                                        rotation_y, shoulder_geometry)
from components.motion_profile import kernels
from components.motion_profile.fmu import VARIABLES
from components.motion_profile.paper import PaperMotion
from components.motion_profile.sample import OUTPUT_NAMES

GEOMETRY = shoulder_geometry(0.032, 0.030)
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
    dense = np.linspace(0.0, stop, 1201)
    engine = np.round(np.arange(0.0, stop, 0.005) * 1e9) / 1e9
    return np.concatenate([dense, engine[::3], [start, start + duration]])


def reference_values(motion, times):
    return np.array([[outputs[name] for name in OUTPUT_NAMES]
                     for outputs in (motion(t).outputs() for t in times)])


def compiled_values(motion, times):
    compiled = kernels.CompiledPaperMotion(motion)
    return np.array([compiled.values(t) for t in times])


@pytest.fixture(scope="module")
def samples():
    """{case: (times, reference outputs, compiled outputs)}."""
    result = {}
    for name, case in CASES.items():
        motion, times = paper_motion(*case), run_times(case[1], case[3])
        result[name] = times, reference_values(motion, times), compiled_values(motion, times)
    return result


def numpy_sums_as_the_kernel():
    """Does numpy's BLAS sum 3 x 3 products in the kernel's fused orders (`blas_dot` for
    matrix @ matrix and matrix.T @ vector, `gemv_dot` for C-ordered matrix @ vector)?"""
    rng = np.random.default_rng(20)
    blas, gemv = kernels.blas_dot.py_func, kernels.gemv_dot.py_func
    for _ in range(50):
        a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        v = b[:, 2]                                   # strided, as R_SH0 z is
        if not ((a @ b)[1, 2] == blas(*a[1], *b[:, 2]) and (a.T @ v)[0] == blas(*a[:, 0], *v)
                and (a @ v)[2] == gemv(*a[2], *v)):
            return False
    return True


def tolerances() -> np.ndarray:
    """Relative tolerance per output: 1e-12. Where numpy's BLAS sums otherwise, the
    reference itself moves by its rounding, which the 5-point stencil (h = 1e-3 rad)
    multiplies by ~1/h in the rates and ~1/h^2 in the accelerations (2e-12 and 4e-9 of
    their scales, measured with the kernel in another fused order): there 1e-11 and 1e-8."""
    result = np.full(len(OUTPUT_NAMES), 1e-12)
    if not numpy_sums_as_the_kernel():
        result[kernels.RATES:kernels.RATES + 3] = 1e-11
        result[kernels.ACCELERATIONS:kernels.ACCELERATIONS + 3] = 1e-8
    return result


@pytest.mark.parametrize("case", list(CASES))
def test_every_output_is_the_reference_to_1e_12_of_its_scale(samples, case):
    """|compiled - reference| <= 1e-12 max|reference| per output over the run (`tolerances`;
    an output that is 0 throughout, e.g. beta of a fixed scapula, is exactly 0)."""
    _, want, got = samples[case]
    assert_close(got, want)


def assert_close(got, want):
    """Each output (column) within its tolerance of its largest reference value."""
    scale = np.abs(want).max(axis=0)
    for k, (name, tolerance) in enumerate(zip(OUTPUT_NAMES, tolerances())):
        if scale[k] == 0.0:
            assert np.all(got[:, k] == 0.0), name
        else:
            assert np.max(np.abs(got[:, k] - want[:, k])) <= tolerance * scale[k], name


def test_the_same_bits_where_numpy_sums_as_the_kernel(samples):
    """Where numpy's 3 x 3 products are the fused sums `kernels` repeats (OpenBLAS on
    x86-64 with FMA), every output of every case is the reference's bits."""
    if not numpy_sums_as_the_kernel():
        pytest.skip("numpy's BLAS sums 3 x 3 products in another order here")
    for case, (_, want, got) in samples.items():
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), case


def test_the_plain_python_kernel_gives_the_compiled_bits():
    """`paper_sample.py_func` (what HHT_NO_JIT=1 runs, fused multiply-adds by exact
    fractions) = the compiled kernel, at rest, during the motion and after it."""
    motion = paper_motion(*CASES["paper scenario"])
    model = kernels.pack(motion)
    for t in (0.0, 0.5, 0.5025, 1.9, 4.1, 7.7, 9.0):
        compiled, unreachable = kernels.paper_sample(model, t)
        plain, plain_unreachable = kernels.paper_sample.py_func(model, t)
        assert np.array_equal(compiled.view(np.int64), plain.view(np.int64)), t
        assert math.isnan(unreachable) and math.isnan(plain_unreachable)


def test_an_elevation_theta_2_cannot_reach_is_the_reference_error():
    """A humerus whose rest shaft lies near x_S (R_SH0 = R_y(1.45): theta_2 turns it over a
    cone of half-angle 7 deg about x_S) cannot follow every elevation: the compiled
    sample raises the reference's ValueError, naming the same elevation, at the same
    times, and agrees with it elsewhere."""
    geometry = dataclasses.replace(GEOMETRY, humerus_rest_in_scapula=rotation_y(1.45))
    motion = paper_motion(150.0, 2.0, INMAN, 0.0, 0.0, THORAX_SCAPULAR_PLANE, True, geometry)
    compiled = kernels.CompiledPaperMotion(motion)
    reached, failures = [], 0
    for t in np.linspace(0.0, 2.5, 251):
        try:
            reached.append((reference_values(motion, [t])[0], compiled.values(t)))
        except ValueError as error:
            failures += 1
            with pytest.raises(ValueError) as raised:
                compiled.values(t)
            assert str(raised.value) == str(error) and "out of reach of theta_2" in str(error)
    assert 0 < failures < 251
    want, got = (np.array(column) for column in zip(*reached))
    assert_close(got, want)


def test_remainder_is_cpythons():
    """`kernels.remainder` = math.remainder by 2 pi, half-way cases included."""
    y = kernels.TWO_PI
    rng = np.random.default_rng(3)
    values = [*rng.uniform(-20.0, 20.0, 2000), *(k * 0.5 * y for k in range(-7, 8)),
              0.0, -0.0, math.pi, -math.pi]
    got = [kernels.remainder(x, y) for x in values]
    want = [math.remainder(x, y) for x in values]
    assert np.array_equal(np.array(got).view(np.int64), np.array(want).view(np.int64))


def test_the_outputs_are_named_in_the_fmus_order():
    """The kernel's output order (sample.OUTPUT_NAMES) is the FMU's, and its outputs by
    name are the reference MotionSample's names."""
    assert list(OUTPUT_NAMES) == [v.name for v in VARIABLES if v.causality == "output"]
    motion = paper_motion(*CASES["paper scenario"])
    assert (list(kernels.CompiledPaperMotion(motion).outputs(2.0))
            == sorted(motion(2.0).outputs(), key=OUTPUT_NAMES.index))
