"""Writes the MJCF plant from the parameters (the one source of numbers), Menagerie's way.

Two files, as MuJoCo Menagerie lays out a robot: ``models/trimule.xml`` is the robot alone
(compiler, options, defaults, the kinematic tree, the loop closures, the drives and the home
keyframe) and ``models/scene.xml`` includes it and adds what is not the robot (the visual
settings, skybox, floor and light). Attributes shared by several elements live in default
classes; an element writes only what is its own (names, positions, ranges that differ).

The XML is a commented template rather than a ``mujoco.MjSpec`` build: ``MjSpec.to_xml()``
drops comments, and the committed file's comments are where a reader of the XML learns the
modelling choices (why the armature, why the equality's solref, which paper assumption a
default encodes). The numbers all come from :class:`~trimule_mj.parameters.TriMuleParameters`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from trimule_mj.model import kinematics as kin
from trimule_mj.model.wrist import wrist_frames
from trimule_mj.parameters import TRIMULE, TriMuleParameters
from trimule_mj.plant.cad import CadPlant, Inertial, Solid

if TYPE_CHECKING:
    from trimule_mj.plant.drive import Friction, ServoDrive

ROBOT_FILE = "trimule.xml"
"""File name of the robot's MJCF (in ``models/``); the scene includes it by this name."""

SCENE_FILE = "scene.xml"
"""File name of the scene's MJCF (in ``models/``): the robot, floor, light and skybox."""

TIMESTEP = 6.25e-5
"""The ideal plant's physics timestep (s): 16 steps per 1 ms control tick, the step at which it
converges (docs/design.md, "The ideal plant's step")."""

EQUALITY_SOLREF = f"{2.0 * TIMESTEP!r} 1"
"""The ideal plant's loop time constant, 2 x :data:`TIMESTEP` (the smallest MuJoCo accepts),
critical damping."""

SERVO_EQUALITY_SOLREF = "0.002 1"
"""The servo plant's loop time constant (2 ms, critical damping): the ideal plant's of its 1 ms
step, kept when the ideal plant's step became 62.5 us, as the servo plant's tuned gains and its
rigid limit were measured with it."""

EQUALITY_SOLIMP = "0.9999 0.9999 0.001 0.5 2"
"""Impedance 0.9999 at every violation: the stiffest loops the soft-constraint model allows."""

_REGENERATE = "regenerate with `python scripts/generate_models.py` (tests/test_model_file.py checks for drift)"


def _f(x: float) -> str:
    """A float as MJCF text, round-trip exact."""
    return repr(float(x))


def _v(v: npt.ArrayLike) -> str:
    """A vector as MJCF text, round-trip exact."""
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).ravel())


def _inertial(pos: npt.ArrayLike, part_mass: float, inertia: tuple[float, float, float]) -> str:
    """An ``<inertial>`` element: centre of mass (m), mass (kg), principal inertia (kg m^2)."""
    return f'<inertial pos="{_v(pos)}" mass="{_f(part_mass)}" diaginertia="{_v(inertia)}"/>'


def _full_inertial(inertial: Inertial) -> str:
    """A cad ``<inertial>``: centre of mass (m), mass (kg), full inertia (kg m^2)."""
    return (f'<inertial pos="{_v(inertial.pos)}" mass="{_f(inertial.mass)}" '
            f'fullinertia="{_v(inertial.fullinertia)}"/>')  # fmt: skip


def _solid_geom(solid: Solid) -> str:
    """The visual geom of a cad solid (massless: the body's inertial holds its mass)."""
    if solid.shape == "cylinder":  # MJCF sizes: radius and half length, or half edges
        size: tuple[float, ...] = (solid.size[0], 0.5 * solid.size[1])
    else:
        size = tuple(0.5 * x for x in solid.size)
    return (f'<geom name="{solid.name}" type="{solid.shape}" pos="{_v(solid.pos)}" '
            f'size="{_v(size)}" rgba="{solid.rgba}"/>')  # fmt: skip


def floor_height(params: TriMuleParameters = TRIMULE) -> float:
    """Height y (m) of the scene's floor: the tool tip's at home, as on a workpiece surface.

    Home is the workspace centre with the home wrist angles (tool pointing down, along -y).
    """
    pose = kin.platform_pose(params.workspace_centre)
    return float(wrist_frames(pose, *params.home_wrist, params).tool_tip[1])


