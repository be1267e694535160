"""The cartilage contact of paper eq. 5: wrench, Jacobians, summary measures, pressure grid.

The one implementation of the contact's formulas (numba kernels; `HHT_NO_JIT=1` runs the
same code as plain Python). SI units, all vectors in the joint frame J.

Geometry (paper §2.4, DESIGN §2). The head is a rigid sphere (radius r_h, centre r_HH),
the glenoid a sphere (radius r_g, centre at the origin of J) covered by a deformable layer
of thickness b. A head surface point x = r_HH + r_h m (m a unit vector) penetrates by
u = |x| - r_g at the material rate du/dt = n . (v + omega x r_h m), n = x / |x| the outward
glenoid normal. The penetrating points (the intersection of the two quadrics, Wilf & Manor
1993) form the cap about e = r_HH / D, D = |r_HH|, of half-angle alpha_0:

    m . e > cos(alpha_0) = (r_g^2 - r_h^2 - D^2) / (2 r_h D).

Pressure (eq. 5, Blankevoort et al. 1991, with the corrections of DESIGN §2):

    p = -s ln(1 - u/b) + c du/dt H(u / u_on)       for u > 0, clamped at p >= 0,

s the aggregate modulus, c the damping coefficient, H the C1 step 3t^2 - 2t^3 over the
onset depth u_on; past the strain limit eps_L the log law continues C1-linearly.

Coverage. Cartilage covers the glenoid half z_J < 0; with a rim, only the normals whose
x_J-y_J projection lies inside the ellipse of half axes (anterior, superior), thinning to
nothing over `rim_transition_width` inside it (a C1 ramp c(n)).

Wrench and Jacobians:

    F = -int_cap c(n) p n dA,        M_HH = (x - r_HH) x F = -r_HH x F,
    K = dF/dr_HH = -int_cap [n d(c p)/dr^T + (c p / |x|)(I - n n^T)] dA,
    D = dF/dv    = -int_cap c dp/d(du/dt) n n^T dA,

with d(c p)/dr = c dp/du n + c dp/d(du/dt) (U - (du/dt) n)/|x| + p (I - n n^T) grad c / |x|,
U = v + omega x r_h m. The integral runs over head directions m, fixed while r_HH varies,
and its integrand vanishes on the moving cap boundary (p = 0 at u = 0): by Leibniz' rule
K and D are the quadrature of the integrand's derivative, exact up to F's own quadrature
error. Quadrature: Gauss-Legendre rings in alpha on exactly [0, alpha_0] (spectral where
the integrand is smooth) times equally spaced azimuths beta; a pole sample of weight 0
carries the peak values.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.jit import njit
from .contact import AZIMUTHS_PER_RING, ContactParameters, ContactState

PARAMETERS = np.dtype([(name, np.float64) for name in (
    "humeral_head_radius", "glenoid_radius", "cartilage_thickness", "aggregate_modulus",
    "damping_coefficient", "strain_limit", "onset_depth", "rim_half_axis_superior",
    "rim_half_axis_anterior", "rim_transition_width")])
# the cap's tensor rule: Gauss-Legendre rings alpha = alpha_0 node, weights per unit
# alpha_0 r_h^2 (times 2 pi / azimuths), and equally spaced azimuths beta
RINGS = np.dtype([("node", np.float64), ("weight", np.float64)])
AZIMUTHS = np.dtype([("cos", np.float64), ("sin", np.float64)])
# everything the contact outputs, named as the FMU's variables (all float64: one flat view)
OUTPUTS = np.dtype([
    ("contact_force", np.float64, 3), ("contact_moment", np.float64, 3),
    ("contact_stiffness", np.float64, (3, 3)), ("contact_damping", np.float64, (3, 3)),
    ("contact_area", np.float64), ("peak_pressure", np.float64), ("peak_strain", np.float64),
    ("center_of_pressure", np.float64, 3), ("contact_point_count", np.float64),
    ("overcompressed", np.float64), ("outside_fossa", np.float64)])


def parameter_record(params: ContactParameters) -> np.ndarray:
    """`params` as a one-element PARAMETERS array (what the kernels read)."""
    return np.array([tuple(getattr(params, name) for name in PARAMETERS.names)], PARAMETERS)


def cap_rule(rings: int, azimuths: int) -> tuple[np.ndarray, np.ndarray]:
    """The cap's rule: RINGS, Gauss-Legendre in s = alpha / alpha_0 on [0, 1] (weights
    times 2 pi / azimuths), and AZIMUTHS, `azimuths` midpoints in beta. The sin(alpha)
    factor and the alpha_0 r_h^2 scale of dA are applied per pose."""
    nodes, weights = np.polynomial.legendre.leggauss(rings)
    ring_rule = np.empty(rings, RINGS)
    ring_rule["node"] = 0.5 * (nodes + 1.0)
    ring_rule["weight"] = np.pi * weights / azimuths
    beta = 2.0 * np.pi * (np.arange(azimuths) + 0.5) / azimuths
    azimuth_rule = np.empty(azimuths, AZIMUTHS)
    azimuth_rule["cos"], azimuth_rule["sin"] = np.cos(beta), np.sin(beta)
    return ring_rule, azimuth_rule


@njit
def smooth_step(x):
    """C1 Heaviside: 0 for x <= 0, 3x^2 - 2x^3 on [0, 1], 1 for x >= 1; (value, slope)."""
    t = min(max(x, 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t)


@njit
def contact_pressure(p, penetration, rate):
    """Eq. 5 at penetration u [m] and rate du/dt [m/s]: (p [Pa], dp/du, dp/d(du/dt)).

    Elastic -s ln(1 - u/b), continued C1-linearly past the strain limit; viscous c du/dt
    switched on over the onset depth; no adhesion (p and its slopes 0 where p would be < 0).
    """
    thickness, modulus = p["cartilage_thickness"], p["aggregate_modulus"]
    strain = max(penetration, 0.0) / thickness
    capped = min(strain, p["strain_limit"])
    slope_per_strain = modulus / (1.0 - capped)
    elastic = -modulus * math.log1p(-capped) + slope_per_strain * (strain - capped)
    elastic_slope = slope_per_strain / thickness if penetration > 0.0 else 0.0
    onset, onset_slope = smooth_step(penetration / p["onset_depth"])
    viscous = p["damping_coefficient"] * rate
    pressure = elastic + viscous * onset
    if pressure > 0.0:
        return (pressure, elastic_slope + viscous * onset_slope / p["onset_depth"],
                p["damping_coefficient"] * onset)
    return 0.0, 0.0, 0.0


@njit
def cartilage_coverage(p, nx, ny, nz):
    """Cartilage fraction along the outward glenoid normal n: (c, dc/dn_x, dc/dn_y)."""
    if not nz < 0.0:
        return 0.0, 0.0, 0.0
    anterior, superior = p["rim_half_axis_anterior"], p["rim_half_axis_superior"]
    if anterior <= 0.0 or superior <= 0.0:
        return 1.0, 0.0, 0.0
    r_g = p["glenoid_radius"]
    scaled_x, scaled_y = r_g * nx / anterior, r_g * ny / superior
    rim_radius = math.sqrt(scaled_x ** 2 + scaled_y ** 2)           # 1 on the rim
    width = p["rim_transition_width"] / min(anterior, superior)
    ramp, ramp_slope = smooth_step((1.0 - rim_radius) / width)
    slope = -ramp_slope / width / (rim_radius if rim_radius > 0.0 else 1.0)
    return ramp, slope * scaled_x * r_g / anterior, slope * scaled_y * r_g / superior


@njit
def inside_fossa(p, ex, ey, ez):
    """Is the glenoid point along unit e cartilage-covered (rim inclusive)?"""
    if ez >= 0.0:
        return False
    anterior, superior = p["rim_half_axis_anterior"], p["rim_half_axis_superior"]
    if anterior <= 0.0 or superior <= 0.0:
        return True
    r_g = p["glenoid_radius"]
    return (r_g * ex / anterior) ** 2 + (r_g * ey / superior) ** 2 <= 1.0


@njit
def evaluate(parameters, rings, azimuths, centre, velocity, omega, outputs):
    """Eq. 5 over the cap at head centre r_HH, velocity v and humerus angular velocity omega
    (relative to the scapula), with the rule of `cap_rule`, into the OUTPUTS record
    `outputs[0]` (zeros without contact)."""
    p, out = parameters[0], outputs[0]
    r_h, r_g = p["humeral_head_radius"], p["glenoid_radius"]
    cx, cy, cz = centre[0], centre[1], centre[2]
    vx, vy, vz = velocity[0], velocity[1], velocity[2]
    wx, wy, wz = omega[0], omega[1], omega[2]
    force, stiffness, damping = (out["contact_force"], out["contact_stiffness"],
                                 out["contact_damping"])
    for i in range(3):
        force[i] = 0.0
        for j in range(3):
            stiffness[i, j] = damping[i, j] = 0.0
    area = peak_pressure = tangential_sum = 0.0
    deepest = -math.inf
    count = 0
    outside = False
    distance = math.sqrt(cx * cx + cy * cy + cz * cz)
    half_angle = 0.0
    if distance > 0.0:
        cos_half_angle = (r_g ** 2 - r_h ** 2 - distance ** 2) / (2.0 * r_h * distance)
        half_angle = math.acos(min(max(cos_half_angle, -1.0), 1.0))
    if half_angle > 0.0:
        ex, ey, ez = cx / distance, cy / distance, cz / distance       # the cap's axis e
        outside = not inside_fossa(p, ex, ey, ez)
        if abs(ex) < 0.9:                   # f = e x (1, 0, 0) normalised, s = e x f
            norm = math.sqrt(ey * ey + ez * ez)
            fx, fy, fz = 0.0, ez / norm, -ey / norm
        else:                               # f = e x (0, 1, 0) normalised
            norm = math.sqrt(ex * ex + ez * ez)
            fx, fy, fz = -ez / norm, 0.0, ex / norm
        sx, sy, sz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
        cos_a, sin_a, weight = 1.0, 0.0, 0.0        # the pole first: m = e, weight 0
        cos_b, sin_b = 1.0, 0.0
        for k in range(1 + rings.size * azimuths.size):
            if k > 0:                               # m at (alpha, beta), dA [m^2]
                ring, azimuth = divmod(k - 1, azimuths.size)
                if azimuth == 0:
                    alpha = half_angle * rings[ring]["node"]
                    cos_a, sin_a = math.cos(alpha), math.sin(alpha)
                    weight = r_h ** 2 * half_angle * rings[ring]["weight"] * sin_a
                cos_b, sin_b = azimuths[azimuth]["cos"], azimuths[azimuth]["sin"]
            mx = ex * cos_a + (fx * cos_b + sx * sin_b) * sin_a
            my = ey * cos_a + (fy * cos_b + sy * sin_b) * sin_a
            mz = ez * cos_a + (fz * cos_b + sz * sin_b) * sin_a
            armx, army, armz = r_h * mx, r_h * my, r_h * mz                 # x - r_HH
            px, py, pz = armx + cx, army + cy, armz + cz
            radius = math.sqrt(px ** 2 + py ** 2 + pz ** 2)
            nx, ny, nz = px / radius, py / radius, pz / radius
            penetration = radius - r_g
            ux = vx + (wy * armz - wz * army)                               # U = v + w x arm
            uy = vy + (wz * armx - wx * armz)
            uz = vz + (wx * army - wy * armx)
            rate = nx * ux + ny * uy + nz * uz
            pressure, dp_du, dp_drate = contact_pressure(p, penetration, rate)
            coverage, gradient_x, gradient_y = cartilage_coverage(p, nx, ny, nz)
            if not penetration > 0.0:
                coverage = 0.0
            covered_pressure = coverage * pressure
            load = weight * covered_pressure                                # |f_k| [N]
            elastic = weight * coverage * dp_du
            viscous = weight * coverage * dp_drate
            # d load / dr_HH: through u, through du/dt, and through the rim's c(n)
            dload_x = elastic * nx + viscous * (ux - rate * nx) / radius
            dload_y = elastic * ny + viscous * (uy - rate * ny) / radius
            dload_z = elastic * nz + viscous * (uz - rate * nz) / radius
            rim_factor = weight * pressure / radius
            if rim_factor != 0.0 and (gradient_x != 0.0 or gradient_y != 0.0):
                along = gradient_x * nx + gradient_y * ny
                dload_x += rim_factor * (gradient_x - along * nx)
                dload_y += rim_factor * (gradient_y - along * ny)
                dload_z -= rim_factor * along * nz
            tangential = load / radius                                      # c p dA / |x|
            tangential_sum += tangential
            normal, dload = (nx, ny, nz), (dload_x, dload_y, dload_z)
            for i in range(3):
                force[i] -= normal[i] * load
                for j in range(3):
                    stiffness[i, j] -= normal[i] * (dload[j] - tangential * normal[j])
                    damping[i, j] -= normal[i] * viscous * normal[j]
            area += weight * coverage
            peak_pressure = max(peak_pressure, covered_pressure)
            if coverage > 0.0:
                deepest = max(deepest, penetration)
            if load != 0.0:
                count += 1
        for i in range(3):
            stiffness[i, i] -= tangential_sum
    moment = out["contact_moment"]                                          # -r_HH x F
    moment[0] = -(cy * force[2] - cz * force[1])
    moment[1] = -(cz * force[0] - cx * force[2])
    moment[2] = -(cx * force[1] - cy * force[0])
    peak_strain = deepest / p["cartilage_thickness"] if deepest > -math.inf else 0.0
    out["contact_area"], out["peak_pressure"], out["peak_strain"] = (area, peak_pressure,
                                                                     peak_strain)
    magnitude = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
    centre_of_pressure = out["center_of_pressure"]          # F's line of action on the glenoid
    for i in range(3):
        centre_of_pressure[i] = -r_g * force[i] / magnitude if magnitude > 0.0 else 0.0
    out["contact_point_count"] = count
    out["overcompressed"] = 1.0 if peak_strain > p["strain_limit"] else 0.0
    out["outside_fossa"] = 1.0 if outside else 0.0


def grid_points(p, spacing: float, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The pressure grid's points on the glenoid sphere, [i, j] at (x_J, y_J) = spacing x
    (j, i) about the fossa's deepest point (rows inferior -> superior, columns posterior ->
    anterior): their outward normals (size, size, 3) and cartilage coverage (size, size;
    0 off the sphere). Made once per parameter set (the kernel uncompiled)."""
    normals, coverage = np.zeros((size, size, 3)), np.zeros((size, size))
    r_g = p["glenoid_radius"]
    offsets = spacing * (np.arange(size) - (size - 1) / 2.0)
    for i, y in enumerate(offsets):
        for j, x in enumerate(offsets):
            depth_sq = r_g ** 2 - x * x - y * y
            if depth_sq > 0.0:
                normals[i, j] = x / r_g, y / r_g, -np.sqrt(depth_sq) / r_g
                coverage[i, j] = cartilage_coverage.py_func(p, *normals[i, j])[0]
    return normals, coverage


