"""`hht build`: rebuild only on change, build info recorded, errors name the component."""
import pytest

from orchestrator.build import (BuildError, Component, build_all, build_component, discover,
                                recorded_hash, source_hash)


def test_discovers_every_component():
    assert "CartilageContact" in {c.model_identifier for c in discover()}


def test_up_to_date_components_are_not_rebuilt(built_fmus):
    for component in discover():
        assert recorded_hash(component.fmu_path) == source_hash(component)
    assert not any(build_all().values())


def test_unknown_component_is_named():
    with pytest.raises(BuildError, match="Nope"):
        build_all(only=["Nope"])


def test_a_failing_build_names_the_component(tmp_path, monkeypatch):
    import orchestrator.build as build
    monkeypatch.setattr(build, "FMU_DIRECTORY", tmp_path)
    broken = Component("cartilage_contact", "NoSuchSlave")
    with pytest.raises(BuildError, match="NoSuchSlave: pythonfmu build failed"):
        build_component(broken, force=True)
    assert not list(tmp_path.iterdir())


def test_fmu_ships_bytecode_valid_after_extraction(built_fmus, tmp_path):
    """The sources load from the FMU's hash-checked .pyc files in a fresh extraction folder
    (python -v names where each code object came from); nothing is compiled or written."""
    import subprocess
    import sys
    from fmpy import extract
    folder = extract(str(built_fmus / "CartilageContact.fmu"), unzipdir=str(tmp_path / "x"))
    result = subprocess.run(
        [sys.executable, "-v", "-c", "import sys; sys.path.insert(0, sys.argv[1]); "
         "import hht_CartilageContact.cartilage_contact.fmu", f"{folder}/resources"],
        capture_output=True, text=True, check=True, env={"HHT_NO_JIT": "1", "PATH": ""})
    ours = [line for line in result.stderr.splitlines()
            if "code object from" in line and "hht_CartilageContact" in line]
    assert len(ours) >= 8
    assert all("__pycache__" in line and line.endswith(".pyc'") for line in ours), ours
    assert "# wrote" not in result.stderr
