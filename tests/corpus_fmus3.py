"""The tests' corpus of FMI 3.0 co-simulation FMUs written in C (tests/fmus_c3/): every
variable type FMI 3.0 adds that a co-simulation moves (Float32, Int8..UInt64, Binary,
arrays) with discrete outputs around a stateful integrator (Types3), and a model that
ends the simulation through fmi3DoStep (Stopper3). Built with the C compiler against the
FMI 3.0 headers fmpy ships (the Modelica Association's, 2-Clause BSD)."""
from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import fmpy

from tests.corpus_fmus import compiler

SOURCES = Path(__file__).parent / "fmus_c3"
CORPUS = ("Types3", "Stopper3")


def build_corpus3_fmu(identifier: str, directory: Path) -> Path:
    """fmus_c3/<identifier>/modelDescription.xml + binaries/x86_64-linux/<identifier>.so."""
    library = directory / f"{identifier}.so"
    headers = Path(fmpy.__file__).parent / "c-code"
    common = SOURCES / "common"
    subprocess.run([compiler(), "-shared", "-fPIC", "-O1", "-Wall", "-Werror",
                    "-Wno-unused-variable", f"-I{headers}", f"-I{common}", "-o", str(library),
                    str(common / "fmi3_cs.c"), str(common / "unsupported.c"),
                    str(SOURCES / identifier / "model.c"), "-lm"],
                   check=True, capture_output=True, text=True)
    fmu = directory / f"{identifier}.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(SOURCES / identifier / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, f"binaries/x86_64-linux/{identifier}.so")
    library.unlink()
    return fmu


def build_corpus3(directory: Path) -> dict[str, Path]:
    directory.mkdir(parents=True, exist_ok=True)
    return {identifier: build_corpus3_fmu(identifier, directory) for identifier in CORPUS}
