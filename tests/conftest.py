"""Shared fixtures: the FMUs are built once per test session by the real `hht build`."""
import pytest

from orchestrator.build import build_all, FMU_DIRECTORY


@pytest.fixture(scope="session")
def built_fmus():
    build_all()
    return FMU_DIRECTORY
