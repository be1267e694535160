"""The 11 glenohumeral muscles (15 lines of the EPFL VHP data set): paths, lines of action,
resultant force and moment about HH (paper eq. 7).

Every point and obstacle is attached to its own body: thorax and clavicle points stay
with the thorax (the clavicle is not moved by the rhythm), scapula points move with the
scapula, humerus points with the humerus. Positions are computed in the scapula frame S
and the results returned in the joint frame J. A line's force on the humerus acts at the
first humerus-fixed point of its path (an insertion, via point or the tangent point on a
humerus-fixed obstacle), along the path towards the origin; each muscle's force is shared
among its lines in proportion to their PCSA.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..common.motion import UP, DesiredMotion
from ..common.rigid_body import humerus_orientation
from ..common.shoulder import (T_FROM_DATA_THORAX, ShoulderGeometry, scapula_rotation,
                              shoulder_data)
from ..common.vectors import cross
from .wrapping import Cylinder, wrap_cylinder, wrap_double

DEFAULT_SET, SETH_2019 = 0, 1
MUSCLE_SETS = {DEFAULT_SET: "EPFL VHP / Garner & Pandy, 15 lines (shoulder_model.yaml)",
               SETH_2019: "Seth et al. 2019 OpenSim model, 19 lines (muscles_seth2019.json)"}
IMPORTED = {SETH_2019: "seth2019"}       # imported sets: name of components/common/data/muscles_<name>.json
MUSCLES = ("deltoid_anterior", "deltoid_middle", "deltoid_posterior", "supraspinatus",
           "infraspinatus", "subscapularis", "teres_minor", "teres_major", "coracobrachialis",
           "pectoralis_major", "latissimus_dorsi")


@dataclass(frozen=True)
class MuscleLine:
    name: str
    muscle: str
    pcsa: float                    # m^2
    max_force: float               # N
    points: tuple                  # ((body, position in the body's data frame), ...)
    obstacles: tuple               # ((kind, body, Cylinder in the body's data frame), ...)


@lru_cache(maxsize=1)
def muscle_lines() -> tuple:
    """The data set's 15 lines in body coordinates (scapula and humerus relative to GH)."""
    lines = []
    for item in shoulder_data()["muscles"]["lines"]:
        points = []
        for point in item["points"]:
            key = {"scapula": "p_scapGH_m", "humerus": "p_humGH_m"}.get(point["body"],
                                                                       "p_local_m")
            points.append((point["body"], np.array(point[key], dtype=float)))
        obstacles = []
        for obstacle in item["obstacles"]:
            body = obstacle["body"]
            centre = {"scapula": "centre_scapGH_m", "humerus": "centre_humGH_m"}.get(
                body, "centre_local_m")
            axis = {"scapula": "axis_scap", "humerus": "axis_hum"}.get(body, "axis_local")
            obstacles.append((obstacle["type"], body, Cylinder(
                np.array(obstacle[centre], dtype=float), np.array(obstacle[axis], dtype=float),
                float(obstacle["radius_m_signed"]))))
        lines.append(MuscleLine(item["name"], item["group"], float(item["pcsa_m2"]),
                                float(item["fmax_N"]), tuple(points), tuple(obstacles)))
    return tuple(lines)


def muscle_properties(muscle_set: int = DEFAULT_SET):
    """Per muscle: PCSA [m^2] and maximal force [N] (sums over its lines), and the
    (lines x muscles) matrix sharing a muscle's force among its lines by PCSA (an imported
    set: `imported_muscles.imported_properties`)."""
    if muscle_set != DEFAULT_SET:
        from .imported_muscles import imported_properties
        return imported_properties(imported_name(muscle_set))
    lines = muscle_lines()
    pcsa = np.array([sum(l.pcsa for l in lines if l.muscle == m) for m in MUSCLES])
    max_force = np.array([sum(l.max_force for l in lines if l.muscle == m) for m in MUSCLES])
    share = np.zeros((len(lines), len(MUSCLES)))
    for i, line in enumerate(lines):
        j = MUSCLES.index(line.muscle)
        share[i, j] = line.pcsa / pcsa[j]
    return pcsa, max_force, share


class BodyPoses:
    """Where each body's points are in S, for a scapula rotation and a humerus pose."""

    def __init__(self, geometry: ShoulderGeometry, upward_rotation, angles, translation):
        self.geometry = geometry
        scapula = geometry.scapula_orientation(upward_rotation)
        origin = geometry.scapula_point_in_thorax(np.zeros(3), upward_rotation)
        data = shoulder_data()["frames"]
        sternoclavicular = T_FROM_DATA_THORAX @ np.array(data["landmarks_thorax_m"]["SC"])
        clavicle = T_FROM_DATA_THORAX @ np.array(data["rest_pose_R_thorax_from_clavicle"])
        self.humerus_rotation = humerus_orientation(geometry, angles)[0]
        self.head = (geometry.joint_origin_in_scapula
                     + geometry.joint_axes_in_scapula @ np.asarray(translation, dtype=float))
        thorax_to_s = scapula.T
        self.thorax_rotation = thorax_to_s          # T axes in S
        self.rotations = {"scapula": np.eye(3), "humerus": self.humerus_rotation,
                          "thorax": thorax_to_s @ T_FROM_DATA_THORAX,
                          "clavicle": thorax_to_s @ clavicle}
        self.origins = {"scapula": np.zeros(3), "humerus": self.head,
                        "thorax": -thorax_to_s @ origin,
                        "clavicle": thorax_to_s @ (sternoclavicular - origin)}

    def point(self, body, local):
        return self.origins[body] + self.rotations[body] @ local

    def place(self, body, cylinder: Cylinder) -> Cylinder:
        return cylinder.placed(self.rotations[body], self.origins[body])


