"""The repository's copy of the Seth 2019 OpenSim model (source of muscles_seth2019.json)."""
from pathlib import Path

MODEL_FILE = (Path(__file__).resolve().parents[1] / "data" / "opensim"
              / "ThoracoscapularShoulderModel.osim")