@njit
def pressure_grid(parameters, normals, coverage, centre, velocity, omega, grid):
    """Eq. 5 pressure [Pa] at the glenoid points of `grid_points` into `grid`. The head
    surface point on a glenoid normal n is where the ray t n meets the head sphere (the
    outer root of |t n - r_HH| = r_h), moving at U = v + omega x (t n - r_HH)."""
    p = parameters[0]
    r_h, r_g = p["humeral_head_radius"], p["glenoid_radius"]
    cx, cy, cz = centre[0], centre[1], centre[2]
    distance_sq = cx * cx + cy * cy + cz * cz
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if coverage[i, j] == 0.0:
                grid[i, j] = 0.0
                continue
            nx, ny, nz = normals[i, j, 0], normals[i, j, 1], normals[i, j, 2]
            along = cx * nx + cy * ny + cz * nz
            reach = along + math.sqrt(max(along ** 2 - distance_sq + r_h ** 2, 0.0))
            armx, army, armz = reach * nx - cx, reach * ny - cy, reach * nz - cz
            ux = velocity[0] + (omega[1] * armz - omega[2] * army)
            uy = velocity[1] + (omega[2] * armx - omega[0] * armz)
            uz = velocity[2] + (omega[0] * army - omega[1] * armx)
            pressure, _, _ = contact_pressure(p, reach - r_g, nx * ux + ny * uy + nz * uz)
            grid[i, j] = pressure * coverage[i, j]


