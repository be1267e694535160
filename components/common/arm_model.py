"""The arm model's parameters, shared by every FMU that carries a copy of it (the plant
and the controller's feedforward): declared once, validated once. The motion's (profile,
rhythm) are the MotionProfile FMU's."""
from __future__ import annotations

from .fmi_adapter import ComponentError, Variable
from .rigid_body import ArmInertia
from .shoulder import shoulder_geometry

INERTIA = ArmInertia()
AXES = "xyz"


def parameter(name, start, unit, description, minimum=None, maximum=None, type=None):
    return Variable(name, "parameter", start, unit, description, minimum, maximum, type=type)


ARM_MODEL_PARAMETERS = (
    parameter("arm_mass", INERTIA.mass, "kg", "Arm mass (35.7 N / g)", 0.0),
    parameter("center_of_mass_distance", INERTIA.center_of_mass_distance, "m",
              "COM distance from HH along the shaft", 0.0),
    *(parameter(f"inertia_{a}{a}", value, "kg.m2", f"Inertia about the COM, {a}_H axis", 0.0)
      for a, value in zip(AXES, INERTIA.inertia)),
    parameter("gravity", INERTIA.gravity, "m/s2", "Gravitational acceleration along -y_T"),
    parameter("humeral_head_radius", 0.030, "m", "Humeral head radius r_h", 0.0),
    parameter("glenoid_radius", 0.032, "m", "Glenoid radius r_g", 0.0),
)
POSITIVE = ("arm_mass", "center_of_mass_distance", "inertia_xx", "inertia_yy", "inertia_zz",
            "humeral_head_radius")


def joint_geometry(p: dict):
    """The shoulder geometry of the radii `glenoid_radius` > `humeral_head_radius` > 0 in
    `p`; ComponentError naming the bad one."""
    if not p["humeral_head_radius"] > 0.0:
        raise ComponentError("humeral_head_radius", f"must be > 0, got {p['humeral_head_radius']}")
    if not p["glenoid_radius"] > p["humeral_head_radius"]:
        raise ComponentError("glenoid_radius", "must exceed humeral_head_radius, got "
                             f"{p['glenoid_radius']} <= {p['humeral_head_radius']}")
    return shoulder_geometry(p["glenoid_radius"], p["humeral_head_radius"])


def arm_model(p: dict, positive=()):
    """(geometry, inertia) from parameter values (already finite and within their
    declared ranges, `ComponentSlave`); ComponentError naming a bad one. Those in POSITIVE
    and `positive` must be > 0."""
    for name in POSITIVE + tuple(positive):
        if not p[name] > 0.0:
            raise ComponentError(name, f"must be > 0, got {p[name]}")
    geometry = joint_geometry(p)
    inertia = ArmInertia(p["arm_mass"], p["center_of_mass_distance"],
                         (p["inertia_xx"], p["inertia_yy"], p["inertia_zz"]), p["gravity"])
    return geometry, inertia
