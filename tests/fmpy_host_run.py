"""Run FMUs alone in fmpy's simulate_fmu, as a user of a bare host would; a helper script
(not a test) run by tests/test_bare_host.py in a venv with fmpy only and in the project's.

usage: python fmpy_host_run.py STOP_TIME OUT.json FMU...
Writes {FMU name: {"outputs": {name: [values]}} or {"error": text}}; the FMUs' log
messages at fmpy's default log level go to stdout (fmpy's own printLogMessage).
"""
import json
import sys
from pathlib import Path

from fmpy import simulate_fmu


def main(stop_time, out, *fmus):
    results = {}
    for fmu in fmus:
        name = Path(fmu).stem
        try:
            result = simulate_fmu(fmu, stop_time=float(stop_time))
        except Exception as error:  # noqa: BLE001 - reported to the test
            results[name] = {"error": str(error)}
        else:
            results[name] = {"outputs": {column: result[column].tolist()
                                         for column in result.dtype.names}}
        print(f"--- {name} done", flush=True)
    Path(out).write_text(json.dumps(results))


if __name__ == "__main__":
    main(*sys.argv[1:])
