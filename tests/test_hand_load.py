"""HandLoad (components/hand_load): a weight in the hand of the straight arm as a load on
the humerus: |F| = m g in every pose, no moment about HH with the arm hanging, m g L with the
shaft horizontal (90 deg of elevation), the FMU equal to its physics."""
import math

import numpy as np
import pytest

from components.common.motion import HANGING_GH_ANGLES, DesiredMotion, elevation_direction
from components.common.shoulder import AbductionProfile, scapula_rotation, shoulder_geometry
from components.hand_load.weight import HAND_DISTANCE, hand_load
from orchestrator.instance import FmuInstance

GEOMETRY = shoulder_geometry(0.032, 0.030)
MASS, GRAVITY = 2.0, 9.81
WEIGHT = MASS * GRAVITY


def pose_at(elevation):
    """GH angles and scapula rotation of the paper's motion at a thoracohumeral elevation."""
    beta = scapula_rotation(elevation, AbductionProfile().rhythm)[0]
    return DesiredMotion(GEOMETRY, AbductionProfile()).angles_at(elevation), beta


@pytest.mark.parametrize("elevation_deg", [0.0, 30.0, 90.0, 150.0])
def test_the_force_is_the_weight_in_every_pose(elevation_deg):
    angles, beta = pose_at(math.radians(elevation_deg))
    force, moment = hand_load(GEOMETRY, angles, beta, MASS, HAND_DISTANCE, GRAVITY)
    assert np.linalg.norm(force) == pytest.approx(WEIGHT, rel=1e-12)
    assert abs(force @ moment) <= 1e-12 * WEIGHT ** 2 * HAND_DISTANCE     # M = lever x F


def test_no_moment_with_the_arm_hanging_and_m_g_l_with_the_shaft_horizontal():
    _, moment = hand_load(GEOMETRY, HANGING_GH_ANGLES, 0.0, MASS, HAND_DISTANCE, GRAVITY)
    assert np.linalg.norm(moment) <= 1e-12 * WEIGHT * HAND_DISTANCE
    angles, beta = pose_at(math.pi / 2)
    _, moment = hand_load(GEOMETRY, angles, beta, MASS, HAND_DISTANCE, GRAVITY)
    # the hand L along the elevation plane's horizontal direction d from HH: M = L d x (-m g y_T)
    hand = HAND_DISTANCE * elevation_direction(GEOMETRY)
    expected = np.cross(hand, [0.0, -WEIGHT, 0.0])
    in_thorax = GEOMETRY.scapula_orientation(beta) @ GEOMETRY.joint_axes_in_scapula @ moment
    assert np.allclose(in_thorax, expected, rtol=0.0, atol=1e-12 * WEIGHT * HAND_DISTANCE)


def test_the_default_distance_is_winters_shoulder_to_hand():
    assert HAND_DISTANCE == pytest.approx(0.677, abs=5e-4)


def test_the_fmu_gives_its_physics(built_fmus):
    hand = FmuInstance(built_fmus / "HandLoad.fmu", "hand")
    hand.initialize({"hand_mass": MASS})
    angles, beta = pose_at(math.radians(75.0))
    hand.set({**{f"gh_angle_{k}": float(a) for k, a in zip((1, 2, 3), angles)},
              "scapula_upward_rotation": float(beta)})
    force, moment = hand_load(GEOMETRY, angles, beta, MASS, HAND_DISTANCE, GRAVITY)
    got = hand.get_many([f"force_{a}" for a in "xyz"] + [f"moment_{a}" for a in "xyz"])
    assert np.allclose(got, np.concatenate([force, moment]), rtol=0.0, atol=1e-12 * WEIGHT)
    hand.close()
