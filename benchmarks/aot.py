"""The ahead-of-time route for the kernels, measured on the contact's (numba.pycc; not used
by the FMUs): start-up to the first result and us per call, JIT from the warm cache
against an extension module compiled ahead of time, in fresh processes, and whether the
outputs are the same bits over the logged states of the paper run.

pycc is deprecated in numba but still ships (0.68); it needs a C compiler when building
(not when running), and the module is bound to this CPython version and platform. The
exported signatures are those the JIT dispatchers compiled for when exercised (no
signature is written in the kernels). Without a compiler it says so and stops.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPOSITORY = Path(__file__).resolve().parent.parent
STATES = REPOSITORY / "tests" / "data" / "paper_run_states.npz"
MODULE = "contact_kernels_aot"

PROBE = '''
import hashlib, json, os, sys, time
start = time.perf_counter()
repository, folder, mode = sys.argv[1:4]
sys.path[:0] = [repository, folder]
if mode == "aot":
    os.environ["HHT_NO_JIT"] = "1"                # kernels.py imports no numba
import numpy as np
from components.cartilage_contact import kernels
from components.cartilage_contact.contact import ContactParameters
if mode == "aot":
    import {module} as compiled_ahead
    kernels.evaluate = compiled_ahead.evaluate
    kernels.pressure_grid = compiled_ahead.pressure_grid
contact = kernels.CompiledContact(ContactParameters(aggregate_modulus=2.0e6,
                                                    damping_coefficient=5.0e6), 0.004, 9)
rows, first, values = np.load(sys.argv[4])["contact_inputs"], None, []
for row in rows:
    state = contact(row[0:3], row[3:6], row[6:9])
    grid = contact.grid(row[0:3], row[3:6], row[6:9])
    first = first or time.perf_counter() - start
    values.append(np.concatenate([state.force, state.moment, state.stiffness.ravel(),
                                  state.damping.ravel(), grid.ravel()]).tobytes())
clock = time.perf_counter()
for row in rows:
    contact(row[0:3], row[3:6], row[6:9]), contact.grid(row[0:3], row[3:6], row[6:9])
print(json.dumps({{"first": first, "per_call": (time.perf_counter() - clock) / len(rows) * 1e6,
                  "numba": "numba" in sys.modules,
                  "digest": hashlib.sha256(b"".join(values)).hexdigest()}}))
'''


def compile_ahead(folder: Path) -> float:
    """Build MODULE into `folder` from the contact kernels' JIT signatures; seconds."""
    from numba.core.registry import CPUDispatcher
    from numba.pycc import CC

    from components.cartilage_contact import kernels
    from components.cartilage_contact.contact import ContactParameters
    contact = kernels.CompiledContact(ContactParameters(), 0.004, 9)
    row = np.load(STATES)["contact_inputs"][200]
    contact(row[0:3], row[3:6], row[6:9]), contact.grid(row[0:3], row[3:6], row[6:9])
    module = CC(MODULE)
    module.output_dir, module.verbose = str(folder), False
    for name in ("evaluate", "pressure_grid"):
        dispatcher = getattr(kernels, name)
        assert isinstance(dispatcher, CPUDispatcher)
        (arguments, result), = dispatcher.overloads.items()
        module.export(name, result.signature.return_type(*arguments))(dispatcher.py_func)
    start = time.perf_counter()
    module.compile()
    return time.perf_counter() - start


def probe(folder: Path, mode: str) -> dict:
    output = subprocess.run([sys.executable, "-c", PROBE.format(module=MODULE),
                             str(REPOSITORY), str(folder), mode, str(STATES)],
                            env={k: v for k, v in os.environ.items() if k != "HHT_NO_JIT"},
                            capture_output=True, text=True, check=True).stdout
    return json.loads(output.strip().splitlines()[-1])


def main():
    with tempfile.TemporaryDirectory(prefix="hht_aot_") as folder:
        folder = Path(folder)
        try:
            seconds = compile_ahead(folder)
        except Exception as error:  # noqa: BLE001 - no compiler, no pycc: say so
            print(f"AOT route not available here: {type(error).__name__}: {error}")
            return
        probe(folder, "jit")                                    # the JIT cache warm
        runs = {"jit": [], "aot": []}
        for _ in range(3):
            for mode in runs:
                runs[mode].append(probe(folder, mode))
        print(f"pycc build of the 2 contact kernels: {seconds:.1f} s")
        for mode, found in runs.items():
            first = sorted(run["first"] for run in found)[1]
            per_call = sorted(run["per_call"] for run in found)[1]
            print(f"{mode}: first result {first:.3f} s after start (median of 3), "
                  f"{per_call:.1f} us per wrench + grid, numba imported: {found[0]['numba']}")
        same = len({run["digest"] for found in runs.values() for run in found}) == 1
        print(f"outputs over {len(np.load(STATES)['contact_inputs'])} logged states: "
              f"{'the same bits' if same else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
