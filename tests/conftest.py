"""Shared fixtures: the bundled robot and seeded random poses inside the workspace."""

from __future__ import annotations

import numpy as np
import pytest

import trimule_mj as tm
from trimule_mj.errors import TriMuleError
from trimule_mj.model import kinematics as kin
from trimule_mj.model import limits
from trimule_mj.model.wrist import wrist_frames


@pytest.fixture(scope="session")
def robot() -> tm.Robot:
    return tm.load_robot()


def random_tool_poses(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """n seeded (tool_tip, tool_axis) pairs that the IK accepts (m, unit vector).

    Platform positions are drawn in a box around the workspace centre and wrist angles in
    their range; poses that violate a limit are redrawn.
    """
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < n:
        r_A = np.array([0.0, 0.0, 0.6]) + rng.uniform([-0.12, -0.12, -0.09], [0.12, 0.12, 0.09])
        theta_c = rng.uniform(-np.pi, np.pi)
        theta_a = rng.uniform(0.2, 2.3)
        try:
            limits.check_module_pose(r_A)
            limits.check_wrist(theta_c, theta_a, tm.TRIMULE)
        except TriMuleError:
            continue
        frames = wrist_frames(kin.platform_pose(r_A), theta_c, theta_a)
        out.append((frames.tool_tip, frames.tool_axis))
    return out


def random_platform_states(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """n seeded (r_A, v_A) pairs inside the workspace (m, m/s)."""
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < n:
        r_A = np.array([0.0, 0.0, 0.6]) + rng.uniform([-0.12, -0.12, -0.09], [0.12, 0.12, 0.09])
        try:
            limits.check_module_pose(r_A)
        except TriMuleError:
            continue
        out.append((r_A, rng.normal(scale=0.1, size=3)))
    return out