def build_mjcf(
    params: TriMuleParameters = TRIMULE,
    home_qpos: np.ndarray | None = None,
    cad: CadPlant | None = None,
    drive: ServoDrive | None = None,
    timestep: float | None = None,
) -> str:
    """The MJCF text of the TriMule robot alone (``models/trimule.xml``) for ``params``.

    It compiles by itself (every simulation quantity is in it); :func:`build_scene` adds the
    floor, light and skybox around it.

    Args:
        params: robot parameters (SI).
        home_qpos: loop-consistent qpos for the "home" keyframe (the workspace centre); the
            caller computes it with the kinematics (see :func:`trimule_mj.plant.robot.robot_xml`).
            Without it the file has no keyframe.
        cad: the cad plant's solids: the bodies they sit on get its full inertials
            (:meth:`~trimule_mj.plant.cad.CadPlant.inertials`) and a visual geom per solid;
            the tree, joints, equalities and drives stay the nominal ones. None: the nominal
            plant.
        drive: a servo drive (:mod:`trimule_mj.plant.drive`): every motor rotor becomes a
            body with a hinge of its own (``m1`` .. ``m3``, ``m_C``, ``m_A``, carrying the
            rotor inertia as armature), coupled to its slide or wrist hinge by a fixed tendon
            with the screw's or the reducer's stiffness and damping; the drives act on the
            rotors through the current loop's lag, LuGre friction acts on every rotor, and
            the timestep is the drive's. None: the ideal drive (the bundled file).
        timestep: the ideal drive's physics step (s), a whole fraction of the 1 ms control
            tick, with the loops' solref time constant at twice it (as the bundled plant's):
            the plants of the step-convergence study (docs/design.md). None: the
            bundled :data:`TIMESTEP` and :data:`EQUALITY_SOLREF`.

    Raises:
        ValueError: a ``timestep`` with a servo ``drive`` (the drive names its own step).

    Returns:
        The XML document as a string.
    """
    if timestep is not None and drive is not None:
        raise ValueError("a servo drive names its own physics step (timing.physics_dt_s)")
    step = TIMESTEP if timestep is None else timestep
    if drive is not None:
        step = drive.physics_dt
    if drive is not None:
        solref = SERVO_EQUALITY_SOLREF
    else:
        solref = EQUALITY_SOLREF if timestep is None else f"{_f(2.0 * timestep)} 1"
    p = params
    full = {} if cad is None else cad.inertials(p)
    solids = {} if cad is None else cad.solids(p)

    def inertial(body: str, pos: npt.ArrayLike, part_mass: float,
                 inertia: tuple[float, float, float]) -> str:  # fmt: skip
        if body in full:
            return _full_inertial(full[body])
        return _inertial(pos, part_mass, inertia)

    def extra(body: str, indent: str) -> str:
        return "".join(f"\n{indent}{_solid_geom(s)}" for s in solids.get(body, ()))

    def rotor(i: int) -> str:
        if drive is None:
            return ""
        return f"""
      <body name="rotor{i}">
        <joint name="m{i}" class="rotor"/>
        <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
      </body>"""

    deg = math.degrees
    hooke = f"{-deg(p.hooke_limit)!r} {deg(p.hooke_limit)!r}"
    gear = _f(p.screw_ratio)
    limb_sections = []
    for i, bp in enumerate(p.base_points, start=1):
        limb_sections.append(f"""
    <!-- active limb {i}: Hooke joint at B{i} (first axis x fixed in the base, second the
         rotated y), the oscillating link S'{i} (motor, housing, screw), the slide, and the
         stretchable link S{i} (rod and nut) whose tip A{i} is tied to the platform below. -->
    <body name="osc{i}" pos="{_v(bp)}">
      <joint name="u{i}x" class="hooke" axis="1 0 0"/>
      <joint name="u{i}y" class="hooke" axis="0 1 0"/>
      {inertial(f"osc{i}", (0, 0, p.d_osc), p.osc.mass, p.osc.inertia)}
      <geom class="visual_motor"/>
      <geom class="visual_hooke"/>{extra(f"osc{i}", "      ")}{rotor(i)}
      <body name="rod{i}">
        <joint name="q{i}" class="active_slide"/>
        {inertial(f"rod{i}", (0, 0, -p.d_rod), p.rod.mass, p.rod.inertia)}
        <geom class="visual_rod"/>
        <geom class="visual_ball"/>{extra(f"rod{i}", "        ")}
        <site name="A{i}_limb" class="joint_centre"/>
      </body>
    </body>""")
    platform_sites = "\n".join(
        f'        <site name="A{i}_platform" class="joint_centre" pos="{_v(ap)}"/>'
        for i, ap in enumerate(p.platform_points, start=1)
    )
    connects = "\n".join(
        f'    <connect name="A{i}" class="spherical_joint" site1="A{i}_limb" site2="A{i}_platform"/>'
        for i in range(1, len(p.platform_points) + 1)
    )
    platform_r = p.a + 0.03
    servo = _servo_parts(p, drive)
    key = ""
    if home_qpos is not None:
        key = f"""
  <keyframe>
    <!-- The workspace centre: q4 = {p.q4_mid} m, untilted, tool down (theta_A = 90 deg). -->
    <key name="home" qpos="{_v(home_qpos)}"/>
  </keyframe>
"""
    cad_note = "" if cad is None else """
     The cad plant (trimule_mj.plant.cad): limbs and platform carry off-axis solids (motors
     beside the screws, belt cases, guide carriages, a rail, the C motor), so their inertials
     have products of inertia and centres of mass off the axes; the rest is the nominal plant."""
    return f"""<!-- TriMule 5-DOF hybrid robot (3-UPS + 1-UP parallel module with an A/C wrist), the robot
     alone; {SCENE_FILE} includes it with a floor and a light.{cad_note}
     Generated by trimule_mj.plant.mjcf.build_mjcf from trimule_mj.parameters: do not edit by hand;
     {_REGENERATE}.

     Frame B4-xyz: origin at the passive limb's Hooke joint B4, x towards B2, y vertically up,
     z from the base towards the platform. Units SI (m, kg, s, rad). Joint order of the drives:
     theta_1..3 (motor angles of the ball screws), theta_C, theta_A. -->
<mujoco model="trimule">
  <compiler angle="degree" autolimits="true"/>

  <!-- Gravity along -y. Contacts are off: the robot touches nothing in this study.
       Semi-implicit Euler at {_f(step)} s ({round(1e-3 / step)} steps per 1 ms control tick).
       Constraint islands are off: the three loops form one island, and discovering it every
       step costs about 2.5 % of the step and changes no bit of the motion. -->
  <option timestep="{_f(step)}" gravity="0 {-p.gravity!r} 0">
    <flag contact="disable" island="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" group="2"/>
    <!-- Hooke-joint hinges: ideal (no friction or damping; assumption 1 of the paper). -->
    <default class="hooke">
      <joint type="hinge" range="{hooke}"/>
    </default>
    <!-- Slides along the limb (the body's z axis); q4's is passive. -->
    <default class="slide">
      <joint type="slide" axis="0 0 1"/>
      <!-- Active slides: the ball-screw rotor and screw (I_m = {p.rotor_inertia!r} kg m^2)
           appear on the slide as armature (2 pi / p)^2 I_m; their gyroscopic coupling with the
           limb's swing is left out here and in the analytic model alike. -->
      <default class="active_slide">
        <joint armature="{_f(p.reflected_rotor_mass if drive is None else 0.0)}" range="{_f(p.limb_min)} {_f(p.limb_max)}"/>
      </default>
    </default>
    <default class="wrist">
      <joint type="hinge" armature="{_f(p.wrist_armature if drive is None else 0.0)}"/>
    </default>{servo["defaults"]}
    <!-- Spherical joints A_i, each a connect constraint between the limb tip and the
         platform. The solver's soft-constraint regularisation is made as stiff as MuJoCo
         allows (solref time constant = 2 x timestep; a smaller one is clamped). The 59 kg
         reflected rotor mass on each slide makes these rows badly scaled, so the loop-closure
         error is a measured result (tests/test_model_file.py), not zero. -->
    <default class="spherical_joint">
      <equality solref="{solref}" solimp="{EQUALITY_SOLIMP}"/>
    </default>
    <!-- The motor's ctrl is its torque (N m): gear 2 pi / p turns it into the slide force. -->
    <default class="screw_motor">
      <motor gear="{gear}" ctrlrange="{-p.motor_torque_limit!r} {p.motor_torque_limit!r}"/>
    </default>
    <default class="torque_motor">
      <motor gear="1" ctrlrange="{-p.wrist_torque_limit!r} {p.wrist_torque_limit!r}"/>
    </default>
    <default class="joint_centre">
      <site type="sphere" size="0.012" rgba="0.9 0.2 0.2 1" group="3"/>
    </default>
    <!-- Visual shapes (no collision: contacts are off). Those of the limbs are the same on
         each limb, so their shape and place in the body are here. -->
    <default class="visual_base">
      <geom type="capsule" size="0.025" rgba="0.45 0.45 0.48 1"/>
    </default>
    <default class="visual_motor">
      <geom type="cylinder" fromto="0 0 -0.06 0 0 0.30" size="0.045" rgba="0.25 0.27 0.30 1"/>
    </default>
    <default class="visual_rod">
      <geom type="cylinder" fromto="0 0 {-2 * p.d_rod!r} 0 0 0" size="0.022" rgba="0.78 0.80 0.82 1"/>
    </default>
    <default class="visual_joint">
      <geom rgba="0.85 0.55 0.15 1"/>
      <default class="visual_hooke">
        <geom type="box" size="0.05 0.05 0.03"/>
      </default>
      <default class="visual_ball">
        <geom type="sphere" size="0.03"/>
      </default>
    </default>
    <default class="visual_wrist">
      <geom type="cylinder" rgba="0.20 0.40 0.75 1"/>
    </default>
  </default>

  <worldbody>
    <!-- The base frame: a triangle through B1, B2, B3, with B4 at the origin. -->
    <geom name="base_B2B3" class="visual_base" fromto="{_v(p.base_points[2])} {_v(p.base_points[1])}"/>
    <geom name="base_B4B1" class="visual_base" fromto="0 0 0 {_v(p.base_points[0])}"/>
    <geom name="base_B4" class="visual_joint" type="box" size="0.06 0.06 0.04"/>
{"".join(limb_sections)}

    <!-- passive limb: Hooke joint at B4 (first axis x fixed in the base, then the rotated y),
         the slide along the limb, and the passive link with the platform fixed to it. The
         three joints share one body, so the body frame sits at A = q4 w4 (eq. 2) and carries
         the passive link's mass (centre of mass d4 from A towards B4); the Hooke housing is
         massless (assumption 2 of the paper). -->
    <body name="passive">
      <joint name="u4x" class="hooke" axis="1 0 0"/>
      <joint name="u4y" class="hooke" axis="0 1 0"/>
      <joint name="q4" class="slide" range="{_f(p.q4_min)} {_f(p.q4_max)}"/>
      {inertial("passive", (0, 0, -p.d4), p.passive.mass, p.passive.inertia)}
      <geom name="passive_tube" type="cylinder" fromto="0 0 {-2 * p.d4!r} 0 0 0" size="0.04" rgba="0.60 0.62 0.66 1"/>{extra("passive", "      ")}
      <!-- platform, rigidly fixed to the passive link; its centre of mass is A. -->
      <body name="platform">
        {inertial("platform", (0, 0, 0), p.platform.mass, p.platform.inertia)}
        <geom name="platform_disc" type="cylinder" size="{_f(platform_r)} 0.02" rgba="0.70 0.70 0.72 1"/>{extra("platform", "        ")}
{platform_sites}
        <site name="A" class="joint_centre"/>
        <!-- wrist: the C axis turns about z_A through P (l4 from A); the A axis turns about
             the C body's x axis through P; the tool tip C is l5 + l6 from P along the tool. -->{servo["rotor_C"]}
        <body name="c_axis" pos="0 0 {_f(p.l4)}">
          <joint name="theta_C" class="wrist" axis="0 0 1" range="{-deg(p.theta_c_limit)!r} {deg(p.theta_c_limit)!r}"/>
          {_inertial((0, 0, -p.c_axis_com), p.c_axis.mass, p.c_axis.inertia)}
          <geom name="c_housing" class="visual_wrist" fromto="0 0 {-p.l4 + 0.02!r} 0 0 0.04" size="0.07"/>
          <site name="P" class="joint_centre"/>{servo["rotor_A"]}
          <body name="a_axis">
            <joint name="theta_A" class="wrist" axis="1 0 0" range="{deg(p.theta_a_min)!r} {deg(p.theta_a_max)!r}"/>
            {_inertial((0, 0, p.a_axis_com), p.a_axis.mass, p.a_axis.inertia)}
            <geom name="a_hub" class="visual_wrist" fromto="-0.08 0 0 0.08 0 0" size="0.055"/>
            <geom name="spindle" type="cylinder" fromto="0 0 0 0 0 {_f(p.l5)}" size="0.045" rgba="0.30 0.30 0.34 1"/>
            <geom name="tool" type="cylinder" fromto="0 0 {_f(p.l5)} 0 0 {_f(p.tool_length)}" size="0.008" rgba="0.85 0.85 0.20 1"/>
            <site name="E" class="joint_centre" pos="0 0 {_f(p.l5)}"/>
            <site name="tool_tip" class="joint_centre" pos="0 0 {_f(p.tool_length)}"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
{connects}
  </equality>
{servo["tendons"]}
  <actuator>{servo["actuators"]}
  </actuator>
{key}</mujoco>
"""


