"""Compiled eq. 5: the contact wrench with K and D, and the pressure grid (numba kernels).

The same arithmetic as the numpy reference in `contact.py`, `patch.py`, `pressure.py` and
`fossa.py` (which stay the readable definition and the tests' oracle), written as loops
over the cap samples so that one call evaluates everything without temporary arrays.
Outputs agree with the reference to rounding (the reference sums through BLAS).

`CompiledContact` is what the FMU uses: the parameters packed once, the Gauss rule of the
cap cached, and `ContactState`s built from the kernel's packed output.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.jit import njit
from .contact import AZIMUTHS_PER_RING, ContactParameters, ContactState, PressureGrid
from .patch import unit_rule

# packed parameters
(HEAD_RADIUS, GLENOID_RADIUS, THICKNESS, MODULUS, DAMPING, STRAIN_LIMIT, ONSET, RIM_SUPERIOR,
 RIM_ANTERIOR, RIM_WIDTH) = range(10)
# packed outputs
FORCE, MOMENT, STIFFNESS, DAMPING_MATRIX = 0, 3, 6, 15
AREA, PEAK_PRESSURE, PEAK_STRAIN, CENTRE_OF_PRESSURE = 24, 25, 26, 27
POINT_COUNT, OVERCOMPRESSED, OUTSIDE, OUTPUT_SIZE = 30, 31, 32, 33


def pack(params: ContactParameters) -> np.ndarray:
    return np.array([params.humeral_head_radius, params.glenoid_radius,
                     params.cartilage_thickness, params.aggregate_modulus,
                     params.damping_coefficient, params.strain_limit, params.onset_depth,
                     params.rim_half_axis_superior, params.rim_half_axis_anterior,
                     params.rim_transition_width])


@njit(inline="always")
def smooth_step(x):
    """`pressure.smooth_step` on a scalar: (value, slope)."""
    t = min(max(x, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)


@njit(inline="always")
def pressure_at(p, penetration, rate):
    """`pressure.contact_pressure` on scalars: (p, dp/du, dp/du_dot)."""
    strain = max(penetration, 0.0) / p[THICKNESS]
    capped = min(strain, p[STRAIN_LIMIT])
    slope_per_strain = p[MODULUS] / (1.0 - capped)
    elastic = -p[MODULUS] * math.log1p(-capped) + slope_per_strain * (strain - capped)
    elastic_slope = slope_per_strain / p[THICKNESS] if penetration > 0.0 else 0.0
    onset, onset_slope = smooth_step(penetration / p[ONSET])
    viscous = p[DAMPING] * rate
    pressure = elastic + viscous * onset
    if pressure > 0.0:
        return (pressure, elastic_slope + viscous * onset_slope / p[ONSET],
                p[DAMPING] * onset)
    return 0.0, 0.0, 0.0


@njit(inline="always")
def coverage_at(p, nx, ny, nz):
    """`fossa.cartilage_coverage` along one normal: (coverage, d/dn_x, d/dn_y)."""
    facing = nz < 0.0
    anterior, superior = p[RIM_ANTERIOR], p[RIM_SUPERIOR]
    if anterior <= 0.0 or superior <= 0.0:
        return (1.0 if facing else 0.0), 0.0, 0.0
    r_g = p[GLENOID_RADIUS]
    scaled_x = r_g * nx / anterior
    scaled_y = r_g * ny / superior
    rim_radius = math.sqrt(scaled_x ** 2 + scaled_y ** 2)
    width = p[RIM_WIDTH] / min(anterior, superior)
    ramp, ramp_slope = smooth_step((1.0 - rim_radius) / width)
    if not facing:
        return 0.0, 0.0, 0.0
    safe_radius = rim_radius if rim_radius > 0.0 else 1.0
    slope = -ramp_slope / width / safe_radius
    return ramp, slope * scaled_x * r_g / anterior, slope * scaled_y * r_g / superior


@njit
def evaluate(p, ring, cos_b, sin_b, unit_weight, centre, velocity, omega, out):
    """`contact.evaluate_contact` into the packed `out` (zeros when there is no contact)."""
    out[:] = 0.0
    r_h, r_g = p[HEAD_RADIUS], p[GLENOID_RADIUS]
    cx, cy, cz = centre[0], centre[1], centre[2]
    vx, vy, vz = velocity[0], velocity[1], velocity[2]
    wx, wy, wz = omega[0], omega[1], omega[2]
    distance = math.sqrt(cx * cx + cy * cy + cz * cz)
    if distance <= 0.0:
        return
    cos_alpha = (r_g ** 2 - r_h ** 2 - distance ** 2) / (2.0 * r_h * distance)
    half_angle = math.acos(min(max(cos_alpha, -1.0), 1.0))
    if half_angle == 0.0:
        return
    ax, ay, az = cx / distance, cy / distance, cz / distance
    if az >= 0.0:
        outside = True
    elif p[RIM_ANTERIOR] <= 0.0 or p[RIM_SUPERIOR] <= 0.0:
        outside = False
    else:
        outside = not ((r_g * ax / p[RIM_ANTERIOR]) ** 2
                       + (r_g * ay / p[RIM_SUPERIOR]) ** 2) <= 1.0
    if abs(ax) < 0.9:                       # patch.orthonormal_frame
        norm = math.sqrt(ay * ay + az * az)
        fx, fy, fz = 0.0, az / norm, -ay / norm
    else:
        norm = math.sqrt(ax * ax + az * az)
        fx, fy, fz = -az / norm, 0.0, ax / norm
    sx, sy, sz = ay * fz - az * fy, az * fx - ax * fz, ax * fy - ay * fx
    area_scale = r_h ** 2 * half_angle

    force = np.zeros(3)
    stiffness = np.zeros((3, 3))
    damping = np.zeros((3, 3))
    tangential_sum = area = peak_pressure = 0.0
    deepest = -np.inf
    covered_any = False
    count = 0
    for k in range(ring.size + 1):
        if k == 0:                          # the pole: weight 0, carries the peaks
            mx, my, mz, weight = ax, ay, az, 0.0
        else:
            alpha = half_angle * ring[k - 1]
            cos_a, sin_a = math.cos(alpha), math.sin(alpha)
            mx = ax * cos_a + fx * (sin_a * cos_b[k - 1]) + sx * (sin_a * sin_b[k - 1])
            my = ay * cos_a + fy * (sin_a * cos_b[k - 1]) + sy * (sin_a * sin_b[k - 1])
            mz = az * cos_a + fz * (sin_a * cos_b[k - 1]) + sz * (sin_a * sin_b[k - 1])
            weight = area_scale * unit_weight[k - 1] * sin_a
        armx, army, armz = r_h * mx, r_h * my, r_h * mz
        px, py, pz = armx + cx, army + cy, armz + cz
        radius = math.sqrt(px ** 2 + py ** 2 + pz ** 2)
        nx, ny, nz = px / radius, py / radius, pz / radius
        penetration = radius - r_g
        ux = vx + (wy * armz - wz * army)
        uy = vy + (wz * armx - wx * armz)
        uz = vz + (wx * army - wy * armx)
        rate = nx * ux + ny * uy + nz * uz
        pressure, dp_du, dp_drate = pressure_at(p, penetration, rate)
        coverage, gradient_x, gradient_y = coverage_at(p, nx, ny, nz)
        if not penetration > 0.0:
            coverage = 0.0
        covered_pressure = coverage * pressure
        load = weight * covered_pressure
        force[0] -= nx * load
        force[1] -= ny * load
        force[2] -= nz * load
        weighted_coverage = weight * coverage
        elastic = weighted_coverage * dp_du
        viscous = weighted_coverage * dp_drate
        drate_x = (ux - rate * nx) / radius
        drate_y = (uy - rate * ny) / radius
        drate_z = (uz - rate * nz) / radius
        dload_x = elastic * nx + viscous * drate_x
        dload_y = elastic * ny + viscous * drate_y
        dload_z = elastic * nz + viscous * drate_z
        rim_factor = weight * pressure / radius
        if rim_factor != 0.0 and (gradient_x != 0.0 or gradient_y != 0.0):
            along = gradient_x * nx + gradient_y * ny
            dload_x += rim_factor * (gradient_x - along * nx)
            dload_y += rim_factor * (gradient_y - along * ny)
            dload_z += rim_factor * (0.0 - along * nz)
        normal = (nx, ny, nz)
        dload = (dload_x, dload_y, dload_z)
        tangential = load / radius
        tangential_sum += tangential
        for i in range(3):
            for j in range(3):
                stiffness[i, j] += (normal[i] * dload[j]
                                    - normal[i] * tangential * normal[j])
                damping[i, j] += normal[i] * viscous * normal[j]
        area += weight * coverage
        if covered_pressure > peak_pressure:
            peak_pressure = covered_pressure
        if coverage > 0.0:
            covered_any = True
            deepest = max(deepest, penetration)
        if load != 0.0:
            count += 1

    out[FORCE:FORCE + 3] = force
    out[MOMENT] = -(cy * force[2] - cz * force[1])
    out[MOMENT + 1] = -(cz * force[0] - cx * force[2])
    out[MOMENT + 2] = -(cx * force[1] - cy * force[0])
    for i in range(3):
        stiffness[i, i] += tangential_sum
        for j in range(3):
            out[STIFFNESS + 3 * i + j] = -stiffness[i, j]
            out[DAMPING_MATRIX + 3 * i + j] = -damping[i, j]
    peak_strain = deepest / p[THICKNESS] if covered_any else 0.0
    out[AREA], out[PEAK_PRESSURE], out[PEAK_STRAIN] = area, peak_pressure, peak_strain
    magnitude = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
    if magnitude > 0.0:
        for i in range(3):
            out[CENTRE_OF_PRESSURE + i] = -r_g * force[i] / magnitude
    out[POINT_COUNT] = count
    out[OVERCOMPRESSED] = 1.0 if peak_strain > p[STRAIN_LIMIT] else 0.0
    out[OUTSIDE] = 1.0 if outside else 0.0


@njit
def pressure_grid(p, normals, on_sphere, coverage, centre, velocity, omega, out):
    """`contact.PressureGrid.__call__` into `out` (flat, row-major)."""
    r_h, r_g = p[HEAD_RADIUS], p[GLENOID_RADIUS]
    cx, cy, cz = centre[0], centre[1], centre[2]
    distance_sq = cx * cx + cy * cy + cz * cz
    for k in range(out.size):
        nx, ny, nz = normals[0, k], normals[1, k], normals[2, k]
        along = cx * nx + cy * ny + cz * nz
        reach = along + math.sqrt(max(along ** 2 - distance_sq + r_h ** 2, 0.0))
        armx, army, armz = reach * nx - cx, reach * ny - cy, reach * nz - cz
        ux = velocity[0] + (omega[1] * armz - omega[2] * army)
        uy = velocity[1] + (omega[2] * armx - omega[0] * armz)
        uz = velocity[2] + (omega[0] * army - omega[1] * armx)
        pressure, _, _ = pressure_at(p, reach - r_g, nx * ux + ny * uy + nz * uz)
        out[k] = pressure * coverage[k] if on_sphere[k] else 0.0


class CompiledContact:
    """`evaluate_contact` and `PressureGrid` of one parameter set through the kernels."""

    def __init__(self, params: ContactParameters, grid_spacing: float, grid_size: int):
        self.params, self.packed = params, pack(params)
        rings = int(params.surface_resolution)
        self.rule = tuple(np.ascontiguousarray(a)
                          for a in unit_rule(rings, AZIMUTHS_PER_RING * rings))
        self.out = np.zeros(OUTPUT_SIZE)
        reference = PressureGrid(params, grid_spacing, grid_size)
        self.grid_size = grid_size
        self.grid_normals = np.ascontiguousarray(reference.normals)
        self.grid_on_sphere, self.grid_coverage = reference.on_sphere, reference.coverage
        self.grid_out = np.zeros(grid_size * grid_size)

    def packed_outputs(self, position, velocity, omega) -> np.ndarray:
        """The kernel's packed outputs (see the index constants; a view reused per call)."""
        evaluate(self.packed, *self.rule, np.asarray(position, dtype=float),
                 np.asarray(velocity, dtype=float), np.asarray(omega, dtype=float), self.out)
        return self.out

    def __call__(self, position, velocity, omega) -> ContactState:
        out = self.packed_outputs(position, velocity, omega)
        return ContactState(
            force=out[FORCE:FORCE + 3].copy(), moment=out[MOMENT:MOMENT + 3].copy(),
            stiffness=out[STIFFNESS:STIFFNESS + 9].reshape(3, 3).copy(),
            damping=out[DAMPING_MATRIX:DAMPING_MATRIX + 9].reshape(3, 3).copy(),
            contact_area=float(out[AREA]), peak_pressure=float(out[PEAK_PRESSURE]),
            peak_strain=float(out[PEAK_STRAIN]),
            center_of_pressure=out[CENTRE_OF_PRESSURE:CENTRE_OF_PRESSURE + 3].copy(),
            contact_point_count=int(out[POINT_COUNT]),
            overcompressed=bool(out[OVERCOMPRESSED]), outside_fossa=bool(out[OUTSIDE]))

    def grid(self, position, velocity, omega) -> np.ndarray:
        """Pressure grid [Pa], (size, size) as `PressureGrid` returns it."""
        pressure_grid(self.packed, self.grid_normals, self.grid_on_sphere, self.grid_coverage,
                      np.asarray(position, dtype=float), np.asarray(velocity, dtype=float),
                      np.asarray(omega, dtype=float), self.grid_out)
        return self.grid_out.reshape(self.grid_size, self.grid_size).copy()
