"""Writes ``models/trimule.urdf``: the spanning tree of the plant, from the same parameters.

The URDF has the kinematic tree and the names of the MJCF plant ``models/trimule.xml``
(:mod:`trimule_mj.plant.mjcf`): every MJCF body is a URDF link of the same name and frame, every
MJCF joint a URDF joint of the same name, axis and range, and URDF joint values equal MuJoCo's
``qpos`` (a MuJoCo slide's ``qpos`` is the displacement along its axis from the body's
reference, as a URDF prismatic joint's value is). Where MuJoCo puts several joints in one
body, the URDF chains them through massless links:

* ``world`` (the base, B4-xyz) -> ``u{i}x`` (revolute, x, at B_i) -> ``cross{i}`` (the
  massless Hooke cross) -> ``u{i}y`` (revolute, the rotated y) -> ``osc{i}`` (oscillating
  link) -> ``q{i}`` (prismatic, z) -> ``rod{i}`` (stretchable link, origin at A_i), i = 1..3;
* ``world`` -> ``u4x`` -> ``cross4`` -> ``u4y`` -> ``housing4`` (the massless slide housing)
  -> ``q4`` (prismatic, z) -> ``passive`` (origin at A) -> fixed -> ``platform`` ->
  ``theta_C`` (revolute, z, at P) -> ``c_axis`` -> ``theta_A`` (revolute, x) -> ``a_axis``
  -> fixed -> ``tool_tip`` (the MJCF site of that name, l5 + l6 along the tool axis).

Limits are SI (rad, m). Effort limits come from the drives: the slides q1..q3 carry the
screw motors' force limit ``motor_torque_limit * screw_ratio`` (N), the wrist hinges
``wrist_torque_limit`` (N m), and the unactuated joints (Hooke hinges, q4) effort 0, the
usual mark of a passive joint. The parameters give no speed limits; URDF requires the
``velocity`` attribute, so it is written as 0, meaning "not specified" (not "cannot move").
The drives are also recorded as ROS ``<transmission>`` elements (``mechanicalReduction`` =
2 pi / p for the ball screws, 1 for the wrist) carrying Drake's ``drake:gear_ratio`` and
``drake:rotor_inertia``, which give the MJCF armature (2 pi / p)^2 I_m and the wrist's 0.05.

Loop closures: URDF describes trees only, so the three spherical joints A_i (the origin of
``rod{i}`` coincides with the point a_i of the platform) are not joints here. They are
listed twice, in an XML comment and as Drake's custom ``<drake:ball_constraint>`` elements
(namespace ``xmlns:drake="http://drake.mit.edu"``; body_A = ``rod{i}``, p_AP = 0, body_B =
``platform``, p_BQ = a_i). yourdfpy 0.0.60 tolerates them (it reads only ``link``,
``joint`` and ``material`` children of ``robot``): ``yourdfpy.URDF.load`` loads the file
without errors or warnings, which ``tests/test_urdf.py`` checks. Tools that ignore unknown
elements see the open spanning tree; a loop-consistent state is the caller's business (e.g.
:meth:`trimule_mj.plant.robot.Robot.plant_state`).

Visual geometry is simple boxes, spheres and cylinders (the MJCF's visual shapes); there are
no meshes and no collision geometry (contacts are off in the plant too).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from trimule_mj.parameters import TRIMULE, Part, TriMuleParameters

DRAKE_NS = "http://drake.mit.edu"
"""XML namespace of Drake's URDF extensions (``drake:ball_constraint`` etc.)."""


def repo_urdf_path() -> Path:
    """``models/trimule.urdf`` of the source tree, next to ``models/trimule.xml``."""
    return Path(__file__).resolve().parents[3] / "models" / "trimule.urdf"


def _f(x: float) -> str:
    """A float as XML text, round-trip exact."""
    return repr(float(x))


def _v(v: object) -> str:
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).ravel())


