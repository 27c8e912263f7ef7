"""The bounds of ``trimule torques --dt``: the torque check's sampling and its memory layout.

The check (:func:`trimule_mj.sim.torque_check.torque_check`) samples the whole path every
``dt`` seconds and holds every sample's arrays at once; this module says what that costs, so
that a step is refused before the check starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from trimule_mj.argtypes import FLOAT_BYTES, check_memory
from trimule_mj.errors import InputError
from trimule_mj.names import TORQUE_PLANTS

if TYPE_CHECKING:
    from trimule_mj.path.program import Reference

MIN_STEPS_PER_SEGMENT = 2
"""Torque-check steps in the shortest path segment: its start, middle and end are sampled."""
JOINTS = 5
"""Joints of theta: three active limbs and the two wrist hinges."""
MOTORS = 3
"""Active-limb motors, whose driving torques the check compares."""


def floats_per_sample(n_variants: int, n_plants: int = len(TORQUE_PLANTS)) -> int:
    """float64 values the torque check holds per path sample, for ``n_variants`` analytic
    model variants compared on ``n_plants`` plants (counts; the result is a count too).

    Per sample: t (1); theta and its two rates, 5 joints each, and their per-plant copies
    (2 x 3 x 5); the plant torques and each variant's analytic torques, 3 motors, per plant;
    FK's platform position (3) and the compiled call's contiguous inputs (3 + 3 + 1 + 1).
    """
    return 1 + 2 * 3 * JOINTS + n_plants * MOTORS * (1 + n_variants) + 3 + (3 + 3 + 1 + 1)


def default_torque_dt(trajectory: Reference) -> float:
    """The torque check's default step (s): TORQUE_DT, or less where the shortest segment
    (a program's block) would hold fewer than :data:`MIN_STEPS_PER_SEGMENT` steps."""
    from trimule_mj.sim.torque_check import TORQUE_DT

    return min(TORQUE_DT, _shortest_segment(trajectory) / MIN_STEPS_PER_SEGMENT)


def _shortest_segment(trajectory: Reference) -> float:
    """The duration (s) of the reference's shortest segment (a program's block)."""
    return float(np.min(np.diff(trajectory.key_times)))


def torque_step_bounds(dt: float, trajectory: Reference, variants: Sequence[str]) -> None:
    """Refuse a torque-check step ``dt`` (s) that samples the shortest segment of
    ``trajectory`` fewer than :data:`MIN_STEPS_PER_SEGMENT` times, or whose samples of the
    ``variants`` need more memory than is available.

    Raises:
        InputError: naming ``--dt``, the value and the bound.
    """
    shortest = _shortest_segment(trajectory)
    largest = shortest / MIN_STEPS_PER_SEGMENT
    if dt > largest:
        raise InputError(
            f"--dt {dt!r}: expected at most {largest:.4g} s, so that the shortest segment of "
            f"the path ({shortest:.4g} s) holds {MIN_STEPS_PER_SEGMENT} steps"
        )
    n = trajectory.duration / dt + 1
    nbytes = n * floats_per_sample(len(variants)) * FLOAT_BYTES
    check_memory(nbytes, f"the torque check's {n:.3g} samples", f"--dt {dt!r}")
