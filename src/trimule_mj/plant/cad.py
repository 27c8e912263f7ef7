"""The cad plant: the same robot with limbs and platform that are not axisymmetric.

The nominal plant gives every link the paper's Table 2 inertia, diagonal with Ixx = Iyy and
the centre of mass on the link axis (the paper's assumption 3), so it equals the analytic
model to round-off. A machined limb is not like that: its servomotor sits beside the ball
screw, a guide carriage keeps the nut from turning, the platform carries the C-axis motor
beside the C axis. :class:`CadPlant` states those parts as uniform solids (size, mass, place)
and builds each affected body's inertial from them by the parallel-axis theorem.

Each cad body keeps its Table 2 mass and the axial station of its nominal centre of mass:
the solids' mass is taken out of the Table 2 part (they were in its total, smeared onto the
axis), the rest (the *core*) keeps the part's shape at the reduced mass and moves along the
axis so that the whole body's centre of mass stays at the nominal station. What changes is
only what the axisymmetric model cannot hold: products of inertia, a centre of mass off the
axis, and a larger axial inertia. The kinematic tree, joints, equalities and drives are the
nominal plant's; the generator (:func:`trimule_mj.plant.mjcf.build_mjcf`) only swaps the
``<inertial>`` elements and adds a visual geom per solid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from trimule_mj.parameters import TRIMULE, Part, TriMuleParameters


@dataclass(frozen=True)
class Solid:
    """A uniform solid rigidly attached to a body, its axes along the body's.

    Attributes:
        name: geom name in the MJCF (one per solid per body).
        shape: "cylinder" (axis along the body's z) or "box".
        size: cylinder (radius, length) or box edge lengths (x, y, z) (m).
        mass: its mass (kg).
        pos: its centre in the body frame (m).
        rgba: colour of its visual geom.
    """

    name: str
    shape: Literal["cylinder", "box"]
    size: tuple[float, ...]
    mass: float
    pos: tuple[float, float, float]
    rgba: str = "0.25 0.27 0.30 1"

    @property
    def volume(self) -> float:
        """Its volume (m^3)."""
        if self.shape == "cylinder":
            radius, length = self.size
            return float(np.pi * radius**2 * length)
        return float(np.prod(self.size))

    def inertia(self) -> np.ndarray:
        """(3, 3) inertia about its own centre (kg m^2), uniform density.

        .. math::
            I_{cyl} = \\mathrm{diag}\\big(\\tfrac{m}{12}(3r^2 + L^2), \\tfrac{m}{12}(3r^2 + L^2),
            \\tfrac{m}{2} r^2\\big), \\quad
            I_{box} = \\tfrac{m}{12}\\,\\mathrm{diag}(b^2 + c^2, a^2 + c^2, a^2 + b^2)
        """
        m = self.mass
        if self.shape == "cylinder":
            r, length = self.size
            transverse = m * (3 * r**2 + length**2) / 12
            return np.diag([transverse, transverse, m * r**2 / 2])
        a, b, c = self.size
        return np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2]) * (m / 12)


@dataclass(frozen=True)
class Inertial:
    """A body's inertial: mass (kg), centre of mass (m) and inertia about it (kg m^2), in the
    body frame; the inertia is a full symmetric (3, 3) matrix."""

    mass: float
    pos: np.ndarray
    inertia: np.ndarray

    @property
    def fullinertia(self) -> np.ndarray:
        """MJCF ``fullinertia`` order: Ixx, Iyy, Izz, Ixy, Ixz, Iyz (kg m^2)."""
        i = self.inertia
        return np.array([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])


def composite(parts: list[tuple[float, npt.ArrayLike, npt.ArrayLike]]) -> Inertial:
    """Mass, centre of mass and inertia of rigidly joined parts (parallel-axis theorem).

    .. math::
        m = \\sum_k m_k, \\quad c = \\frac{1}{m} \\sum_k m_k c_k, \\quad
        I = \\sum_k I_k + m_k \\big(\\lVert d_k \\rVert^2 E - d_k d_k^T\\big), \\; d_k = c_k - c

    Args:
        parts: (mass (kg), centre (m; 3), inertia about that centre (kg m^2; 3 x 3)) each.
    """
    mass = sum(m for m, _, _ in parts)
    centre = np.sum([m * np.asarray(c, float) for m, c, _ in parts], axis=0) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in parts:
        d = np.asarray(c, float) - centre
        inertia += np.asarray(i, float) + m * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(float(mass), centre, inertia)


def cored(part: Part, station: npt.ArrayLike, solids: tuple[Solid, ...]) -> Inertial:
    """A Table 2 part with ``solids`` carved out of its mass and placed where they are.

    The rest, the core, is axisymmetric and on the axis. It takes the part's mass less the
    solids', sits along the axis where the whole keeps the axial coordinate of ``station``
    (the nominal centre of mass, m, body frame), keeps the part's axial radius of gyration,
    and has the transverse inertia T that keeps the whole's mean transverse moment at the
    part's (Table 2 has Ixx = Iyy):

    .. math:: \tfrac{1}{2}(I_{xx} + I_{yy})_{whole} = \tfrac{1}{2}(I_{xx} + I_{yy})_{part}

    so the body differs from the nominal one only by what an axisymmetric model cannot hold:
    products of inertia, Ixx != Iyy, an off-axis centre of mass, a larger Izz.

    Raises:
        ValueError: the solids weigh as much as the part or more, or they alone exceed its
            transverse inertia (no core can make up the rest).
    """
    station = np.asarray(station, float)
    solid_mass = sum(s.mass for s in solids)
    core_mass = part.mass - solid_mass
    if not core_mass > 0:
        raise ValueError(f"solids of {solid_mass} kg leave no core in a {part.mass} kg part")
    axial = part.mass * station[2] - sum(s.mass * s.pos[2] for s in solids)
    core_pos = np.array([station[0], station[1], axial / core_mass])
    core_axial = part.inertia[2] * core_mass / part.mass
    pieces = [(s.mass, s.pos, s.inertia()) for s in solids]
    bare = composite([(core_mass, core_pos, np.diag([0.0, 0.0, core_axial])), *pieces])
    transverse = 0.5 * (part.inertia[0] + part.inertia[1])
    core_transverse = transverse - 0.5 * (bare.inertia[0, 0] + bare.inertia[1, 1])
    if not 2 * core_transverse >= core_axial:
        raise ValueError(
            f"solids alone give a transverse inertia above the part's {transverse} kg m^2"
        )
    core = np.diag([core_transverse, core_transverse, core_axial])
    return composite([(core_mass, core_pos, core), *pieces])


def _unit(v: npt.ArrayLike) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _at(xy: np.ndarray, z: float) -> tuple[float, float, float]:
    """A position (m) from the first two components of xy and the height z."""
    return (float(xy[0]), float(xy[1]), float(z))


@dataclass(frozen=True)
class CadPlant:
    """The stated solids of the cad plant; docs/specification.md section 5.1 ("The cad
    plant") justifies each value. Lengths in m, masses in kg.

    Attributes:
        motor_radius, motor_length, motor_mass: each limb's servomotor, a cylinder: a
            750 W-class AC servomotor (80 mm frame, ~2.4 N m rated), whose catalogue masses
            are 2-3 kg and lengths 0.12-0.15 m without brake.
        screw_housing_radius: outer radius of the screw housing the motor sits beside (the
            nominal plant's visual housing).
        belt_clearance: gap between the motor and the housing.
        motor_rear: the motor's rear face on the limb axis, from the Hooke centre B_i
            (negative: behind it, beside the Hooke yoke).
        belt_case_section, belt_case_overhang, belt_case_mass: the 1:1 timing-belt stage
            behind the motor joining the motor and screw shafts (two pulleys, belt, cover): a
            box of section (across the offset, along the limb) reaching ``belt_case_overhang``
            (pulley radius and wall) beyond each shaft.
        rod_radius: radius of the stretchable link's rod (the nominal visual rod).
        carriage_size, carriage_mass: the anti-rotation guide carriage on the nut end of
            each stretchable link (a size-12 miniature block), a box on the rod.
        rail_linear_mass, rail_size: the profile rail along the passive link (size 15), a
            box (across, radial) along the whole tube.
        passive_tube_radius: outer radius of the passive tube (the nominal visual tube).
        c_motor_radius, c_motor_length, c_motor_mass: the C-axis servomotor on the platform
            beside the C axis (400 W class, 60 mm frame, 1-1.5 kg).
        c_housing_radius: outer radius of the C-axis housing it sits beside.
        platform_half_thickness: the platform plate's half thickness; the C motor hangs
            below it, on the base side.
    """

    motor_radius: float = 0.040
    motor_length: float = 0.140
    motor_mass: float = 2.3
    screw_housing_radius: float = 0.045
    belt_clearance: float = 0.005
    motor_rear: float = -0.045
    belt_case_section: tuple[float, float] = (0.06, 0.03)
    belt_case_overhang: float = 0.03
    belt_case_mass: float = 0.4
    rod_radius: float = 0.022
    carriage_size: tuple[float, float, float] = (0.027, 0.027, 0.045)
    carriage_mass: float = 0.12
    rail_linear_mass: float = 1.45
    rail_size: tuple[float, float] = (0.015, 0.015)
    passive_tube_radius: float = 0.04
    c_motor_radius: float = 0.030
    c_motor_length: float = 0.12
    c_motor_mass: float = 1.2
    c_housing_radius: float = 0.07
    platform_half_thickness: float = 0.02

    @property
    def motor_offset(self) -> float:
        """Distance (m) between the motor axis and the screw axis (the belt's centre distance)."""
        return self.motor_radius + self.belt_clearance + self.screw_housing_radius

    @property
    def c_motor_offset(self) -> float:
        """Distance (m) between the C motor's axis and the C axis."""
        return self.c_motor_radius + self.belt_clearance + self.c_housing_radius

    def limb_solids(
        self, limb: int, outward: npt.ArrayLike, params: TriMuleParameters
    ) -> dict[str, tuple[Solid, ...]]:
        """The solids of one active limb: {"osc": motor and belt case, "rod": carriage}.

        Args:
            limb: the limb's number (1..3), which the geom names end with.
            outward: direction (body frame, across the limb) the motor is offset to.
            params: the robot's parameters (the rod length 2 d_rod places the carriage).
        """
        u = _unit(outward)
        e = self.motor_offset
        motor_z = self.motor_rear + self.motor_length / 2
        across, thick = self.belt_case_section
        along = e + 2 * self.belt_case_overhang
        case_z = self.motor_rear - thick / 2
        # Box edges in the body axes: "along" the offset (x or y), "across" the other one.
        case_dims = (along, across, thick) if abs(u[0]) > abs(u[1]) else (across, along, thick)
        carriage_radial = self.rod_radius + self.carriage_size[0] / 2
        carriage_z = -2 * params.d_rod + self.carriage_size[2] / 2
        cx, cy, cz = self.carriage_size
        carriage_dims = (cx, cy, cz) if abs(u[0]) > abs(u[1]) else (cy, cx, cz)
        return {
            "osc": (
                Solid(
                    f"motor{limb}",
                    "cylinder",
                    (self.motor_radius, self.motor_length),
                    self.motor_mass,
                    _at(e * u, motor_z),
                ),
                Solid(
                    f"belt_case{limb}",
                    "box",
                    case_dims,
                    self.belt_case_mass,
                    _at(e / 2 * u, case_z),
                    "0.55 0.57 0.60 1",
                ),
            ),
            "rod": (
                Solid(
                    f"carriage{limb}",
                    "box",
                    carriage_dims,
                    self.carriage_mass,
                    _at(carriage_radial * u, carriage_z),
                    "0.55 0.57 0.60 1",
                ),
            ),
        }

    def solids(self, params: TriMuleParameters = TRIMULE) -> dict[str, tuple[Solid, ...]]:
        """Every stated solid by MJCF body name (osc1..3, rod1..3, passive, platform)."""
        out: dict[str, tuple[Solid, ...]] = {}
        for i, bp in enumerate(params.base_points, start=1):
            # Motors outboard, away from the passive link at the centre: along b_i.
            for body, solids in self.limb_solids(i, bp, params).items():
                out[f"{body}{i}"] = solids
        up = _unit(params.base_points[0])  # limb 1's side: +y at zero Hooke angles
        rail_length = 2 * params.d4
        radial = self.passive_tube_radius + self.rail_size[1] / 2
        out["passive"] = (
            Solid(
                "rail",
                "box",
                (self.rail_size[0], self.rail_size[1], rail_length),
                self.rail_linear_mass * rail_length,
                _at(radial * up, -params.d4),
                "0.55 0.57 0.60 1",
            ),
        )
        # The C motor between the spherical joints A2 and A3, opposite A1.
        away = -_unit(params.platform_points[0])
        out["platform"] = (
            Solid(
                "c_motor",
                "cylinder",
                (self.c_motor_radius, self.c_motor_length),
                self.c_motor_mass,
                _at(
                    self.c_motor_offset * away,
                    -self.platform_half_thickness - self.c_motor_length / 2,
                ),
            ),
        )
        return out

    def inertials(self, params: TriMuleParameters = TRIMULE) -> dict[str, Inertial]:
        """The cad inertial of each body that differs from the nominal plant, by body name."""
        p = params
        nominal = {
            "osc": (p.osc, (0, 0, p.d_osc)),
            "rod": (p.rod, (0, 0, -p.d_rod)),
            "passive": (p.passive, (0, 0, -p.d4)),
            "platform": (p.platform, (0, 0, 0)),
        }
        out = {}
        for body, solids in self.solids(params).items():
            part, station = nominal[body.rstrip("123")]
            out[body] = cored(part, station, solids)
        return out


CAD_PLANT = CadPlant()
"""The cad plant of docs/specification.md, section "The cad plant"."""