def _origin(xyz: object = (0.0, 0.0, 0.0), rpy: object = (0.0, 0.0, 0.0)) -> str:
    return f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'


def _inertial(com: object, part: Part) -> str:
    ixx, iyy, izz = part.inertia
    return f"""<inertial>
      {_origin(com)}
      <mass value="{_f(part.mass)}"/>
      <inertia ixx="{_f(ixx)}" ixy="0.0" ixz="0.0" iyy="{_f(iyy)}" iyz="0.0" izz="{_f(izz)}"/>
    </inertial>"""


def _cylinder(name: str, z0: float, z1: float, radius: float, material: str) -> str:
    """A visual cylinder along the link's z axis from z0 to z1."""
    return f"""<visual name="{name}">
      {_origin((0.0, 0.0, 0.5 * (z0 + z1)))}
      <geometry><cylinder radius="{_f(radius)}" length="{_f(z1 - z0)}"/></geometry>
      <material name="{material}"/>
    </visual>"""


def _visual(name: str, origin: str, geometry: str, material: str) -> str:
    return f"""<visual name="{name}">
      {origin}
      <geometry>{geometry}</geometry>
      <material name="{material}"/>
    </visual>"""


def _joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: object = (0.0, 0.0, 0.0),
    axis: object | None = None,
    limits: tuple[float, float] | None = None,
    effort: float = 0.0,
) -> str:
    lines = [
        f'  <joint name="{name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f"    {_origin(xyz)}",
    ]
    if axis is not None:
        lines.append(f'    <axis xyz="{_v(axis)}"/>')
    if limits is not None:
        lo, hi = limits
        lines.append(
            f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(effort)}" velocity="0.0"/>'
        )
    lines.append("  </joint>")
    return "\n".join(lines)


def _transmission(joint: str, actuator: str, reduction: float, rotor_inertia: float) -> str:
    return f"""  <transmission name="{actuator}_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="{joint}">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="{actuator}">
      <mechanicalReduction>{_f(reduction)}</mechanicalReduction>
      <drake:gear_ratio value="{_f(reduction)}"/>
      <drake:rotor_inertia value="{_f(rotor_inertia)}"/>
    </actuator>
  </transmission>"""


def loop_closures(params: TriMuleParameters = TRIMULE) -> list[tuple[str, str, tuple, str, tuple]]:
    """The cut spherical joints: (name, link_A, point in link_A, link_B, point in link_B)."""
    zero = (0.0, 0.0, 0.0)
    return [
        (f"A{i}", f"rod{i}", zero, "platform", tuple(map(float, ap)))
        for i, ap in enumerate(params.platform_points, start=1)
    ]


