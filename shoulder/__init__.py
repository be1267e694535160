"""The shoulder application on the engine (`orchestrator`): the paper's main job and its
report, the Foxglove scene, the monolithic reference, the contact press, the muscle figures
and the OpenSim import. It finds its instances by the roles the scenarios declare (arm,
contact, controller, motion) and reads the geometry from the logged parameters."""