IDEAL_ACTUATORS = """
    <motor name="motor1" class="screw_motor" joint="q1"/>
    <motor name="motor2" class="screw_motor" joint="q2"/>
    <motor name="motor3" class="screw_motor" joint="q3"/>
    <motor name="motor_C" class="torque_motor" joint="theta_C"/>
    <motor name="motor_A" class="torque_motor" joint="theta_A"/>"""

ROTOR_JOINTS = ("m1", "m2", "m3", "m_C", "m_A")
"""A servo plant's rotor hinges, in drive order: the encoders' joints."""


def friction_actuator(joint: str, friction: Friction, inertia: float) -> str:
    """The MJCF element of LuGre friction on ``joint``: MuJoCo's passive ``dcmotor`` (no
    control input) with the bristles' stiffness and critical damping for ``inertia``
    (kg m^2), the Coulomb and static torques (N m) and the Stribeck rate (rad/s); the viscous
    part is the actuator's ``damping`` (N m s/rad)."""
    fr = friction
    lugre = _v([fr.bristle, fr.bristle_damping(inertia), fr.coulomb, fr.static, fr.stribeck])
    return (f'<dcmotor name="friction_{joint}" joint="{joint}" input="none" resistance="1" '
            f'motorconst="0 0" lugre="{lugre}" damping="{_f(fr.viscous)}"/>')  # fmt: skip


