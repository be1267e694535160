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
