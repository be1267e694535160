"""The scene's messages written as protobuf wire bytes (shoulder/scene_wire.py) are the
bytes the foxglove-sdk's encoder gives for the same messages (random values, zeros, -0.0,
NaN, infinities, empty strings); the scene of a real run has the bits of the formulas it
replaced (per-line products for the muscle points, numpy-scalar Shepperd quaternions)."""
import math
import random
from pathlib import Path

import numpy as np
import pytest
from foxglove import messages as fox

from components.common.rigid_body import humerus_orientation
from components.common.shoulder import shoulder_geometry
from components.muscle_controller.kernels import CompiledMuscles
from components.muscle_controller.muscles import muscle_lines
from orchestrator.mcap_log import read_log
from orchestrator.run import run
from shoulder import scene_wire as wire
from shoulder.scene import LINE_HEAD, LINE_TAIL, NO_LIFETIME

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "abduction_6dof.yaml"

SPECIAL = [0.0, -0.0, float("nan"), float("inf"), -float("inf"), 5e-324, -1e308]


def value(rng) -> float:
    return rng.choice(SPECIAL) if rng.random() < 0.2 else rng.uniform(-2, 2)


def values(rng, count) -> list:
    return [value(rng) for _ in range(count)]


def sdk_pose(position, orientation):
    return fox.Pose(position=fox.Vector3(x=position[0], y=position[1], z=position[2]),
                    orientation=fox.Quaternion(x=orientation[0], y=orientation[1],
                                               z=orientation[2], w=orientation[3]))


def sdk_color(rgba):
    return fox.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


