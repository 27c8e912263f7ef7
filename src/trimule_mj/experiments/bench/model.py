"""(d)-(e) The analytic model: FK + (M_J, C_J, G_J) in compiled code, from Python and in the
numpy reference, and the batched analytic torque."""

from __future__ import annotations

import numpy as np
from numba import njit

import trimule_mj
from trimule_mj.experiments.bench.common import best_of
from trimule_mj.jit import JIT
from trimule_mj.model import dynamics as dyn
from trimule_mj.model import kinematics as kin
from trimule_mj.model.compiled import FastModel, model_terms_from_encoders
from trimule_mj.sim.torque_check import analytic_torques


@njit(**JIT)
def _model_loop(
    theta: np.ndarray,
    theta_dot: np.ndarray,
    exact: bool,
    pvec: np.ndarray,
    r_state: np.ndarray,
    M: np.ndarray,
    C: np.ndarray,
    G: np.ndarray,
) -> int:
    """model_terms_from_encoders along the samples (warm-started as in the loop)."""
    total = 0
    for k in range(theta.shape[0]):
        total += model_terms_from_encoders(
            theta[k, :3], theta_dot[k, :3], theta[k, 3], theta[k, 4], exact, pvec, r_state, M, C, G
        )
    return total


def model_eval_native_us(
    fast: FastModel, theta: np.ndarray, theta_dot: np.ndarray, repeats: int
) -> float:
    """(d) us per FK + (M_J, C_J, G_J) call from compiled code, along encoder samples."""
    M, C, G = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    pvec, exact = fast.parameter_vector, fast.variant == "exact"
    r0 = np.array(fast.r_A, dtype=float)

    def loop() -> None:
        _model_loop(theta, theta_dot, exact, pvec, r0.copy(), M, C, G)

    loop()
    return 1e6 * best_of(loop, repeats) / len(theta)


def model_costs(
    robot: trimule_mj.Robot, path: trimule_mj.Trajectory, quick: bool, repeats: int
) -> dict[str, float]:
    """(d) one FK + (M_J, C_J, G_J) evaluation along the path's reference (every 10th 1 ms
    sample in quick mode) in compiled code, from Python and in the numpy reference (its first
    30 samples in quick mode, else 200), us per call, and (e) the batched analytic torque,
    samples per second."""
    ref, ref_dot, ref_ddot = path.sample(np.arange(0.0, path.duration, 0.001))
    fast = FastModel(robot.params, "exact")
    every = 10 if quick else 1
    samples, rates = ref[::every], ref_dot[::every]
    s = robot.params.screw_ratio
    t_native = model_eval_native_us(fast, samples, rates, repeats)
    fast.terms(samples[0], rates[0])
    t_fast = best_of(
        lambda: [fast.terms(samples[k], rates[k]) for k in range(len(samples))], repeats
    ) / len(samples)
    n_ref = 30 if quick else 200

    def reference() -> None:
        r_A = None
        for k in range(n_ref):
            r_A = kin.forward_module(samples[k, :3] / s, r_A)
            dyn.joint_space_terms_at(r_A, rates[k, :3], samples[k, 3], samples[k, 4])

    t_ref = best_of(reference, repeats) / n_ref
    batch = slice(None, None, every)
    t_batch = best_of(
        lambda: analytic_torques(robot, ref[batch], ref_dot[batch], ref_ddot[batch]), repeats
    )
    return {
        "model_eval_native_us": t_native,
        "model_eval_us": 1e6 * t_fast,
        "model_eval_reference_us": 1e6 * t_ref,
        "model_eval_speedup": t_ref / t_fast,
        "batched_samples_per_s": len(ref[batch]) / t_batch,
    }
