"""The compiled control tick equals the laws, the numpy model and MuJoCo, tick by tick."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import random_tool_poses

import trimule_mj as tm
from trimule_mj.control import bundled_gains_path, load_gains
from trimule_mj.model import dynamics as dyn
from trimule_mj.model import kinematics as kin
from trimule_mj.model.compiled import FastModel
from trimule_mj.names import LAWS
from trimule_mj.plant.probe import CONNECT_SITES, PlantProbe
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.ticks import compiled_tick


@pytest.mark.parametrize("controller", LAWS)
@pytest.mark.parametrize("variant", ["exact", "paper"])
def test_compiled_tick_equals_reference(robot, controller: str, variant: str) -> None:
    p = tm.TRIMULE
    s = p.screw_ratio
    scale = np.array([s, s, s, 1.0, 1.0])
    limits = np.array([p.motor_torque_limit] * 3 + [p.wrist_torque_limit] * 2)
    adr = np.r_[robot.actuated_qpos, robot.actuated_dof].astype(np.int64)
    gains = load_gains(bundled_gains_path(controller))
    rng = np.random.default_rng(31)
    poses = random_tool_poses(40, seed=32)
    n = len(poses)
    ref = np.array([robot.inverse_kinematics(tip, axis) for tip, axis in poses])
    ref_dot = rng.normal(scale=[20, 20, 20, 0.2, 0.2], size=(n, 5))
    ref_ddot = rng.normal(scale=[500, 500, 500, 2, 2], size=(n, 5))
    dist = rng.normal(scale=0.14, size=(n, 3))
    tool_force = rng.normal(scale=50.0, size=(n, 3))
    tool_site, tool_body = robot.model.site("tool_tip").id, robot.model.body("a_axis").id
    law, wrist = gains.build()
    fast_law, fast_wrist = gains.build()
    fast = FastModel(p, variant)
    rows = io.TRACE.new(robot.model.nq, rows=n)
    probe = PlantProbe(robot)
    site_pairs = np.array(
        [[robot.model.site(a).id, robot.model.site(b).id] for a, b in CONNECT_SITES]
    )
    icfg = io.pack_config(
        adr[:5], adr[5:], tool_site, tool_body, fast_law.uses_model, variant == "exact", site_pairs
    )
    consts = io.pack_constants(
        scale,
        limits,
        50.0,
        1e-3,
        fast_wrist.kernel_gains(),
        fast.parameter_vector,
        fast_law.gain_vector(),
    )
    work = io.pack_work(fast.r_A, np.zeros(2), fast_law.state)
    schedule = io.pack_schedule(ref, ref_dot, ref_ddot, dist, tool_force)
    run = compiled_tick(fast_law.kernel)
    worst = 0.0
    for k in range(n):
        # The plant a little off the reference: errors of ~1e-3 rad, rates off by ~0.1 rad/s.
        joints = ref[k] + rng.normal(scale=[2e-3, 2e-3, 2e-3, 1e-4, 1e-4])
        rates = ref_dot[k] + rng.normal(scale=[0.1, 0.1, 0.1, 1e-3, 1e-3])
        qpos, qvel = robot.plant_state(joints, rates)
        ctrl, qfrc = np.zeros(5), np.zeros(robot.model.nv)
        xfrc = np.zeros((robot.model.nbody, 6))
        warm = io.WORK.view(work, "r_state").copy()  # both FK solves start from it
        probe.set_state(qpos, qvel)
        status = run(
            k,
            (qpos, qvel, probe.data.site_xpos, probe.data.site_xmat, probe.data.xipos, ctrl)
            + (qfrc, xfrc, icfg, consts, schedule, rows, work),
        )
        # The tool force acts at the tool tip: the same generalized force as mj_applyFT.
        qfrc_ft = np.zeros(robot.model.nv)
        mujoco.mj_applyFT(
            robot.model,
            probe.data,
            tool_force[k],
            np.zeros(3),
            probe.data.site("tool_tip").xpos,
            tool_body,
            qfrc_ft,
        )
        J = np.zeros((3, robot.model.nv))
        mujoco.mj_jacBody(robot.model, probe.data, J, None, tool_body)
        Jr = np.zeros((3, robot.model.nv))
        mujoco.mj_jacBodyCom(robot.model, probe.data, J, Jr, tool_body)
        generalized = J.T @ xfrc[tool_body, :3] + Jr.T @ xfrc[tool_body, 3:]
        np.testing.assert_allclose(generalized, qfrc_ft, rtol=1e-12, atol=1e-12)
        assert status == io.OK
        # Reference: encoders -> numpy FK and model -> the law class -> wrist PID -> saturation.
        theta = robot.joints_from_qpos(qpos)
        theta_dot = robot.joint_velocities_from_qvel(qvel)
        e, e_dot = theta - ref[k], theta_dot - ref_dot[k]
        terms = None
        if law.uses_model:
            r_A = kin.forward_module(theta[:3] / s, guess=warm)
            t = dyn.joint_space_terms_at(r_A, theta_dot[:3], theta[3], theta[4], variant)
            terms = (t.M_J, t.C_J, t.G_J)
        out = law.compute(e[:3], e_dot[:3], theta_dot[:3], ref_ddot[k, :3], terms, 1e-3)
        tau = np.clip(np.r_[out.tau, wrist.torque(e[3:], e_dot[3:], 1e-3)], -limits, limits)
        scale_tau = np.max(np.abs(tau))
        worst = max(worst, float(np.max(np.abs(ctrl - tau)) / scale_tau))
        np.testing.assert_array_equal(qfrc[robot.actuated_dof[:3]], s * dist[k])
        np.testing.assert_allclose(io.TRACE.view(rows, "tau")[k], ctrl, rtol=0)
        assert io.TRACE.view(rows, "loop_closure")[k] == probe.loop_closure() < 1e-10
        # The tool tip and axis of this state, as MuJoCo's kinematics put them.
        site = probe.data.site("tool_tip")
        assert np.array_equal(io.TRACE.view(rows, "tip")[k], site.xpos)
        assert np.array_equal(io.TRACE.view(rows, "axis")[k], site.xmat.reshape(3, 3)[:, 2])
        np.testing.assert_allclose(io.TRACE.view(rows, "theta")[k], theta, rtol=1e-15)
        if controller != "pid":
            np.testing.assert_allclose(io.TRACE.view(rows, "s")[k], out.s, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(io.TRACE.view(rows, "epsilon")[k], out.epsilon, rtol=1e-12)
    assert worst < 1e-12, worst


def test_torques_saturate_at_the_drive_limits(robot) -> None:
    p = tm.TRIMULE
    s = p.screw_ratio
    scale = np.array([s, s, s, 1.0, 1.0])
    limits = np.array([p.motor_torque_limit] * 3 + [p.wrist_torque_limit] * 2)
    adr = np.r_[robot.actuated_qpos, robot.actuated_dof].astype(np.int64)
    law, wrist = load_gains(bundled_gains_path("smc")).build()
    ref = robot.inverse_kinematics([0.0, -0.24, 0.92], [0.0, -0.98, 0.16])[None]
    joints = ref[0] + np.array([20.0, -20.0, 20.0, 0.2, -0.2])  # far off: every drive saturates
    qpos, qvel = robot.plant_state(joints, np.zeros(5))
    probe = PlantProbe(robot)
    probe.set_state(qpos, qvel)
    ctrl = np.zeros(5)
    fast = FastModel(p, "exact")
    rows = io.TRACE.new(robot.model.nq, rows=1)
    pairs = np.array([[robot.model.site(a).id, robot.model.site(b).id] for a, b in CONNECT_SITES])
    tool_site, tool_body = robot.model.site("tool_tip").id, robot.model.body("a_axis").id
    icfg = io.pack_config(adr[:5], adr[5:], tool_site, tool_body, True, True, pairs)
    consts = io.pack_constants(
        scale, limits, 50.0, 1e-3, wrist.kernel_gains(), fast.parameter_vector, law.gain_vector()
    )
    work = io.pack_work(fast.r_A, np.zeros(2), law.state)
    schedule = io.pack_schedule(
        ref, np.zeros((1, 5)), np.zeros((1, 5)), np.zeros((1, 3)), np.zeros((1, 3))
    )
    arrays = io.TickArrays(
        qpos,
        qvel,
        probe.data.site_xpos,
        probe.data.site_xmat,
        probe.data.xipos,
        ctrl,
        np.zeros(robot.model.nv),
        np.zeros((robot.model.nbody, 6)),
        icfg,
        consts,
        schedule,
        rows,
        work,
    )
    status = compiled_tick(law.kernel)(0, tuple(arrays))
    assert status == io.OK
    # e > 0 on motors 1, 3 and theta_C pushes the torque negative, and the other way round.
    np.testing.assert_array_equal(ctrl, limits * np.array([-1, 1, -1, -1, 1]))
