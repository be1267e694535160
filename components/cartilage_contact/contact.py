"""Deformable glenohumeral contact: resultant wrench and its analytic Jacobians (paper eq. 5).

The head is a rigid sphere (radius r_h, centre r_HH in J), the glenoid a sphere (radius r_g,
centre at the origin of J) covered by a deformable layer of thickness b. A head surface
point x = r_HH + r_h m penetrates by u = |x| - r_g (DESIGN §2) and its penetration rate is
the material rate du/dt = n . (v + omega x r_h m), n = x/|x| the outward glenoid normal.
The pressure of `pressure.contact_pressure` acts along -n on the humerus:

    F = -int_cap c(n) p(u, du/dt) n dA,        M_HH = (x - r_HH) x F = -r_HH x F,

with c(n) the cartilage coverage of `fossa.cartilage_coverage` (1 without a rim).

Jacobians. With the integral taken over head directions m (fixed while r_HH varies) the
integrand vanishes on the moving cap boundary (p = 0 at u = 0), so by Leibniz' rule the
derivative is the integral of the derivative of the integrand, evaluated on the same
samples: K = dF/dr_HH and D = dF/dv are exact up to the quadrature error of F itself.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..common.vectors import cross
from .fossa import cartilage_coverage, inside_fossa
from .patch import CapSamples, cap_half_angle, sample_cap
from .pressure import contact_pressure

MINIMUM_RESOLUTION = 3
AZIMUTHS_PER_RING = 2


class ContactParameterError(ValueError):
    """A contact parameter is out of its valid range; `parameter` names it."""

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter


@dataclass(frozen=True)
class ContactParameters:
    """Parameters of the cartilage contact (SI units; defaults after the paper and DESIGN §3).

    surface_resolution is the number of Gauss rings across the cap; each ring has
    AZIMUTHS_PER_RING x surface_resolution azimuthal samples.
    """

    humeral_head_radius: float = 0.030          # m, paper §2.1 (Soslowsky 1992)
    glenoid_radius: float = 0.032               # m, paper §2.1
    cartilage_thickness: float = 0.00355        # m, 1.1 mm / 31 % (paper §3)
    aggregate_modulus: float = 2.0e6            # Pa, DESIGN §7 (2.0-2.5 MPa compromise)
    damping_coefficient: float = 5.0e6          # Pa s/m, DESIGN §7 (stable without filter)
    strain_limit: float = 0.8                   # log law continued linearly beyond
    onset_depth: float = 2.5e-4                 # m, width of the damping's smooth onset
    surface_resolution: int = 6
    rim_half_axis_superior: float = 0.0         # m, 0 = no rim
    rim_half_axis_anterior: float = 0.0         # m, 0 = no rim
    rim_transition_width: float = 5.0e-4        # m, cartilage thins to 0 over this width

    def validate(self) -> "ContactParameters":
        """Raise ContactParameterError naming the first invalid parameter."""
        for field in fields(self):
            value = getattr(self, field.name)
            if not np.isfinite(value):
                raise ContactParameterError(field.name, f"must be finite, got {value}")
        positive = ("humeral_head_radius", "cartilage_thickness", "aggregate_modulus",
                    "onset_depth", "rim_transition_width")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ContactParameterError(name, f"must be > 0, got {getattr(self, name)}")
        if self.glenoid_radius <= self.humeral_head_radius:
            raise ContactParameterError(
                "glenoid_radius", f"must exceed humeral_head_radius ({self.humeral_head_radius}),"
                f" got {self.glenoid_radius}")
        if self.damping_coefficient < 0.0:
            raise ContactParameterError("damping_coefficient",
                                        f"must be >= 0, got {self.damping_coefficient}")
        if not 0.0 < self.strain_limit < 1.0:
            raise ContactParameterError("strain_limit",
                                        f"must lie in (0, 1), got {self.strain_limit}")
        if int(self.surface_resolution) != self.surface_resolution or \
                self.surface_resolution < MINIMUM_RESOLUTION:
            raise ContactParameterError(
                "surface_resolution",
                f"must be an integer >= {MINIMUM_RESOLUTION}, got {self.surface_resolution}")
        for name in ("rim_half_axis_superior", "rim_half_axis_anterior"):
            value = getattr(self, name)
            if value < 0.0 or value > self.glenoid_radius:
                raise ContactParameterError(
                    name, f"must lie in [0, glenoid_radius], got {value}")
        if (self.rim_half_axis_superior > 0.0) != (self.rim_half_axis_anterior > 0.0):
            raise ContactParameterError(
                "rim_half_axis_anterior", "both rim half axes must be 0 (no rim) or both > 0")
        return self

    def coverage(self, normals):
        """Cartilage coverage and its gradient along the glenoid normals (see `fossa`)."""
        return cartilage_coverage(normals, self.glenoid_radius, self.rim_half_axis_anterior,
                                  self.rim_half_axis_superior, self.rim_transition_width)

    def pressure(self, penetration, penetration_rate):
        """Eq. 5 pressure with these parameters: (p, dp/du, dp/du_dot)."""
        return contact_pressure(penetration, penetration_rate, self.aggregate_modulus,
                                self.cartilage_thickness, self.damping_coefficient,
                                self.onset_depth, self.strain_limit)


@dataclass
class ContactState:
    """Everything the contact computes for one head pose and twist (SI units, frame J)."""

    force: np.ndarray                   # on the humerus [N]
    moment: np.ndarray                  # about HH [N m]
    stiffness: np.ndarray               # dF_i/dr_j [N/m]
    damping: np.ndarray                 # dF_i/dv_j [N s/m]
    contact_area: float                 # head-surface area in contact [m^2]
    peak_pressure: float                # [Pa]
    peak_strain: float                  # max u/b over covered cartilage [-]
    center_of_pressure: np.ndarray      # where F's line of action meets the glenoid [m]
    contact_point_count: int            # loaded samples
    overcompressed: bool                # peak strain beyond strain_limit
    outside_fossa: bool                 # deepest point beyond the rim: dislocation


def no_contact() -> ContactState:
    """The head does not reach the glenoid sphere: nothing loaded."""
    zero = np.zeros(3)
    return ContactState(zero, zero.copy(), np.zeros((3, 3)), np.zeros((3, 3)), 0.0, 0.0, 0.0,
                        zero.copy(), 0, False, False)


def evaluate_contact(params: ContactParameters, head_position, head_velocity,
                     angular_velocity) -> ContactState:
    """Contact wrench, Jacobians and summary measures (eq. 5 integrated over the cap).

    head_position r_HH, head_velocity v and humerus angular velocity omega (relative to the
    scapula) are 3-vectors in J.
    """
    centre = np.asarray(head_position, dtype=float)
    velocity = np.asarray(head_velocity, dtype=float)
    omega = np.asarray(angular_velocity, dtype=float)
    r_h, r_g = params.humeral_head_radius, params.glenoid_radius
    distance = math.sqrt(centre @ centre)
    half_angle = cap_half_angle(distance, r_h, r_g)
    if half_angle == 0.0:
        return no_contact()
    axis = centre / distance
    outside = not inside_fossa(axis, r_g, params.rim_half_axis_anterior,
                               params.rim_half_axis_superior)

    rings = int(params.surface_resolution)
    samples = sample_cap(axis, half_angle, r_h, rings, AZIMUTHS_PER_RING * rings)
    return integrate_samples(params, centre, velocity, omega, samples, outside)


def integrate_samples(params: ContactParameters, centre, velocity, omega, samples: CapSamples,
                      outside: bool = False) -> ContactState:
    """Eq. 5 summed over head-surface samples (any set: the cap, or the whole head)."""
    r_h, r_g = params.humeral_head_radius, params.glenoid_radius
    arm = r_h * samples.directions                                   # x - r_HH, (3, N)
    points = arm + centre[:, None]
    radius = np.sqrt(points[0] ** 2 + points[1] ** 2 + points[2] ** 2)
    normals = points / radius
    penetration = radius - r_g
    material_velocity = velocity[:, None] + cross(omega, arm)        # v + omega x arm
    rate = (normals * material_velocity).sum(axis=0)
    pressure, dp_du, dp_drate = params.pressure(penetration, rate)
    coverage, coverage_gradient = params.coverage(normals)
    coverage = np.where(penetration > 0.0, coverage, 0.0)

    covered_pressure = coverage * pressure
    load = samples.weights * covered_pressure                        # |f_i| [N]
    force = -(normals @ load)

    # dF/dr: the integrand's derivative at fixed head direction m (Leibniz, module doc).
    drate_dr = (material_velocity - rate * normals) / radius
    weighted_coverage = samples.weights * coverage
    dload_dr = (weighted_coverage * dp_du) * normals + (weighted_coverage * dp_drate) * drate_dr
    if coverage_gradient is not None:
        tangent_gradient = coverage_gradient - (coverage_gradient * normals).sum(axis=0) * normals
        dload_dr += (samples.weights * pressure / radius) * tangent_gradient
    tangential = load / radius
    stiffness = -(normals @ dload_dr.T + tangential.sum() * np.eye(3)
                  - (normals * tangential) @ normals.T)
    damping = -(normals * (weighted_coverage * dp_drate)) @ normals.T

    covered = coverage > 0.0
    peak_strain = float(penetration[covered].max()) / params.cartilage_thickness \
        if covered.any() else 0.0
    magnitude = math.sqrt(force @ force)
    return ContactState(
        force=force,
        moment=-cross(centre, force),
        stiffness=stiffness,
        damping=damping,
        contact_area=float(samples.weights @ coverage),
        peak_pressure=float(covered_pressure.max()),
        peak_strain=peak_strain,
        center_of_pressure=-r_g * force / magnitude if magnitude > 0.0 else np.zeros(3),
        contact_point_count=int(np.count_nonzero(load)),
        overcompressed=bool(peak_strain > params.strain_limit),
        outside_fossa=outside,
    )


class PressureGrid:
    """Pressure [Pa] on a size x size grid of glenoid points, spaced `spacing` in x_J, y_J.

    Row i runs inferior -> superior (y_J), column j posterior -> anterior (x_J), both
    centred on the fossa's deepest point; points off the glenoid sphere read 0. The head
    surface point on each glenoid normal is found by intersecting the ray with the head.
    The grid's normals and rim coverage depend on the parameters only: computed once.
    """

    def __init__(self, params: ContactParameters, spacing: float, size: int):
        self.params, self.size = params, size
        offsets = spacing * (np.arange(size) - (size - 1) / 2.0)
        anterior, superior = np.meshgrid(offsets, offsets)        # [i, j] = (x_j, y_i)
        r_g = params.glenoid_radius
        depth_sq = (r_g ** 2 - anterior ** 2 - superior ** 2).reshape(-1)
        self.on_sphere = depth_sq > 0.0
        self.normals = np.stack([anterior.reshape(-1), superior.reshape(-1),
                                 -np.sqrt(np.where(self.on_sphere, depth_sq, 0.0))]) / r_g
        self.coverage, _ = params.coverage(self.normals)

    def __call__(self, head_position, head_velocity, angular_velocity) -> np.ndarray:
        params, normals = self.params, self.normals
        centre = np.asarray(head_position, dtype=float)
        along = centre @ normals
        reach = along + np.sqrt(np.maximum(along ** 2 - centre @ centre
                                           + params.humeral_head_radius ** 2, 0.0))
        arm = reach * normals - centre[:, None]
        material_velocity = (np.asarray(head_velocity, float)[:, None]       # v + omega x arm
                             + cross(np.asarray(angular_velocity, float), arm))
        pressure, _, _ = params.pressure(reach - params.glenoid_radius,
                                         (normals * material_velocity).sum(axis=0))
        return np.where(self.on_sphere, pressure * self.coverage, 0.0).reshape(self.size,
                                                                               self.size)
