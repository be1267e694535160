"""3D scene of a shoulder run for Foxglove: /tf (foxglove.FrameTransform) and /scene
(foxglove.SceneUpdate): glenoid and humeral head spheres, the contact force arrow, and the
muscle lines (recomputed from the arm's pose when the scenario has a MuscleController, by
the controller's compiled kernels). Written every `scene_interval` of simulated
time. Frames: thorax (T) -> joint (J, moves with the scapula) -> humerus (H).
"""
from __future__ import annotations

import json
import math

import numpy as np

from components.common.rigid_body import humerus_orientation
from components.common.shoulder import shoulder_geometry

from .master import NS

FORCE_SCALE = 1e-4            # m of arrow per N
SCHEMAS = {
    "foxglove.FrameTransform": {"title": "foxglove.FrameTransform", "type": "object"},
    "foxglove.SceneUpdate": {"title": "foxglove.SceneUpdate", "type": "object"},
}


def quaternion(rotation) -> dict:
    """Unit quaternion {x, y, z, w} of a rotation matrix (Shepperd's method)."""
    m = np.asarray(rotation)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4)
    else:
        i = int(np.argmax([m[0, 0], m[1, 1], m[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i], q[j], q[k] = s / 4, (m[j, i] + m[i, j]) / s, (m[k, i] + m[i, k]) / s
    return dict(zip("xyzw", map(float, q)))


def along_x(direction) -> dict:
    """Quaternion turning +x onto `direction`."""
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, d)
    y /= np.linalg.norm(y)
    return quaternion(np.column_stack([d, y, np.cross(d, y)]))


def vector(v) -> dict:
    return dict(zip("xyz", map(float, v)))


def stamp(time_ns) -> dict:
    return {"sec": time_ns // NS, "nsec": time_ns % NS}


class ShoulderScene:
    """Finds the arm (and contact, controller) instances of a scenario by their FMU."""

    def __init__(self, scenario, arm, contact, controller):
        self.scenario, self.arm, self.contact, self.controller = scenario, arm, contact, controller
        params = scenario.component(arm).parameters
        self.geometry = shoulder_geometry(params.get("glenoid_radius", 0.032),
                                          params.get("humeral_head_radius", 0.030))
        self.interval = int(scenario.logging["scene_interval"] * NS)
        self.next_ns = 0
        self.muscles = None           # compiled muscle paths, built on the first frame

    @classmethod
    def for_scenario(cls, scenario):
        roles = {}
        for spec in scenario.components:
            roles.setdefault(spec.description.coSimulation.modelIdentifier, spec.name)
        if "ArmDynamics" not in roles:
            return None
        return cls(scenario, roles["ArmDynamics"], roles.get("CartilageContact"),
                   roles.get("MuscleController"))

    def register(self, writer, channels):
        for topic, name in (("/tf", "foxglove.FrameTransform"), ("/scene", "foxglove.SceneUpdate")):
            schema = writer.register_schema(name, "jsonschema", json.dumps(SCHEMAS[name]).encode())
            channels[topic] = writer.register_channel(topic, "json", schema)

    def write(self, logger, time_ns, values):
        if time_ns < self.next_ns:
            return
        self.next_ns = time_ns + self.interval

        def output(instance, name):
            outputs = logger.output_names(instance)
            return values[instance]["outputs"][outputs.index(name)] if name in outputs else 0.0

        arm = self.arm
        beta = output(arm, "scapula_upward_rotation")
        geometry = self.geometry
        scapula = geometry.scapula_orientation(beta)
        joint_rotation = scapula @ geometry.joint_axes_in_scapula
        joint_origin = geometry.scapula_point_in_thorax(geometry.joint_origin_in_scapula, beta)
        head = np.array([output(arm, f"head_position_{a}") for a in "xyz"])
        angles = [output(arm, f"gh_angle_{k}") for k in (1, 2, 3)]
        humerus_in_joint = geometry.joint_axes_in_scapula.T @ humerus_orientation(geometry, angles)[0]
        for parent, child, translation, rotation in (
                ("thorax", "joint", joint_origin, joint_rotation),
                ("joint", "humerus", head, humerus_in_joint)):
            logger.write_json("/tf", time_ns, {
                "timestamp": stamp(time_ns), "parent_frame_id": parent, "child_frame_id": child,
                "translation": vector(translation), "rotation": quaternion(rotation)})
        identity = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
        r_g, r_h = geometry.glenoid_radius, geometry.humeral_head_radius
        entity = {"timestamp": stamp(time_ns), "frame_id": "joint", "id": "shoulder",
                  "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False, "metadata": [],
                  "arrows": [], "cubes": [], "cylinders": [], "lines": [], "triangles": [],
                  "texts": [], "models": [],
                  "spheres": [
                      {"pose": {"position": vector([0, 0, 0]), "orientation": identity},
                       "size": vector([2 * r_g] * 3), "color": {"r": 0.3, "g": 0.5, "b": 0.9, "a": 0.25}},
                      {"pose": {"position": vector(head), "orientation": identity},
                       "size": vector([2 * r_h] * 3), "color": {"r": 0.9, "g": 0.8, "b": 0.6, "a": 0.6}}]}
        if self.contact is not None:
            force = np.array([output(self.contact, f"contact_force_{a}") for a in "xyz"])
            magnitude = float(np.linalg.norm(force))
            if magnitude > 0.0:
                entity["arrows"].append({
                    "pose": {"position": vector(head), "orientation": along_x(force)},
                    "shaft_length": FORCE_SCALE * magnitude, "shaft_diameter": 0.002,
                    "head_length": 0.006, "head_diameter": 0.005,
                    "color": {"r": 0.9, "g": 0.1, "b": 0.1, "a": 1.0}})
        if self.controller is not None:
            entity["lines"] = self.muscle_lines(beta, angles, head)
        logger.write_json("/scene", time_ns, {"deletions": [], "entities": [entity]})

    def muscle_lines(self, beta, angles, head):
        """Every muscle line's path (origin, via and tangent points, insertion) in J."""
        geometry = self.geometry
        if self.muscles is None:    # the controller FMU has loaded numba in this process
            from components.muscle_controller.kernels import CompiledMuscles
            from components.muscle_controller.muscles import muscle_properties
            self.muscles = CompiledMuscles(geometry, muscle_properties()[2])
        to_joint = geometry.joint_axes_in_scapula.T
        origin = geometry.joint_origin_in_scapula
        identity = {"position": vector([0, 0, 0]),
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}
        return [{"type": 0, "pose": identity, "thickness": 0.002, "scale_invariant": False,
                 "points": [vector(point) for point in (path - origin) @ to_joint.T],
                 "color": {"r": 0.8, "g": 0.2, "b": 0.2, "a": 0.8}, "colors": [],
                 "indices": []}
                for path in self.muscles.path_points(beta, np.asarray(angles), head)]