@dataclass
class LinePath:
    points: list           # [(body, position in S)], origin first
    length: float          # m
    application: np.ndarray    # where the force acts on the humerus (S)
    direction: np.ndarray      # unit force on the humerus per unit tension (S)


def polyline_length(points) -> float:
    return sum(float(np.linalg.norm(b[1] - a[1])) for a, b in zip(points, points[1:]))


def line_path(line: MuscleLine, poses: BodyPoses) -> LinePath:
    points = [(body, poses.point(body, local)) for body, local in line.points]
    crossing = max(i for i, (body, _) in enumerate(points) if body != "humerus")
    start, end = points[crossing][1], points[crossing + 1][1]
    cylinders = [(body, poses.place(body, cylinder)) for _, body, cylinder in line.obstacles]
    inserted, wrapped_length = [], float(np.linalg.norm(end - start))
    if len(cylinders) == 1:
        body, cylinder = cylinders[0]
        wrap = wrap_cylinder(start, end, cylinder)
        if wrap.active:
            inserted = [(body, wrap.entry), (body, wrap.exit)]
            wrapped_length = wrap.length
    elif len(cylinders) == 2:
        tangents, wrapped_length = wrap_double(start, end, cylinders[0][1], cylinders[1][1])
        bodies = [cylinders[0][0]] * 2 + [cylinders[1][0]] * 2
        if len(tangents) == 2:   # only one of the two cylinders is touched
            first = wrap_cylinder(start, end, cylinders[0][1])
            bodies = [cylinders[0][0] if first.active else cylinders[1][0]] * 2
        inserted = list(zip(bodies, tangents))
    before, after = points[:crossing + 1], points[crossing + 1:]
    length = polyline_length(before) + wrapped_length + polyline_length(after)
    path = before + inserted + after
    first = next(i for i, (body, _) in enumerate(path) if body == "humerus")
    application = path[first][1]
    towards_origin = path[first - 1][1] - application
    return LinePath(path, length, application, towards_origin / np.linalg.norm(towards_origin))


@dataclass
class MuscleGeometry:
    """Lines of action of every line and the per-muscle maps of eq. 7, in J."""

    lengths: np.ndarray          # (lines,)
    directions: np.ndarray       # (3, lines) unit force on the humerus
    moments: np.ndarray          # (3, lines) moment about HH per unit tension
    force_map: np.ndarray        # B (3, muscles): resultant force per unit muscle force
    moment_map: np.ndarray       # W (3, muscles): resultant moment about HH
    paths: list


def imported_name(muscle_set: int) -> str:
    if muscle_set not in IMPORTED:
        raise ValueError(f"muscle_set must be one of {sorted(MUSCLE_SETS)}, got {muscle_set}")
    return IMPORTED[muscle_set]


def muscle_geometry(geometry: ShoulderGeometry, upward_rotation, angles, translation,
                    share=None, muscle_set: int = DEFAULT_SET) -> MuscleGeometry:
    if muscle_set != DEFAULT_SET:
        from .imported_muscles import imported_geometry
        return imported_geometry(imported_name(muscle_set), geometry, upward_rotation, angles,
                                 translation, share)
    poses = BodyPoses(geometry, upward_rotation, angles, translation)
    lines = muscle_lines()
    paths = [line_path(line, poses) for line in lines]
    to_joint = geometry.joint_axes_in_scapula.T
    directions = to_joint @ np.array([p.direction for p in paths]).T
    moments = to_joint @ np.array([cross(p.application - poses.head, p.direction)
                                   for p in paths]).T
    if share is None:
        share = muscle_properties()[2]
    return MuscleGeometry(np.array([p.length for p in paths]), directions, moments,
                          directions @ share, moments @ share, paths)


def abduction_moment_arms(geometry: ShoulderGeometry, profile, elevations,
                          muscle_set: int = DEFAULT_SET):
    """Moment arm [m] of every muscle about the horizontal normal of the elevation plane
    (`common.motion`) along the desired abduction, at thoracohumeral elevations
    `elevations` [rad]: rows = elevations, columns = MUSCLES (positive = abductor)."""
    motion = DesiredMotion(geometry, profile)
    axis_in_thorax = np.cross(-UP, motion.direction)
    rows = []
    for elevation in elevations:
        beta = scapula_rotation(elevation, profile.rhythm)[0]
        angles = motion.angles_at(elevation)
        muscles = muscle_geometry(geometry, beta, angles, geometry.seated_head_in_joint,
                                  muscle_set=muscle_set)
        axis = geometry.scapula_orientation(beta).T @ axis_in_thorax
        rows.append(axis @ (geometry.joint_axes_in_scapula @ muscles.moment_map))
    return np.array(rows)