@pytest.mark.parametrize("seed", range(40))
def test_wire_bytes_are_the_sdks(seed):
    rng = random.Random(seed)
    sec, nsec = rng.choice([0, 1, rng.randrange(2**32)]), rng.choice([0, rng.randrange(10**9)])
    time_ns = sec * 10**9 + nsec
    parent, child = rng.choice(["", "thorax", "jöint"]), rng.choice(["", "humerus"])
    translation, rotation = values(rng, 3), values(rng, 4)
    assert wire.frame_transform(wire.timestamp(time_ns), parent, child, translation,
                                rotation) == fox.FrameTransform(
        timestamp=fox.Timestamp(sec, nsec), parent_frame_id=parent, child_frame_id=child,
        translation=fox.Vector3(x=translation[0], y=translation[1], z=translation[2]),
        rotation=fox.Quaternion(x=rotation[0], y=rotation[1], z=rotation[2],
                                w=rotation[3])).encode()
    ours, sdk = {"arrows": [], "spheres": [], "lines": []}, {"arrows": [], "spheres": [],
                                                               "lines": []}
    for _ in range(rng.randrange(2)):
        position, orientation, color = values(rng, 3), values(rng, 4), values(rng, 4)
        shaft = values(rng, 4)
        ours["arrows"].append(wire.arrow(wire.pose(position, orientation), *shaft,
                                         tuple(color)))
        sdk["arrows"].append(fox.ArrowPrimitive(
            pose=sdk_pose(position, orientation), shaft_length=shaft[0],
            shaft_diameter=shaft[1], head_length=shaft[2], head_diameter=shaft[3],
            color=sdk_color(color)))
    for _ in range(rng.randrange(3)):
        position, orientation, size, color = (values(rng, 3), values(rng, 4), values(rng, 3),
                                              values(rng, 4))
        ours["spheres"].append(wire.sphere(wire.pose(position, orientation), tuple(size),
                                           tuple(color)))
        sdk["spheres"].append(fox.SpherePrimitive(
            pose=sdk_pose(position, orientation), size=fox.Vector3(x=size[0], y=size[1],
                                                                   z=size[2]),
            color=sdk_color(color)))
    for _ in range(rng.randrange(20)):
        kind = rng.choice([fox.LinePrimitiveLineType.LineStrip,
                           fox.LinePrimitiveLineType.LineList])
        position, orientation, color = values(rng, 3), values(rng, 4), values(rng, 4)
        thickness, invariant = value(rng), rng.random() < 0.5
        points = [values(rng, 3) for _ in range(rng.randrange(200))]
        ours["lines"].append(wire.line_fields(int(kind.value), wire.pose(
            position, orientation), thickness, invariant) + wire.point_entries(points)
            + wire.line_color(tuple(color)))
        sdk["lines"].append(fox.LinePrimitive(
            type=kind, pose=sdk_pose(position, orientation), thickness=thickness,
            scale_invariant=invariant, color=sdk_color(color),
            points=[fox.Point3(x=x, y=y, z=z) for x, y, z in points]))
    frame_id, entity_id = rng.choice(["", "joint"]), rng.choice(["", "shoulder"])
    locked, life_ns = rng.random() < 0.5, rng.choice([0, rng.randrange(10**12)])
    assert wire.scene_update(wire.timestamp(time_ns), frame_id, entity_id,
                             wire.timestamp(life_ns), locked, **ours) == fox.SceneUpdate(
        entities=[fox.SceneEntity(timestamp=fox.Timestamp(sec, nsec), frame_id=frame_id,
                                  id=entity_id, frame_locked=locked,
                                  lifetime=fox.Duration(life_ns // 10**9, life_ns % 10**9),
                                  **sdk)]).encode()


def test_points_packed_at_once_are_the_entries_one_by_one():
    """PointEntries' record array gives each row's entry; a row with a zero coordinate
    (a field left out) is marked for `point_entries`."""
    rng = np.random.default_rng(7)
    points = rng.normal(size=(500, 3))
    points[rng.random((500, 3)) < 0.05] = 0.0
    points[3, 1], points[4, 2] = -0.0, np.nan
    packed, full = wire.PointEntries(10).pack(points)
    size = wire.POINT_ENTRY.itemsize
    assert full == [bool(np.all(row != 0.0)) for row in points] and not full[3] and full[4]
    for k, row in enumerate(points.tolist()):
        if full[k]:
            assert packed[k * size:(k + 1) * size] == wire.point_entries([row])
    assert LINE_HEAD + wire.point_entries(points[:9].tolist()) + LINE_TAIL == \
        fox.LinePrimitive(type=fox.LinePrimitiveLineType.LineStrip, pose=sdk_pose(
            (0, 0, 0), (0, 0, 0, 1)), thickness=0.002, scale_invariant=False,
            color=sdk_color((0.8, 0.2, 0.2, 0.8)),
            points=[fox.Point3(x=x, y=y, z=z) for x, y, z in points[:9]]).encode()
    assert NO_LIFETIME == b""


def shepperd(m) -> tuple:
    """The scene's quaternion as it was computed before, on numpy scalars."""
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
    return tuple(map(float, q))


def test_a_real_runs_scene_has_the_bits_of_the_per_line_formulas(built_fmus, tmp_path):
    """0.3 s of the paper's scenario: every muscle point of /scene equals
    R_SJ^T (p - origin) computed line by line, every /tf its translation and Shepperd
    quaternion on numpy scalars, to the last bit."""
    contents = read_log(run(SCENARIO, ["experiment.stop_time=0.3"],
                            tmp_path / "scene.mcap").log_path)
    parameters = contents.parameters("arm")
    geometry = shoulder_geometry(parameters["glenoid_radius"],
                                 parameters["humeral_head_radius"])
    muscles = CompiledMuscles(geometry, muscle_lines())
    times, arm = contents.series("/arm/outputs")
    _, motion = contents.series("/motion/outputs")
    row = {round(t * 1e9): k for k, t in enumerate(times)}
    to_joint, origin = geometry.joint_axes_in_scapula.T, geometry.joint_origin_in_scapula
    transforms = {}
    for time_ns, message in contents.messages["/tf"]:
        transforms[time_ns, message["child_frame_id"]] = message
    frames = contents.messages["/scene"]
    assert len(frames) == 16
    for time_ns, message in frames:
        k = row[time_ns]
        beta = motion["scapula_upward_rotation"][k]
        angles = np.array([arm[f"gh_angle_{n}"][k] for n in (1, 2, 3)])
        head = np.array([arm[f"head_position_{a}"][k] for a in "xyz"])
        paths = muscles.path_points(beta, angles, head)
        (entity,) = message["entities"]
        assert len(entity["lines"]) == len(paths) == 15
        for line, path in zip(entity["lines"], paths):
            expected = (to_joint @ (np.asarray(path, float) - origin).T).T.tolist()
            assert [[p["x"], p["y"], p["z"]] for p in line["points"]] == expected
        scapula = geometry.scapula_orientation(beta)
        joint = transforms[time_ns, "joint"]
        assert [joint["translation"][a] for a in "xyz"] == geometry.scapula_point_in_thorax(
            origin, beta).tolist()
        assert tuple(joint["rotation"][a] for a in "xyzw") == shepperd(
            scapula @ geometry.joint_axes_in_scapula)
        humerus = transforms[time_ns, "humerus"]
        assert tuple(humerus["rotation"][a] for a in "xyzw") == shepperd(
            to_joint @ humerus_orientation(geometry, angles)[0])