def vector(values) -> np.ndarray:
    """A new C-contiguous, writable float64 array: the one argument type the kernels are
    compiled for, whatever the caller passes (a tuple, a strided or read-only view)."""
    return np.array(values, dtype=np.float64)


class CompiledContact:
    """The kernels for one parameter set: the parameters, the cap's rule and the output
    buffers made once; `ContactState`s, the flat outputs and the pressure grid."""

    def __init__(self, params: ContactParameters, grid_spacing: float = 0.004,
                 grid_size: int = 9):
        self.params, self.parameters = params, parameter_record(params)
        rings = int(params.surface_resolution)
        self.rings, self.azimuths = cap_rule(rings, AZIMUTHS_PER_RING * rings)
        self.outputs = np.zeros(1, OUTPUTS)
        self.flat_outputs = self.outputs.view(np.float64)      # OUTPUTS' fields in order
        self.fields = {name: self.outputs[name].reshape(OUTPUTS[name].shape)   # views
                       for name in OUTPUTS.names}
        self.grid_normals, self.grid_coverage = grid_points(self.parameters[0], grid_spacing,
                                                             grid_size)
        self.pressure = np.zeros((grid_size, grid_size))

    def evaluate(self, position, velocity, omega) -> None:
        """Evaluate at the head state into `outputs` (`fields`, `flat_outputs`)."""
        evaluate(self.parameters, self.rings, self.azimuths, vector(position), vector(velocity),
                 vector(omega), self.outputs)

    def __call__(self, position, velocity, omega) -> ContactState:
        self.evaluate(position, velocity, omega)
        out = self.fields
        return ContactState(
            force=out["contact_force"].copy(), moment=out["contact_moment"].copy(),
            stiffness=out["contact_stiffness"].copy(), damping=out["contact_damping"].copy(),
            contact_area=float(out["contact_area"]),
            peak_pressure=float(out["peak_pressure"]), peak_strain=float(out["peak_strain"]),
            center_of_pressure=out["center_of_pressure"].copy(),
            contact_point_count=int(out["contact_point_count"]),
            overcompressed=bool(out["overcompressed"]),
            outside_fossa=bool(out["outside_fossa"]))

    def grid(self, position, velocity, omega) -> np.ndarray:
        """Pressure grid [Pa], (size, size), a copy."""
        pressure_grid(self.parameters, self.grid_normals, self.grid_coverage, vector(position),
                      vector(velocity), vector(omega), self.pressure)
        return self.pressure.copy()
