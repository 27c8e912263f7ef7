"""The paper's Fig. 6 check: analytic driving torque against the MuJoCo plant along a path.

Two plants: "locked_wrist" holds the wrist at its start angles while the parallel module
follows the path, so the analytic model's assumptions hold exactly (assumption 4, the wrist a
rigid lump on the platform); "full" lets the wrist follow its commands, whose relative motion
the lumped model does not see. The plant torque comes from the closed-chain inverse dynamics
of :class:`trimule_mj.plant.probe.PlantProbe` at loop-consistent states.

The simulated plant is selectable (:data:`trimule_mj.names.PLANTS`): the nominal one meets
the model's assumption 3 (axisymmetric links) and matches it to round-off with the wrist
locked; the cad one (:mod:`trimule_mj.plant.cad`) does not, and the gap is its measure.
The analytic side always uses the robot's parameters, i.e. the axisymmetric model.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from trimule_mj.model.compiled import forward_kinematics, pack_parameters, torques_batch
from trimule_mj.names import TORQUE_PLANTS, VARIANTS, check_plant, check_variant
from trimule_mj.parameters import TriMuleParameters
from trimule_mj.path.program import Reference
from trimule_mj.plant.probe import PlantProbe
from trimule_mj.plant.robot import Robot, plant_model

PLANTS = TORQUE_PLANTS
"""The wrist modes of the check (locked or moving), as its importers name them; not to be
confused with :data:`trimule_mj.names.PLANTS`, the simulated plants."""
TORQUE_DT = 0.01
"""Sampling step of the torque check (s): 1601 samples over the 16 s S path."""


@dataclass
class TorqueCheck:
    """Torque traces along the path and their comparison.

    Attributes:
        t: (N,) sample times (s).
        plant: {plant name: (N, 3) plant motor torques (N m)}.
        analytic: {(plant name, variant): (N, 3) analytic motor torques (N m)}.
    """

    t: np.ndarray
    plant: dict[str, np.ndarray]
    analytic: dict[tuple[str, str], np.ndarray]

    def summary(self) -> dict[str, dict[str, dict[str, Any]]]:
        """torques.json: per plant and variant rms/max difference, peak torque, rel. rms."""
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for (plant, variant), tau in self.analytic.items():
            ref = self.plant[plant]
            diff = tau - ref
            rms = np.sqrt(np.mean(diff**2, axis=0))
            peak = np.max(np.abs(ref), axis=0)
            out.setdefault(plant, {})[variant] = {
                "rms_diff_Nm": rms.tolist(),
                "max_abs_diff_Nm": np.max(np.abs(diff), axis=0).tolist(),
                "peak_torque_Nm": peak.tolist(),
                "rel_rms": (rms / peak).tolist(),
            }
        return out


def plant_torques(
    robot: Robot,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    theta_ddot: np.ndarray,
    advance: Callable[[int], object] | None = None,
) -> np.ndarray:
    """(N, 3) motor torques (N m) of the plant's closed-chain inverse dynamics at each sample.

    Args:
        theta, theta_dot, theta_ddot: (N, 5) joint positions, rates, accelerations.
        advance: called with 1 after each sample (a progress bar's update), if given.
    """
    probe = PlantProbe(robot)
    s = robot.params.screw_ratio
    out = np.empty((len(theta), 3))
    for k in range(len(theta)):
        qpos, qvel = robot.plant_state(theta[k], theta_dot[k])
        probe.set_state(qpos, qvel)
        actuated_acc = np.r_[theta_ddot[k, :3] / s, theta_ddot[k, 3:]]
        tau, _ = probe.inverse_dynamics(probe.consistent_qacc(actuated_acc))
        out[k] = tau[:3]
        if advance is not None:
            advance(1)
    return out


def analytic_torques(
    robot: Robot,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    theta_ddot: np.ndarray,
    variant: str = "exact",
) -> np.ndarray:
    """(N, 3) motor torques (N m) of eq. (40) from joint samples (motor angles through FK).

    Batched through the compiled model: forward kinematics warm-started sample to sample,
    then the terms and torques of all samples in one compiled call.
    """
    return parameter_torques(robot.params, theta, theta_dot, theta_ddot, variant)


def parameter_torques(
    params: TriMuleParameters,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    theta_ddot: np.ndarray,
    variant: str = "exact",
) -> np.ndarray:
    """:func:`analytic_torques` from the robot's parameters alone: no MuJoCo model is loaded
    (so MuJoCo's last-loaded XML, which ``mj_saveLastXML`` writes, stays the caller's)."""
    check_variant(variant)
    pvec = pack_parameters(params)
    s = params.screw_ratio
    r_A = forward_kinematics(theta[:, :3] / s, params.workspace_centre, pvec)
    return torques_batch(
        r_A,
        np.ascontiguousarray(theta_dot[:, :3]),
        np.ascontiguousarray(theta_ddot[:, :3]),
        np.ascontiguousarray(theta[:, 3]),
        np.ascontiguousarray(theta[:, 4]),
        variant == "exact",
        pvec,
    )


def friction_torques(drive: Any, theta_dot: np.ndarray) -> np.ndarray:
    """(N, 3) torque (N m) each motor of ``drive`` spends on its friction at the steady rates
    ``theta_dot`` (N, 5) (rad/s): minus :meth:`~trimule_mj.plant.drive.Friction.steady`, the
    LuGre model's steady curve; zeros for a drive without friction."""
    rates = np.asarray(theta_dot, dtype=float)[:, :3]
    if not drive.friction:
        return np.zeros_like(rates)
    return -np.asarray(drive.screw_friction.steady(rates))


def torque_check(
    robot: Robot,
    trajectory: Reference,
    variants: tuple[str, ...] = VARIANTS,
    dt: float = TORQUE_DT,
    plant: str | None = None,
    progress: bool | None = False,
    drive: Any = None,
    model: Any = None,
) -> TorqueCheck:
    """Run the Fig. 6 comparison for both wrist modes and the given model variants.

    Args:
        robot: the robot; its parameters feed the analytic model.
        trajectory: the path, sampled every ``dt`` (s).
        variants: analytic model variants.
        dt: sampling step (s).
        plant: the simulated plant, one of :data:`trimule_mj.names.PLANTS`, built from
            ``robot.params``; None: ``robot.model`` as it is.
        progress: a tqdm bar on stderr over the plant's samples (where the check's time
            goes), shown once it has taken 1 s; None shows it when stderr is a terminal.
        drive: a :class:`~trimule_mj.plant.drive.ServoDrive` (None: the ideal drive). Along
            the commanded path a servo drive's screws carry the same forces (the rotors'
            inertia is the ideal drive's armature, the stretch is quasi-static), so its motors
            add only their friction: :func:`friction_torques` at the path's motor rates.
        model: an identified model (:class:`~trimule_mj.model.identified.IdentifiedModel`),
            compared too as the "identified" variant: the exact model with its parameters
            plus its friction, FC sign(theta_dot) + FV theta_dot + OFF per screw motor.

    Raises:
        InputError: an unknown plant or variant.
    """
    from tqdm import tqdm

    for variant in variants:
        check_variant(variant)
    simulated = (
        robot
        if plant is None
        else Robot(plant_model(robot.params, check_plant(plant)), robot.params)
    )
    n = int(round(trajectory.duration / dt)) + 1
    t = trajectory.start_time + dt * np.arange(n)
    theta, theta_dot, theta_ddot = trajectory.sample(t)
    plants: dict[str, np.ndarray] = {}
    analytic: dict[tuple[str, str], np.ndarray] = {}
    with tqdm(
        total=len(TORQUE_PLANTS) * n,
        desc="torque check (plant inverse dynamics)",
        unit="sample",
        file=sys.stderr,
        disable=not (sys.stderr.isatty() if progress is None else progress),
        delay=1.0,
    ) as bar:
        for mode in TORQUE_PLANTS:
            th, th_d, th_dd = theta.copy(), theta_dot.copy(), theta_ddot.copy()
            if mode == "locked_wrist":
                th[:, 3:] = theta[0, 3:]
                th_d[:, 3:] = 0.0
                th_dd[:, 3:] = 0.0
            bar.set_postfix_str(mode, refresh=False)
            plants[mode] = plant_torques(simulated, th, th_d, th_dd, bar.update)
            if drive is not None:
                plants[mode] = plants[mode] + friction_torques(drive, th_d)
            for variant in variants:
                analytic[(mode, variant)] = analytic_torques(robot, th, th_d, th_dd, variant)
            if model is not None:
                analytic[(mode, "identified")] = identified_torques(model, th, th_d, th_dd)
    return TorqueCheck(t, plants, analytic)


def identified_torques(
    model: Any, theta: np.ndarray, theta_dot: np.ndarray, theta_ddot: np.ndarray
) -> np.ndarray:
    """(N, 3) motor torques (N m) of an identified model at joint samples (N, 5): the exact
    variant with its parameters (the laws' model) plus its friction
    FC sign(theta_dot) + FV theta_dot + OFF."""
    f = np.asarray(model.friction, dtype=float)
    rate = np.asarray(theta_dot, dtype=float)[:, :3]
    rigid = parameter_torques(model.params, theta, theta_dot, theta_ddot, "exact")
    return rigid + f[:, 0] * np.sign(rate) + f[:, 1] * rate + f[:, 2]
