"""The numerical tests again with OpenBLAS forced to another CPU kernel (OPENBLAS_CORETYPE),
so that an assumption that holds on this machine's BLAS only fails here, not on a user's.

numpy's and scipy's bundled OpenBLAS pick a kernel for the CPU at start-up (DYNAMIC_ARCH);
another CPU gets another kernel, which sums the same products in another order. The tests
marked `numerical` (tests/conftest.py: the physics, its kernels and their oracles) run in a
child pytest with the first of OTHER_KERNELS that this CPU can execute and does not pick
by itself, and with SkylakeX where the CPU has AVX-512 (it dies of an illegal instruction
elsewhere). threadpoolctl confirms the child's BLAS runs the forced kernel.
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy  # noqa: F401 - loads the BLAS libraries threadpoolctl reports
import pytest
import scipy.linalg  # noqa: F401
from threadpoolctl import threadpool_info

ROOT = Path(__file__).resolve().parents[1]
CHILD = "HHT_OTHER_BLAS_CHILD"
OTHER_KERNELS = (("Haswell", {"avx2", "fma"}), ("SandyBridge", {"avx"}))
ARCHITECTURE = ("import numpy, scipy.linalg, threadpoolctl; print(sorted({i.get('architecture')"
                " for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas'}))")


def cpu_flags() -> set:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    line = next((line for line in text.splitlines() if line.startswith("flags")), "")
    return set(line.partition(":")[2].split())


def native_kernels() -> set:
    return {info.get("architecture") for info in threadpool_info()
            if info["internal_api"] == "openblas"}


def kernels_to_force() -> list:
    flags, native = cpu_flags(), native_kernels()
    chosen = [next((name for name, needs in OTHER_KERNELS
                    if needs <= flags and name not in native), None)]
    if "avx512f" in flags and "SkylakeX" not in native:
        chosen.append("SkylakeX")
    return [name for name in chosen if name]


@pytest.mark.skipif(os.environ.get(CHILD) == "1", reason="inside the forced run")
@pytest.mark.parametrize("kernel", kernels_to_force() or [pytest.param(
    None, marks=pytest.mark.skip(reason="no other OpenBLAS kernel runs on this CPU"))])
def test_the_numerical_tests_pass_with_another_openblas_kernel(kernel):
    env = {**os.environ, "OPENBLAS_CORETYPE": kernel, CHILD: "1"}
    forced = subprocess.run([sys.executable, "-c", ARCHITECTURE], env=env, cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.strip()
    assert forced.lower() == str([kernel]).lower(), f"OPENBLAS_CORETYPE={kernel} gave {forced}"
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-m", "numerical",
                          "-p", "no:cacheprovider", "-x"], env=env, cwd=ROOT,
                         capture_output=True, text=True)
    summary = run.stdout.strip().splitlines()[-1:] or [""]
    assert run.returncode == 0, f"with OPENBLAS_CORETYPE={kernel}:\n" + run.stdout[-4000:]
    assert " passed" in summary[0], summary
