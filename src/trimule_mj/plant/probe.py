"""The MuJoCo plant seen from outside: loop closure, consistent accelerations, inverse dynamics.

MuJoCo's equality constraints are soft and ``mj_inverse`` is not a closed-chain inverse
dynamics. Here the actuator torques come from the plant's own mass matrix M, bias c and
equality Jacobian J_eq by solving

.. math:: M \\ddot q + c = S^T \\tau + J_{eq}^T \\lambda

for (tau, lambda) at a loop-consistent (qpos, qvel, qacc).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import numpy.typing as npt

from trimule_mj.errors import InputError
from trimule_mj.plant.robot import Robot

if TYPE_CHECKING:
    from trimule_mj.plant.drive import ServoDrive

CONNECT_SITES = (("A1_limb", "A1_platform"), ("A2_limb", "A2_platform"), ("A3_limb", "A3_platform"))


class PlantProbe:
    """Reads the compiled plant's kinematic and dynamic terms at states it is given.

    It owns its own ``MjData`` so that it never disturbs a running simulation.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._site_ids = np.array(
            [[m.site(a).id, m.site(b).id] for a, b in CONNECT_SITES], dtype=int
        )
        # Actuator transmission S^T: generalized force of unit ctrl on each dof (nv x nu).
        self.S_T = np.zeros((m.nv, m.nu))
        for k in range(m.nu):
            dof = m.jnt_dofadr[m.actuator_trnid[k, 0]]
            self.S_T[dof, k] = m.actuator_gear[k, 0]

    def set_state(self, qpos: npt.ArrayLike, qvel: npt.ArrayLike | None = None) -> None:
        """Load (qpos, qvel) into the probe and run position/velocity stages and the RNE."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = 0.0 if qvel is None else qvel
        mujoco.mj_forward(self.model, d)

    def loop_closure(self, qpos: npt.ArrayLike | None = None) -> float:
        """Largest distance (m) between the paired A_i sites (current state if qpos is None)."""
        if qpos is not None:
            self.data.qpos[:] = qpos
            mujoco.mj_kinematics(self.model, self.data)
        return loop_closure_residual(self.data, self._site_ids)

    def equality_jacobian(self) -> tuple[np.ndarray, np.ndarray]:
        """(J_eq (9 x nv), J_eq_dot @ qvel (9,)) of the three connects at the loaded state."""
        m, d = self.model, self.data
        J = np.zeros((9, m.nv))
        Jdq = np.zeros(9)
        jp1, jp2 = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for k, (s1, s2) in enumerate(self._site_ids):
            mujoco.mj_jacSite(m, d, jp1, None, s1)
            mujoco.mj_jacSite(m, d, jp2, None, s2)
            J[3 * k : 3 * k + 3] = jp1 - jp2
            mujoco.mj_jacDot(m, d, jp1, None, d.site_xpos[s1], m.site_bodyid[s1])
            mujoco.mj_jacDot(m, d, jp2, None, d.site_xpos[s2], m.site_bodyid[s2])
            Jdq[3 * k : 3 * k + 3] = (jp1 - jp2) @ d.qvel
        return J, Jdq

    def consistent_qacc(self, actuated_qacc: npt.ArrayLike) -> np.ndarray:
        """qacc (nv,) that keeps the loops closed, J_eq qacc + J_eq_dot qvel = 0, for the given
        accelerations of the five actuated plant joints (m/s^2 for slides, rad/s^2 for hinges)."""
        J, Jdq = self.equality_jacobian()
        nv = self.model.nv
        A = np.zeros((9 + 5, nv))
        rhs = np.zeros(9 + 5)
        A[:9], rhs[:9] = J, -Jdq
        A[9 + np.arange(5), self.robot.actuated_dof] = 1.0
        rhs[9:] = actuated_qacc
        return np.linalg.solve(A, rhs)

    def inverse_dynamics(self, qacc: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Actuator ctrl (N m; nu,) and connect forces lambda (N; 9,) for qacc at the loaded state.

        Solves M qacc + c = S^T tau + J_eq^T lambda with the plant's own terms; passive forces
        (joint damping, if the model has any) enter through qfrc_passive.
        """
        m, d = self.model, self.data
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        J, _ = self.equality_jacobian()
        rhs = M @ np.asarray(qacc) + d.qfrc_bias - d.qfrc_passive
        sol = np.linalg.solve(np.hstack([self.S_T, J.T]), rhs)
        return sol[: m.nu], sol[m.nu :]

    def mechanical_energy(self) -> float:
        """Kinetic plus gravitational potential energy (J) of the loaded state."""
        m, d = self.model, self.data
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        kinetic = 0.5 * d.qvel @ M @ d.qvel
        potential = -float(np.sum(m.body_mass * (d.xipos @ m.opt.gravity)))
        return float(kinetic + potential)


