"""The tests' corpus of standard FMI 2.0 co-simulation FMUs written in C (tests/fmus_c/),
for the behaviours our pythonfmu FMUs lack: all five variable types with event-driven
discrete outputs (TypesCounter), a model that ends the simulation (Stopper), discards
without termination (StepLimited), and no FMU state and fixed steps only (FixedStepOnly).
Built with the C compiler against the FMI 2.0 headers fmpy ships."""
from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

SOURCES = Path(__file__).parent / "fmus_c"
# model identifier -> (model source folder, extra compiler flags)
CORPUS = {"TypesCounter": ("TypesCounter", []), "Stopper": ("Stopper", []),
          "StepLimited": ("StepLimited", []),
          "FixedStepOnly": ("StepLimited", ["-DMODEL_HAS_NO_STATE"])}


def compiler() -> str | None:
    return shutil.which("gcc") or shutil.which("cc")


def build_corpus_fmu(identifier: str, directory: Path) -> Path:
    """fmus_c/<identifier>/modelDescription.xml + binaries/linux64/<identifier>.so."""
    folder, flags = CORPUS[identifier]
    library = directory / f"{identifier}.so"
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([compiler(), "-shared", "-fPIC", "-O1", "-Wall", "-Werror", *flags,
                    f"-I{headers}", f"-I{SOURCES / 'common'}", "-o", str(library),
                    str(SOURCES / "common" / "fmi2_cs.c"), str(SOURCES / folder / "model.c"),
                    "-lm"], check=True, capture_output=True, text=True)
    fmu = directory / f"{identifier}.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(SOURCES / identifier / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, f"binaries/linux64/{identifier}.so")
    library.unlink()
    return fmu


def build_corpus(directory: Path) -> dict[str, Path]:
    directory.mkdir(parents=True, exist_ok=True)
    return {identifier: build_corpus_fmu(identifier, directory) for identifier in CORPUS}