def build_urdf(params: TriMuleParameters = TRIMULE) -> str:
    """The URDF text of the TriMule plant's spanning tree for ``params``.

    Args:
        params: robot parameters (SI).

    Returns:
        The XML document as a string.
    """
    p = params
    hooke = (-p.hooke_limit, p.hooke_limit)
    slide_force = p.motor_torque_limit * p.screw_ratio
    half_pi = 0.5 * math.pi
    ex, ey, ez = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)

    b3, b2 = p.base_points[2], p.base_points[1]
    world = f"""  <!-- The base, frame B4-xyz: B4 at the origin, x towards B2, y up, z towards the
       platform. A triangle through B1, B2, B3. -->
  <link name="world">
    {_visual("base_B2B3", _origin(((b3[0] + b2[0]) / 2, 0.0, 0.0), (0.0, half_pi, 0.0)),
             f'<cylinder radius="0.025" length="{_f(b2[0] - b3[0])}"/>', "base")}
    {_visual("base_B4B1", _origin((0.0, p.base_points[0][1] / 2, 0.0), (-half_pi, 0.0, 0.0)),
             f'<cylinder radius="0.025" length="{_f(p.base_points[0][1])}"/>', "base")}
    {_visual("base_B4", _origin(), '<box size="0.12 0.12 0.08"/>', "joint")}
  </link>"""

    limbs = []
    for i, bp in enumerate(p.base_points, start=1):
        limbs.append(f"""
  <!-- active limb {i}: Hooke joint at B{i} (u{i}x about x fixed in the base, u{i}y about the
       rotated y, through the massless cross), the oscillating link S'{i} (motor, housing,
       screw), the slide q{i} = limb length, and the stretchable link S{i} (rod and nut) whose
       origin is A{i}, tied to the platform by the loop closure A{i} below. -->
{_joint(f"u{i}x", "revolute", "world", f"cross{i}", bp, ex, hooke)}
  <link name="cross{i}"/>
{_joint(f"u{i}y", "revolute", f"cross{i}", f"osc{i}", axis=ey, limits=hooke)}
  <link name="osc{i}">
    {_inertial((0.0, 0.0, p.d_osc), p.osc)}
    {_cylinder(f"osc{i}_motor", -0.06, 0.30, 0.045, "motor")}
    {_visual(f"osc{i}_joint", _origin(), '<box size="0.1 0.1 0.06"/>', "joint")}
  </link>
{_joint(f"q{i}", "prismatic", f"osc{i}", f"rod{i}", axis=ez,
        limits=(p.limb_min, p.limb_max), effort=slide_force)}
  <link name="rod{i}">
    {_inertial((0.0, 0.0, -p.d_rod), p.rod)}
    {_cylinder(f"rod{i}_rod", -2 * p.d_rod, 0.0, 0.022, "rod")}
    {_visual(f"rod{i}_joint", _origin(), '<sphere radius="0.03"/>', "joint")}
  </link>""")

    passive = f"""
  <!-- passive limb: Hooke joint at B4 (u4x, cross4, u4y), the massless slide housing, the
       slide q4 and the passive link (origin at A = q4 w4), with the platform fixed to it. -->
{_joint("u4x", "revolute", "world", "cross4", axis=ex, limits=hooke)}
  <link name="cross4"/>
{_joint("u4y", "revolute", "cross4", "housing4", axis=ey, limits=hooke)}
  <link name="housing4"/>
{_joint("q4", "prismatic", "housing4", "passive", axis=ez, limits=(p.q4_min, p.q4_max))}
  <link name="passive">
    {_inertial((0.0, 0.0, -p.d4), p.passive)}
    {_cylinder("passive_tube", -2 * p.d4, 0.0, 0.04, "tube")}
  </link>
{_joint("passive_to_platform", "fixed", "passive", "platform")}
  <link name="platform">
    {_inertial((0.0, 0.0, 0.0), p.platform)}
    {_cylinder("platform_disc", -0.02, 0.02, p.a + 0.03, "platform")}
  </link>

  <!-- wrist: the C axis turns about z_A through P (l4 from A); the A axis turns about the C
       body's x axis through P; the tool tip is l5 + l6 from P along the tool axis. -->
{_joint("theta_C", "revolute", "platform", "c_axis", (0.0, 0.0, p.l4), ez,
        (-p.theta_c_limit, p.theta_c_limit), p.wrist_torque_limit)}
  <link name="c_axis">
    {_inertial((0.0, 0.0, -p.c_axis_com), p.c_axis)}
    {_cylinder("c_housing", -p.l4 + 0.02, 0.04, 0.07, "wrist")}
  </link>
{_joint("theta_A", "revolute", "c_axis", "a_axis", axis=ex,
        limits=(p.theta_a_min, p.theta_a_max), effort=p.wrist_torque_limit)}
  <link name="a_axis">
    {_inertial((0.0, 0.0, p.a_axis_com), p.a_axis)}
    {_visual("a_hub", _origin(rpy=(0.0, half_pi, 0.0)),
             '<cylinder radius="0.055" length="0.16"/>', "wrist")}
    {_cylinder("spindle", 0.0, p.l5, 0.045, "spindle")}
    {_cylinder("tool", p.l5, p.tool_length, 0.008, "tool")}
  </link>
{_joint("a_axis_to_tool_tip", "fixed", "a_axis", "tool_tip", (0.0, 0.0, p.tool_length))}
  <link name="tool_tip"/>"""

    transmissions = "\n".join(
        [
            _transmission(f"q{i}", f"motor{i}", p.screw_ratio, p.rotor_inertia)
            for i in (1, 2, 3)
        ]
        + [
            _transmission("theta_C", "motor_C", 1.0, p.wrist_armature),
            _transmission("theta_A", "motor_A", 1.0, p.wrist_armature),
        ]
    )

    closures = loop_closures(p)
    closure_lines = "\n".join(
        f"       {name}: origin {_v(pa)} of {la} == point {_v(pb)} of {lb}"
        for name, la, pa, lb, pb in closures
    )
    closure_elements = "\n".join(
        f"""  <drake:ball_constraint>
    <drake:ball_constraint_body_A name="{la}"/>
    <drake:ball_constraint_body_B name="{lb}"/>
    <drake:ball_constraint_p_AP value="{_v(pa)}"/>
    <drake:ball_constraint_p_BQ value="{_v(pb)}"/>
  </drake:ball_constraint>"""
        for name, la, pa, lb, pb in closures
    )

    return f"""<?xml version="1.0"?>
<!-- TriMule 5-DOF hybrid robot: the spanning tree of the MuJoCo plant models/trimule.xml.
     Generated by trimule_mj.plant.urdf.build_urdf from trimule_mj.parameters: do not edit by hand;
     regenerate with `python scripts/generate_models.py` (tests/test_urdf.py checks for drift).

     Same link (= MJCF body) and joint names, frames and joint values as the MJCF; the massless
     links cross1..4 and housing4 split MuJoCo's multi-joint bodies. Units SI (m, kg, s, rad).
     Effort limits: slides q1..q3 {_f(slide_force)} N (motor torque limit x 2 pi / p),
     wrist {_f(p.wrist_torque_limit)} N m, passive joints 0 (unactuated).
     velocity="0.0" everywhere: no speed limit is specified. -->
<robot name="trimule" xmlns:drake="{DRAKE_NS}">
  <material name="base"><color rgba="0.45 0.45 0.48 1"/></material>
  <material name="joint"><color rgba="0.85 0.55 0.15 1"/></material>
  <material name="motor"><color rgba="0.25 0.27 0.3 1"/></material>
  <material name="rod"><color rgba="0.78 0.8 0.82 1"/></material>
  <material name="tube"><color rgba="0.6 0.62 0.66 1"/></material>
  <material name="platform"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="wrist"><color rgba="0.2 0.4 0.75 1"/></material>
  <material name="spindle"><color rgba="0.3 0.3 0.34 1"/></material>
  <material name="tool"><color rgba="0.85 0.85 0.2 1"/></material>

{world}
{"".join(limbs)}
{passive}

  <!-- Drives: each ball-screw motor turns theta_i = (2 pi / p) q_i (reduction 2 pi / p, rotor
       and screw inertia I_m); the wrist has torque motors with reflected rotor inertia. -->
{transmissions}

  <!-- LOOP CLOSURES (not representable in URDF, which describes trees only): three spherical
       joints A_i close the parallel module. For the robot's real motion each must hold:
{closure_lines}
       (points in the named link's frame, m). They are repeated below in Drake's
       drake:ball_constraint syntax (body_A = rod_i, p_AP = 0; body_B = platform, p_BQ = a_i). -->
{closure_elements}
</robot>
"""


def write_urdf(path: str | Path | None = None, params: TriMuleParameters = TRIMULE) -> Path:
    """Regenerate ``models/trimule.urdf`` (or ``path``) from the parameters."""
    path = repo_urdf_path() if path is None else Path(path)
    path.write_text(build_urdf(params))
    return path