def loop_closure_residual(data: mujoco.MjData, site_ids: np.ndarray) -> float:
    """Largest distance (m) between paired sites (rows of ``site_ids``) in ``data``."""
    x = data.site_xpos
    return float(np.max(np.linalg.norm(x[site_ids[:, 0]] - x[site_ids[:, 1]], axis=1)))


def kinematics_of_rows(
    model: mujoco.MjModel,
    qpos_rows: npt.ArrayLike,
    sites: Sequence[int] = (),
    bodies: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's forward kinematics (``mj_kinematics``) of every row of ``qpos_rows``.

    On a scratch MjData, row by row (about 1.5 us a row for the TriMule, copies included).

    Args:
        model: the compiled model.
        qpos_rows: (K, nq) joint positions (m, rad; quaternions for free and ball joints).
        sites: ids of the sites whose frames to return.
        bodies: whether to copy out the bodies' poses (else xpos, xquat come back empty).

    Returns:
        xpos (K, nbody, 3) (m), xquat (K, nbody, 4) (w, x, y, z), site_xpos (K, len(sites), 3)
        (m) and site_xmat (K, len(sites), 3, 3) (rotation, columns the site's axes), all in
        the world frame.

    Raises:
        InputError: ``qpos_rows`` is not (K, nq).
    """
    qpos_rows = np.asarray(qpos_rows, dtype=np.float64)
    if qpos_rows.ndim != 2 or qpos_rows.shape[1] != model.nq:
        raise InputError(f"qpos rows must be (N, {model.nq}), got {qpos_rows.shape}")
    site_ids = np.asarray(list(sites), dtype=int)
    data = mujoco.MjData(model)
    # Each row's results are kept as bytes: a C buffer's tobytes() is the cheapest copy there
    # is from Python (a numpy slice assignment per row costs over twice as much), and the
    # views of MjData are fetched once (each attribute access builds a new numpy view).
    d_qpos = data.qpos
    want_sites = len(site_ids) > 0
    outputs = ([data.xpos, data.xquat] if bodies else []) + (
        [data.site_xpos, data.site_xmat] if want_sites else []
    )
    rows: list[list[bytes]] = [[] for _ in outputs]
    copies = [(keep.append, out.tobytes) for keep, out in zip(rows, outputs, strict=True)]
    kinematics = mujoco.mj_kinematics
    for q in qpos_rows:
        d_qpos[:] = q
        kinematics(model, data)
        for keep, copy in copies:
            keep(copy())
    k = len(qpos_rows)
    stacked = iter(
        [
            np.frombuffer(bytearray().join(r)).reshape(k, *out.shape)
            for r, out in zip(rows, outputs, strict=True)
        ]
    )
    xpos, xquat = (
        (next(stacked), next(stacked)) if bodies else (np.empty((k, 0, 3)), np.empty((k, 0, 4)))
    )
    if not want_sites:
        return xpos, xquat, np.empty((k, 0, 3)), np.empty((k, 0, 3, 3))
    site_xpos = next(stacked)[:, site_ids]
    site_xmat = next(stacked).reshape(k, model.nsite, 3, 3)[:, site_ids]
    return xpos, xquat, site_xpos, site_xmat


def held_state(
    robot: Robot, drive: ServoDrive, joints5: npt.ArrayLike, iterations: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """A servo plant held at servo-on: its rotors at ``joints5`` (rad; the encoders' angles),
    the rest in static equilibrium under gravity, the screws and reducers deflected by the
    load; and the torques the drives apply to hold it there (docs/design.md, "The held start").

    The load side's holding forces f (N on the three slides, N m on the wrist hinges) solve
    the closed chain's statics with the plant's own terms, c = S^T f + J_eq^T lambda on every
    dof but the rotors' (c: MuJoCo's bias, gravity at rest); the screws and reducers carry them
    as a deflection, q = (p / 2 pi) theta_m - f / k and theta = theta_m - f / k_w; the loops
    are closed again at the deflected slides, and f is solved there anew (``iterations``
    times: a few micrometres move f by parts in 1e-6). The drives' torques at the rotors are
    then (p / 2 pi) f on a screw motor and f on a wrist rotor (output side).

    Args:
        robot: the servo plant (its rotors are the encoders' joints).
        drive: its servo drive (the screws' and reducers' stiffness).
        joints5: the rotors' angles theta_1..3 (motor angles), theta_C, theta_A (rad).
        iterations: how often f is solved at the deflected state.

    Returns:
        (qpos of the held plant, the five drives' holding torques (N m)).

    Raises:
        InputError: ``robot`` is not a servo plant.
    """
    if not robot.servo:
        raise InputError("held_state needs a servo plant (a drive's rotors)")
    theta_m = np.asarray(joints5, dtype=float).reshape(5)
    probe = PlantProbe(robot)
    m = robot.model
    s = robot.params.screw_ratio
    load_dofs = np.setdiff1d(np.arange(m.nv), robot.encoder_dof)
    S = np.zeros((m.nv, 5))
    S[robot.actuated_dof, np.arange(5)] = 1.0
    stiffness = np.array([drive.screw_stiffness] * 3 + [drive.wrist_stiffness] * 2)
    load = theta_m.copy()
    f = np.zeros(5)
    for _ in range(iterations + 1):
        qpos, _ = robot.plant_state(load, np.zeros(5))
        qpos[robot.encoder_qpos] = theta_m
        probe.set_state(qpos)
        J, _ = probe.equality_jacobian()
        A = np.hstack([S[load_dofs], J[:, load_dofs].T])
        f = np.linalg.solve(A, probe.data.qfrc_bias[load_dofs])[:5]
        # The deflection in encoder units: s (f / k) on a slide's motor angle, f / k_w on a hinge.
        load = theta_m - np.r_[s * f[:3] / stiffness[:3], f[3:] / stiffness[3:]]
    return _static_solve(probe, qpos, np.r_[f[:3] / s, f[3:]], load_dofs)


def _static_solve(
    probe: PlantProbe, qpos: np.ndarray, torque: np.ndarray, free: np.ndarray, steps: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Newton on MuJoCo's own accelerations at rest: the ``free`` dofs' positions (hinges and
    slides, one qpos per dof) and the five drives' torques such that qacc = 0 with the drives'
    command and current-loop state at ``torque`` (N m). The rigid statics of
    :func:`held_state` leave the loops' soft constraints (solref, solimp) out; this takes them
    in, so the held plant does not sag by the few tens of nanometres they give (a few encoder
    counts of rotor). Finite-difference Jacobian, ``steps`` updates."""
    m, d = probe.model, probe.data
    acts = m.actuator_actadr[:5]

    def qacc(q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        d.qpos[:], d.qvel[:] = q, 0.0
        d.ctrl[:5] = tau
        d.act[acts[acts >= 0]] = tau[acts >= 0]
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    q, tau = qpos.copy(), torque.copy()
    h_q, h_tau = 1e-9, 1e-6
    for _ in range(steps):
        r = qacc(q, tau)
        J = np.zeros((m.nv, len(free) + 5))
        for c, dof in enumerate(free):
            dq = q.copy()
            dq[m.jnt_qposadr[m.dof_jntid[dof]]] += h_q
            J[:, c] = (qacc(dq, tau) - r) / h_q
        for k in range(5):
            dt = tau.copy()
            dt[k] += h_tau
            J[:, len(free) + k] = (qacc(q, dt) - r) / h_tau
        x = np.linalg.lstsq(J, -r, rcond=None)[0]
        q[m.jnt_qposadr[m.dof_jntid[free]]] += x[: len(free)]
        tau = tau + x[len(free) :]
    return q, tau
