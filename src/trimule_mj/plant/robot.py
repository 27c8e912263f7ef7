"""The Robot: the MuJoCo plant of ``models/scene.xml`` beside the analytic kinematics.

Also the model files' paths, their text for given parameters, and their writer (run by
``scripts/generate_models.py``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import numpy.typing as npt

from trimule_mj.errors import InputError
from trimule_mj.model import kinematics as kin
from trimule_mj.model.joint_motion import inverse_kinematics
from trimule_mj.model.rotations import hooke_angles, hooke_rates
from trimule_mj.model.wrist import wrist_frames
from trimule_mj.names import ACTUATED_JOINTS, check_plant
from trimule_mj.parameters import TRIMULE, TriMuleParameters
from trimule_mj.plant.cad import CAD_PLANT, CadPlant
from trimule_mj.plant.mjcf import ROBOT_FILE, ROTOR_JOINTS, SCENE_FILE, build_mjcf, build_scene

if TYPE_CHECKING:
    from trimule_mj.plant.drive import ServoDrive

LIMB_JOINTS = (("u1x", "u1y", "q1"), ("u2x", "u2y", "q2"), ("u3x", "u3y", "q3"))
PASSIVE_JOINTS = ("u4x", "u4y", "q4")
WRIST_JOINTS = ("theta_C", "theta_A")


def repo_models_dir() -> Path:
    """``models/`` of the source tree (present in a checkout or editable install)."""
    return Path(__file__).resolve().parents[3] / "models"


def bundled_models_dir() -> Path:
    """The bundled ``models/``: the wheel's copy if installed, else the source tree's."""
    packaged = resources.files("trimule_mj") / "models"
    if (packaged / SCENE_FILE).is_file():
        return Path(str(packaged))
    return repo_models_dir()


def bundled_model_path() -> Path:
    """The MJCF :func:`load_robot` loads by default: the bundled ``scene.xml``."""
    return bundled_models_dir() / SCENE_FILE


def home_joints(params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """The joints theta (5,) (rad) of the workspace centre: q4 mid-stroke, untilted, tool
    down (motor angles of the limbs' lengths there, and the home wrist)."""
    r_A = params.workspace_centre
    return np.concatenate([params.screw_ratio * kin.limb_lengths(r_A, params), params.home_wrist])


def home_qpos(params: TriMuleParameters = TRIMULE) -> np.ndarray:
    """Loop-consistent qpos of the workspace centre (:func:`home_joints`)."""
    model = mujoco.MjModel.from_xml_string(build_mjcf(params))
    return Robot(model, params).plant_state(home_joints(params), np.zeros(5))[0]


def plant_cad(plant: str) -> CadPlant | None:
    """The cad description of a plant of :data:`trimule_mj.names.PLANTS` (None: nominal).

    Raises:
        InputError: an unknown plant name.
    """
    return CAD_PLANT if check_plant(plant) == "cad" else None


def robot_xml(params: TriMuleParameters = TRIMULE, plant: str = "nominal") -> str:
    """The robot's MJCF text (``models/trimule.xml``, with its home keyframe) for ``params``.

    Args:
        params: robot parameters (SI).
        plant: "nominal" (the bundled file) or "cad" (:mod:`trimule_mj.plant.cad`); the home
            keyframe is kinematic, the same for both.
    """
    return build_mjcf(params, home_qpos(params), plant_cad(plant))


def check_step(timestep: float) -> None:
    """An ideal plant's physics step (s): positive and a whole fraction of the control period
    (:func:`~trimule_mj.plant.drive_params.divides_period`, the drive files' rule).

    Raises:
        InputError: naming the value and what it must be.
    """
    from trimule_mj.plant.drive_params import divides_period

    problem = divides_period(timestep)
    if problem:
        raise InputError(f"timestep = {timestep!r} s: {problem}")


def plant_model(
    params: TriMuleParameters = TRIMULE,
    plant: str = "nominal",
    *,
    keyframe: bool = False,
    drive: ServoDrive | None = None,
    timestep: float | None = None,
) -> mujoco.MjModel:
    """The scene's compiled model for ``params`` and ``plant``, built in memory.

    For "nominal" it is the model ``load_robot()`` loads from ``models/scene.xml``, for any
    parameters (e.g. perturbed ones); "cad" is the same robot with the non-axisymmetric
    inertials of :mod:`trimule_mj.plant.cad` (same joints, names and equalities). Without
    ``keyframe`` the robot has no "home" key (computing it costs a second compilation and a
    forward-kinematics solve); the dynamics are the same.

    ``drive``: a servo drive (:mod:`trimule_mj.plant.drive`): rotor bodies, screw and
    reducer compliance, current loop and friction (:func:`~trimule_mj.plant.mjcf.build_mjcf`);
    None: the ideal drive. A servo plant has no keyframe.

    ``timestep``: the ideal drive's physics step (s), with the loops' solref at twice it
    (:func:`~trimule_mj.plant.mjcf.build_mjcf`); None: the bundled step
    (:data:`~trimule_mj.plant.mjcf.TIMESTEP`).

    Raises:
        InputError: an unknown plant name, a keyframe asked of a servo plant or of a plant at
            another step, a ``timestep`` with a servo drive (which names its own), or a step
            that does not divide the control period.
    """
    cad = plant_cad(plant)
    if drive is not None or timestep is not None:
        if keyframe:
            raise InputError("only the bundled ideal plant has a home keyframe (keyframe=True)")
        if drive is not None and timestep is not None:
            raise InputError("a servo drive names its own physics step (timing.physics_dt_s)")
    if drive is not None:
        from trimule_mj.plant.drive import check_timestep

        check_timestep(drive, params)
    if timestep is not None:
        check_step(timestep)
    robot = (
        robot_xml(params, plant)
        if keyframe
        else build_mjcf(params, cad=cad, drive=drive, timestep=timestep)
    )
    return mujoco.MjModel.from_xml_string(build_scene(params), {ROBOT_FILE: robot.encode()})


def write_models(
    directory: str | Path | None = None, params: TriMuleParameters = TRIMULE
) -> list[Path]:
    """Write ``trimule.xml`` and ``scene.xml`` for ``params`` into ``directory``.

    Args:
        directory: where to write (default: ``models/`` of the source tree).
        params: robot parameters (SI).

    Returns:
        The paths written, robot first.
    """
    directory = repo_models_dir() if directory is None else Path(directory)
    written = []
    for name, text in ((ROBOT_FILE, robot_xml(params)), (SCENE_FILE, build_scene(params))):
        path = directory / name
        path.write_text(text)
        written.append(path)
    return written


class Robot:
    """The TriMule: a compiled MuJoCo plant and the analytic kinematics of the same robot.

    Attributes:
        model: the compiled ``mujoco.MjModel``.
        params: the parameters the analytic side uses.
    """

    def __init__(self, model: mujoco.MjModel, params: TriMuleParameters = TRIMULE) -> None:
        self.model = model
        self.params = params
        jnt = model.joint
        self.limb_qpos = np.array([[jnt(n).qposadr[0] for n in limb] for limb in LIMB_JOINTS])
        self.limb_dof = np.array([[jnt(n).dofadr[0] for n in limb] for limb in LIMB_JOINTS])
        self.passive_qpos = np.array([jnt(n).qposadr[0] for n in PASSIVE_JOINTS])
        self.passive_dof = np.array([jnt(n).dofadr[0] for n in PASSIVE_JOINTS])
        self.actuated_qpos = np.array([jnt(n).qposadr[0] for n in ACTUATED_JOINTS])
        self.actuated_dof = np.array([jnt(n).dofadr[0] for n in ACTUATED_JOINTS])
        # The encoders' joints: the slides and wrist hinges themselves (ideal drive), or a
        # servo plant's motor rotors (mjcf.ROTOR_JOINTS), which the drives turn.
        names = {model.joint(i).name for i in range(model.njnt)}
        self.servo = set(ROTOR_JOINTS) <= names
        encoders = ROTOR_JOINTS if self.servo else ACTUATED_JOINTS
        self.encoder_qpos = np.array([jnt(n).qposadr[0] for n in encoders])
        self.encoder_dof = np.array([jnt(n).dofadr[0] for n in encoders])
        s = params.screw_ratio
        self.encoder_scale = np.array([1.0] * 5 if self.servo else [s, s, s, 1.0, 1.0])
        """Encoder reading per unit of the encoder joint's qpos: 2 pi / p on a slide (rad/m),
        1 on a hinge (a rotor or a wrist joint)."""
        self._r_A = params.workspace_centre
        self._fast: dict[str, Any] = {}  # compiled models by variant, made on first use
        self._pvec: np.ndarray | None = None

    def joints_from_qpos(self, qpos: npt.ArrayLike) -> np.ndarray:
        """The five encoder angles (rad) read from a plant qpos (motor angles 2 pi q / p)."""
        qpos = np.asarray(qpos)
        out = qpos[self.actuated_qpos].astype(float)
        out[:3] *= self.params.screw_ratio
        return out

    def joint_velocities_from_qvel(self, qvel: npt.ArrayLike) -> np.ndarray:
        """The five encoder rates (rad/s) read from a plant qvel."""
        out = np.asarray(qvel)[self.actuated_dof].astype(float)
        out[:3] *= self.params.screw_ratio
        return out

    def inverse_kinematics(self, tool_tip: npt.ArrayLike, tool_axis: npt.ArrayLike) -> np.ndarray:
        """Five joint coordinates (rad) for a tool-tip position (m) and tool-axis direction.

        Raises:
            WorkspaceError, SingularityError: see
                :func:`trimule_mj.model.joint_motion.inverse_kinematics`.
        """
        return inverse_kinematics(tool_tip, tool_axis, self.params)

    def forward_kinematics(self, theta3: npt.ArrayLike) -> kin.PlatformPose:
        """Platform pose from the three motor angles (rad), warm-started from the last call."""
        theta3 = np.asarray(theta3, dtype=float).reshape(3)
        r_A = kin.forward_module(theta3 / self.params.screw_ratio, self._r_A, self.params)
        self._r_A = r_A
        return kin.platform_pose(r_A)

    def tool_tip(self, joints5: npt.ArrayLike) -> np.ndarray:
        """Tool-tip position C (m) for five joint coordinates (rad)."""
        joints5 = np.asarray(joints5, dtype=float)
        pose = self.forward_kinematics(joints5[:3])
        return wrist_frames(pose, joints5[3], joints5[4], self.params).tool_tip

    def joint_space_terms(
        self,
        joints5: npt.ArrayLike,
        joint_velocities5: npt.ArrayLike,
        variant: str = "exact",
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M_J (3, 3), C_J (3, 3), G_J (3,)) of eq. (40) from encoder values.

        Forward kinematics (warm-started from this robot's last call) turns the motor angles
        into the platform position; the wrist angles fix the lumped wrist. This is the
        compiled model the controllers use (trimule_mj.model.compiled), equal to the readable
        reference of trimule_mj.model.dynamics to 1e-12.
        tau = M_J theta_ddot + C_J theta_dot + G_J (N m) for the
        three motors, in motor-angle coordinates (rad, rad/s, rad/s^2).

        Args:
            joints5: theta_1..3 (rad), theta_C, theta_A (rad).
            joint_velocities5: their rates (rad/s); the wrist rates are not used (assumption 4).
            variant: "exact" (default) or "paper".
        """
        from trimule_mj.model.compiled import FastModel

        if variant not in self._fast:
            self._fast[variant] = FastModel(self.params, variant)
        M_J, C_J, G_J = self._fast[variant].terms(joints5, joint_velocities5)
        return M_J.copy(), C_J.copy(), G_J.copy()

    def plant_state(
        self, joints5: npt.ArrayLike, joint_velocities5: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """A loop-consistent MuJoCo state (qpos, qvel) for joint coordinates and rates.

        Args:
            joints5: theta_1..3 (motor angles, rad), theta_C, theta_A (rad).
            joint_velocities5: their rates (rad/s).

        Returns:
            (qpos, qvel) of the plant: every Hooke angle, slide and wrist joint set so that the
            three loops close exactly (to forward-kinematics round-off).
        """
        joints5 = np.asarray(joints5, dtype=float).reshape(5)
        rates5 = np.asarray(joint_velocities5, dtype=float).reshape(5)
        s = self.params.screw_ratio
        # A cold start from the workspace centre: the state depends on the joints only,
        # never on earlier calls (compiled Newton, the same iteration as forward_module).
        r_A = self._forward_cold(joints5[:3] / s)
        mk = kin.module_kinematics(r_A, None, "exact", self.params)
        v_A = np.linalg.solve(mk.J, rates5[:3] / s)
        q_dot, w_dot, q4_dot, w4_dot = kin.link_rates(mk, v_A)
        qpos = np.zeros(self.model.nq)
        qvel = np.zeros(self.model.nv)
        for i in range(3):
            a, b = hooke_angles(mk.w[i])
            a_dot, b_dot = hooke_rates(mk.w[i], w_dot[i])
            qpos[self.limb_qpos[i]] = (a, b, mk.q[i])
            qvel[self.limb_dof[i]] = (a_dot, b_dot, q_dot[i])
        a_dot, b_dot = hooke_rates(mk.w4, w4_dot)
        qpos[self.passive_qpos] = (mk.alpha, mk.beta, mk.q4)
        qvel[self.passive_dof] = (a_dot, b_dot, q4_dot)
        qpos[self.actuated_qpos[3:]] = joints5[3:]
        qvel[self.actuated_dof[3:]] = rates5[3:]
        if self.servo:  # the rotors where the unstretched screws and reducers put them
            qpos[self.encoder_qpos] = joints5
            qvel[self.encoder_dof] = rates5
        return qpos, qvel

    def _forward_cold(self, q: np.ndarray) -> np.ndarray:
        """r_A (m) for limb lengths q (m), Newton from the workspace centre."""
        from trimule_mj.model.compiled import forward_kinematics, pack_parameters

        if self._pvec is None:
            self._pvec = pack_parameters(self.params)
        return forward_kinematics(q, self.params.workspace_centre, self._pvec)


def load_robot(
    path: str | Path | None = None, params: TriMuleParameters = TRIMULE, plant: str = "nominal"
) -> Robot:
    """Load the TriMule plant (the bundled ``models/scene.xml`` unless ``path`` is given).

    ``path`` may name either model file: the scene (robot, floor and light) or the robot
    alone (``trimule.xml``); their dynamics are the same. ``plant="cad"`` builds the cad
    plant's scene in memory instead (:func:`plant_model`, with the home keyframe); it has
    no file, so it takes no ``path``.

    Raises:
        InputError: the file is missing or MuJoCo cannot compile it; an unknown plant, or a
            path with the cad plant.
    """
    if check_plant(plant) == "cad":
        if path is not None:
            raise InputError(f"plant 'cad' is built in memory; it takes no model file ({path})")
        return Robot(plant_model(params, plant, keyframe=True), params)
    path = bundled_model_path() if path is None else Path(path)
    if not path.is_file():
        raise InputError(f"model file not found: {path}")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise InputError(f"cannot compile model {path}: {exc}") from None
    return Robot(model, params)