def _servo_parts(p: TriMuleParameters, drive: ServoDrive | None) -> dict[str, str]:
    """The servo drive's pieces of the template (all empty but the ideal actuators when None)."""
    if drive is None:
        return {"defaults": "", "rotor_C": "", "rotor_A": "", "tendons": "",
                "actuators": IDEAL_ACTUATORS}  # fmt: skip
    lead = 1.0 / p.screw_ratio  # p / 2 pi: slide metres per motor radian
    tau = drive.current_time_constant
    defaults = f"""
    <!-- Servo drive ({drive.name}): each rotor is a hinge of its own carrying the rotor inertia
         as armature; the encoder reads it. The screw motors' hinges turn about the limb axis
         (the oscillating link's z); the wrist rotors' hinges are the wrist axes, in output
         radians (the reducer's ratio is in the armature and the encoder counts). -->
    <default class="rotor">
      <joint type="hinge" axis="0 0 1" armature="{_f(p.rotor_inertia)}"/>
    </default>
    <default class="wrist_rotor">
      <joint type="hinge" armature="{_f(p.wrist_armature)}"/>
    </default>"""
    rotor_body = """
        <body name="rotor_{w}"{pos}>
          <joint name="m_{w}" class="wrist_rotor" axis="{axis}"/>
          <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
        </body>"""
    rotor_c = rotor_body.format(w="C", pos=f' pos="0 0 {_f(p.l4)}"', axis="0 0 1")
    rotor_a = rotor_body.format(w="A", pos="", axis="1 0 0").replace("\n        ", "\n          ")
    screws = "\n".join(
        f"""    <fixed name="screw{i}" stiffness="{_f(drive.screw_stiffness)}" damping="{_f(drive.screw_damping)}" springlength="0">
      <joint joint="q{i}" coef="1"/>
      <joint joint="m{i}" coef="{_f(-lead)}"/>
    </fixed>"""
        for i in (1, 2, 3)
    )
    reducers = "\n".join(
        f"""    <fixed name="reducer_{w}" stiffness="{_f(drive.wrist_stiffness)}" damping="{_f(drive.wrist_damping)}" springlength="0">
      <joint joint="theta_{w}" coef="1"/>
      <joint joint="m_{w}" coef="-1"/>
    </fixed>"""
        for w in ("C", "A")
    )
    tendons = f"""
  <!-- The screws' axial compliance (shaft, nut and bearings in series) and the wrist reducers'
       torsional compliance: length L = q - (p / 2 pi) theta_m (screws), theta - theta_m
       (reducers), rest length 0, force -k L - c dL/dt. -->
  <tendon>
{screws}
{reducers}
  </tendon>
"""
    limits = drive.motor_values("peak_torque")  # the motors' peak, at the rotor hinges
    drives = []
    for name, joint, limit in zip(("motor1", "motor2", "motor3", "motor_C", "motor_A"),
                                  ROTOR_JOINTS, limits, strict=True):  # fmt: skip
        rng = f'ctrlrange="{-limit!r} {limit!r}" forcerange="{-limit!r} {limit!r}"'
        if tau > 0:
            drives.append(f'    <general name="{name}" joint="{joint}" dyntype="filterexact" '
                          f'dynprm="{_f(tau)}" gainprm="1" actearly="true" {rng}/>')  # fmt: skip
        else:
            drives.append(f'    <motor name="{name}" joint="{joint}" gear="1" {rng}/>')
    actuators = ("\n    <!-- The drives: torque commands on the rotors, limited to the motors' "
                 "peak torque (the wrist's at the reducer's output)")
    actuators += (f", through the current loop's lag (tau = {tau:.4g} s), limited after it" if tau > 0
                  else " (no current-loop lag)") + ". -->\n" + "\n".join(drives)  # fmt: skip
    if drive.friction:
        actuators += "\n    <!-- LuGre friction on every rotor: passive (no control input). -->"
        inertias = [p.rotor_inertia] * 3 + [p.wrist_armature] * 2
        for k, (joint, inertia) in enumerate(zip(ROTOR_JOINTS, inertias, strict=True)):
            fr = drive.screw_friction if k < 3 else drive.wrist_friction
            actuators += "\n    " + friction_actuator(joint, fr, inertia)
    return {"defaults": defaults, "rotor_C": rotor_c, "rotor_A": rotor_a, "tendons": tendons,
            "actuators": actuators}  # fmt: skip


def build_scene(params: TriMuleParameters = TRIMULE) -> str:
    """The MJCF text of the TriMule's scene (``models/scene.xml``) for ``params``.

    It includes :data:`ROBOT_FILE` (:func:`build_mjcf`) and adds the viewer's lighting and
    skybox, a light, and a floor at :func:`floor_height` facing +y (up). The floor only shows
    where the robot stands: contacts are off, so it changes no simulated quantity.

    Returns:
        The XML document as a string.
    """
    return f"""<!-- The TriMule's scene: the robot of {ROBOT_FILE}, a floor and a light.
     Generated by trimule_mj.plant.mjcf.build_scene from trimule_mj.parameters: do not edit by hand;
     {_REGENERATE}.

     y is up (gravity along -y), so the floor plane's normal is +y; it lies at the tool tip's
     height in the home keyframe, like a workpiece surface under the tool. -->
<mujoco model="trimule scene">
  <include file="{ROBOT_FILE}"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="384"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 1.5 0.5" dir="0 -1 0.2" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" pos="0 {_f(floor_height(params))} 0" zaxis="0 1 0" material="groundplane"/>
  </worldbody>
</mujoco>
"""
