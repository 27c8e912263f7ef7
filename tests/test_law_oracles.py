"""Every law in the closed loop against an oracle that shares no code with its tick.

Each built-in law runs on the plant; then, tick by tick, its torque is recomputed from the
encoder traces by a numpy transcription of the law's equation written here (not the law's
kernel) with M_J, C_J, G_J from the numpy reference model at the encoder state (not the
compiled model). A flipped sign, a swapped gain or a stale state anywhere in the tick (sense,
the kernel, actuate) shows. The paper's printed model variant is checked the same way.
"""

from __future__ import annotations

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.control import bundled_gains_path, load_gains
from trimule_mj.model import dynamics as dyn
from trimule_mj.model import kinematics as kin
from trimule_mj.names import LAWS
from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

DURATION = 0.2
"""Simulated time of each checked run (s): 200 ticks."""


def sgn(x: np.ndarray) -> np.ndarray:
    return np.sign(x)


def oracle_torques(controller: str, traces: dict, gains: dict, variant: str) -> dict:
    """tau (n, 3) and, for the sliding laws, s and epsilon, from the traces alone."""
    p = tm.TRIMULE
    s_ratio = p.screw_ratio
    theta, theta_dot = traces["theta"], traces["theta_dot"]
    e, e_dot, r_ddot = traces["e"][:, :3], traces["e_dot"][:, :3], traces["theta_r_ddot"][:, :3]
    dt = float(traces["t"][1] - traces["t"][0])
    n = len(theta)
    tau = np.zeros((n, 3))
    s_out = np.full((n, 3), np.nan)
    eps_out = np.full((n, 3), np.nan)
    integral = np.zeros(3)
    z = np.zeros(3)
    r_A = None
    for k in range(n):
        r_A = kin.forward_module(theta[k, :3] / s_ratio, r_A)
        terms = dyn.joint_space_terms_at(
            r_A, theta_dot[k, :3], theta[k, 3], theta[k, 4], variant, p
        )
        M, C, G = terms.M_J, terms.C_J, terms.G_J
        model_rate = C @ theta_dot[k, :3] + G

        g = gains
        if controller == "pid":
            integral += e[k] * dt
            bound = g["integral_limit_Nm"] / g["ki"]
            integral = np.clip(integral, -bound, bound)
            tau[k] = -(g["kp"] * e[k] + g["ki"] * integral + g["kd"] * e_dot[k])
            continue
        if controller == "ctc":
            tau[k] = M @ (r_ddot[k] - g["kd"] * e_dot[k] - g["kp"] * e[k]) + model_rate
            continue
        if controller == "cascade":  # the velocity loop at the tick: the ideal drive's
            r_dot = theta_dot[k, :3] - e_dot[k]
            omega = r_dot - g["kv"] * e[k]
            share = g["model_ff"]
            ff = (1 - share) * g["inertia"] * r_ddot[k] + share * (M @ r_ddot[k] + C @ r_dot + G)
            err = omega - theta_dot[k, :3]
            integral += err * dt
            bound = g["integral_limit_Nm"] / g["ki_w"]
            integral = np.clip(integral, -bound, bound)
            tau[k] = ff + g["kp_w"] * err + g["ki_w"] * integral
            continue
        s = g["C"] * e[k] + e_dot[k]
        s_out[k] = s
        if controller == "smc":
            eps = g["epsilon"]
            switch = eps * sgn(s)
        elif controller == "msmc":
            ae = np.abs(e[k])
            eps = g["h"] * ae / (1.0 + ae) * np.exp(-g["delta"] * np.abs(s))  # eq. (52)
            switch = eps * sgn(s)
        elif controller == "bl_smc":
            eps = g["epsilon"]
            switch = eps * np.clip(s / g["phi"], -1.0, 1.0)
        elif controller == "st_smc":
            eps = np.full(3, np.nan)
            switch = -(-g["k1"] * np.sqrt(np.abs(s)) * sgn(s) + z)
            z = z - g["k2"] * sgn(s) * dt
        else:
            raise AssertionError(controller)
        eps_out[k] = eps
        tau[k] = M @ (r_ddot[k] - switch - g["k"] * s - g["C"] * e_dot[k]) + model_rate  # (48)
    return {"tau": tau, "s": s_out, "epsilon": eps_out}


@pytest.mark.parametrize(
    ("controller", "variant"), [(c, "exact") for c in LAWS] + [("msmc", "paper"), ("smc", "paper")]
)
def test_each_law_in_the_loop_equals_its_equation(controller: str, variant: str) -> None:
    robot = tm.load_robot()
    bundled = load_gains(bundled_gains_path(controller))
    # Every per-motor gain made different on each motor (the bundled ones are equal), so that
    # a kernel reading motor 1's gain for motor 2 shows.
    spread = np.array([1.0, 1.1, 0.9])
    distinct = bundled.with_active(
        **{k: (v * spread).tolist() for k, v in bundled.active.items() if np.ndim(v) == 1}
    )
    if controller == "cascade":  # both feedforwards at once: J's and the model's
        distinct = distinct.with_active(model_ff=0.5)
    spec = RunSpec(controller, "dis1", 2, variant=variant, duration=DURATION, gains=distinct)
    run = run_closed_loop(robot, tm.s_path(), spec)
    gains = distinct.active
    assert all(len(set(np.ravel(v))) == 3 for v in gains.values() if np.ndim(v) == 1)
    want = oracle_torques(controller, run.traces, gains, variant)
    got = run.traces["tau"][:, :3]
    assert np.all(np.abs(got) < robot.params.motor_torque_limit)  # unsaturated: comparable
    # The numpy and the compiled model agree to 1e-12 (test_fastmodel); the torques are O(1)
    # N m, so 1e-9 N m leaves three decades for the arithmetic's order.
    np.testing.assert_allclose(got, want["tau"], rtol=0, atol=1e-9)
    if controller in ("smc", "msmc", "bl_smc", "st_smc"):
        np.testing.assert_allclose(run.traces["s"], want["s"], rtol=0, atol=1e-12)
    if controller in ("smc", "msmc", "bl_smc"):
        np.testing.assert_allclose(run.traces["epsilon"], want["epsilon"], rtol=1e-12, atol=0)
    # The run tracked at all, so the comparison above is not of two diverging runs: measured
    # 2026-12-18 (dis1, seed 2, 0.3 s), max |e| 2.2e-3 (bl_smc) to 1.6e-2 rad (ctc), and
    # 5.9e-2 rad for PID's start transient; bound: the PID's, with a margin of 1.7.
    assert max(run.metrics["max_abs_err_rad"]) < 0.1


def test_paper_variant_runs_differ_from_exact_ones() -> None:
    """The variant reaches the controller's model: the same run under the paper's printed
    kinematics gives other torques (by the Hooke spin terms, 1e-4 relative at most)."""
    robot, path = tm.load_robot(), tm.s_path()
    exact = run_closed_loop(robot, path, RunSpec("msmc", "dis0", 0, duration=DURATION))
    paper = run_closed_loop(robot, path, RunSpec("msmc", "dis0", 0, "paper", DURATION))
    gap = np.max(np.abs(exact.traces["tau"][:, :3] - paper.traces["tau"][:, :3]))
    assert 0.0 < gap < 1e-2 * np.max(np.abs(exact.traces["tau"][:, :3]))
