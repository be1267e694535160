"""An imported OpenSim muscle set (muscles_<name>.json, `osim_import`) in our frames: the
model's body poses from ours, the lines' paths (`osim_paths`), and the per-muscle maps of
eq. 7 as `muscles.muscle_geometry` gives them for the default set.

The model's body frames are placed by the import's frame mapping: its scapula on S with the
model's glenohumeral centre at our seated head centre, its humerus on H (so at the head
centre HH, wherever the head has translated), its thorax on its scapula as in the model at
rest and from there moved relative to S as our T moves (our rhythm), its clavicle on its
thorax. The coordinate the
latissimus points move with (the model's shoulder_elv) is computed from the humerus pose
relative to the scapula through the model's glenohumeral joint.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..common.vectors import cross
from .muscles import MUSCLES, BodyPoses, MuscleGeometry
from .osim_import import SPECIFIC_TENSION
from .osim_paths import OsimMuscleSet, bundled_muscle_set, line_path


@lru_cache(maxsize=4)
def imported_properties(name: str):
    """PCSA [m^2] (max force / 33 N/cm^2), maximal force [N] (sum of the lines'
    max_isometric_force) per muscle, and the (lines x muscles) share by max force."""
    lines = bundled_muscle_set(name).lines
    max_force = np.array([sum(l.max_force for l in lines if l.muscle == m) for m in MUSCLES])
    share = np.zeros((len(lines), len(MUSCLES)))
    for i, line in enumerate(lines):
        j = MUSCLES.index(line.muscle)
        share[i, j] = line.max_force / max_force[j]
    return max_force / SPECIFIC_TENSION, max_force, share


def rest_thorax_in_scapula(geometry):
    """Our T in S at rest (no upward rotation): (axes, origin)."""
    rotation = geometry.scapula_orientation(0.0).T
    return rotation, -rotation @ geometry.scapula_point_in_thorax(np.zeros(3), 0.0)


def model_body_poses(muscle_set: OsimMuscleSet, poses: BodyPoses) -> dict:
    """{model body: (R, p)} in S, x_S = R x_body + p."""
    frames = muscle_set.frames
    geometry = poses.geometry
    seated = geometry.joint_origin_in_scapula + (geometry.joint_axes_in_scapula
                                                 @ geometry.seated_head_in_joint)
    bases = {"scapula": (np.eye(3), seated),
             "humerus": (poses.humerus_rotation, poses.head)}
    placed = {}
    for body, (base_rotation, base_origin) in bases.items():
        mapping = frames[body]
        full = base_rotation @ np.array(mapping["rotation"])
        placed[body] = (full, base_origin - full @ np.array(mapping["anchor"]))
    # the thorax: on the scapula as in the model at rest, then moved as our T moves in S
    scapula_rotation, scapula_origin = placed["scapula"]
    thorax = frames["thorax"]
    rest_rotation = scapula_rotation @ np.array(thorax["in_scapula_rotation"])
    rest_origin = scapula_origin + scapula_rotation @ np.array(thorax["in_scapula_origin"])
    rest = rest_thorax_in_scapula(geometry)
    motion = poses.thorax_rotation @ rest[0].T
    placed["thorax"] = (motion @ rest_rotation,
                        poses.origins["thorax"] + motion @ (rest_origin - rest[1]))
    clavicle = frames["clavicle"]
    thorax_rotation, thorax_origin = placed["thorax"]
    placed["clavicle"] = (thorax_rotation @ np.array(clavicle["in_thorax_rotation"]),
                          thorax_origin + thorax_rotation @ np.array(
                              clavicle["in_thorax_origin"]))
    return placed


def joint_coordinates(muscle_set: OsimMuscleSet, placed: dict) -> dict:
    """The model's elevation coordinate of its glenohumeral joint (rotation2 of
    rotation1-rotation2-rotation3 about successive axes, rotation1 about y, rotation2
    about -x of the joint frame on the scapula) for the humerus pose relative to the
    scapula: the third axis a3 is fixed by rotation3, so with v = R a3 the y component
    v_y = a_y cos q2 + a_z sin q2 gives q2 (the elevation branch, q2 >= atan2(a_z, a_y))."""
    joint = muscle_set.frames["glenohumeral_joint"]
    first, second, third = (np.asarray(a, dtype=float) / np.linalg.norm(a)
                            for a in joint["axes"])
    if not (np.allclose(first, [0, 1, 0]) and np.allclose(second, [-1, 0, 0])):
        raise ValueError(f"glenohumeral joint '{joint['name']}': moving path points need a "
                         "y, -x, ... rotation sequence")
    scapula, humerus = placed["scapula"][0], placed["humerus"][0]
    relative = (scapula @ np.array(joint["parent_rotation"])).T @ (
        humerus @ np.array(joint["child_rotation"]))
    v = relative @ third
    amplitude = math.hypot(third[1], third[2])
    phase = math.atan2(third[2], third[1])
    elevation = phase + math.acos(max(-1.0, min(1.0, v[1] / amplitude)))
    return {joint["coordinates"][1]: elevation}


def imported_geometry(name: str, geometry, upward_rotation, angles, translation,
                      share=None) -> MuscleGeometry:
    """Lines of action and the maps of eq. 7 of an imported set, in J."""
    muscle_set = bundled_muscle_set(name)
    poses = BodyPoses(geometry, upward_rotation, angles, translation)
    placed = model_body_poses(muscle_set, poses)
    coordinates = joint_coordinates(muscle_set, placed)
    paths = [line_path(muscle_set, line, placed, coordinates) for line in muscle_set.lines]
    to_joint = geometry.joint_axes_in_scapula.T
    directions = to_joint @ np.array([p.direction for p in paths]).T
    moments = to_joint @ np.array([cross(p.application - poses.head, p.direction)
                                   for p in paths]).T
    if share is None:
        share = imported_properties(name)[2]
    return MuscleGeometry(np.array([p.length for p in paths]), directions, moments,
                          directions @ share, moments @ share, paths)
