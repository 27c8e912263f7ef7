"""What a closed-loop run is: its spec (:class:`RunSpec`), its result (:class:`RunResult`),
and the arrays of a run ready to step (:class:`PreparedRun`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from trimule_mj.argtypes import check_duration
from trimule_mj.control.gains import GainSet, bundled_gains, gain_set_of
from trimule_mj.errors import InputError
from trimule_mj.names import check_plant, check_variant
from trimule_mj.path.program import Reference
from trimule_mj.plant.disturbance import check_disturbance
from trimule_mj.sim.metrics import CONTROL_DT

if TYPE_CHECKING:
    from trimule_mj.parameters import TriMuleParameters
    from trimule_mj.plant.drive import ServoDrive

WRIST_GAINS_OF = "msmc"
"""Whose bundled [wrist] table a law object without a gain file gets (every file's is equal)."""


@dataclass(frozen=True)
class RunSpec:
    """What to run.

    Attributes:
        controller: a built-in law's name (:data:`trimule_mj.names.LAWS`), or a user law's.
        disturbance: "dis0", "dis1", "dis2" or "cut".
        seed: seed of every random draw of the run.
        variant: analytic model variant for the controller, "exact" or "paper".
        duration: simulated time (s); None runs the whole trajectory.
        gains: validated gains; None takes the bundled file of the controller. With ``law``
            given, only its [wrist] table is used.
        name: a label for messages and outputs.
        law: a law object (built-in with other gains, or a user's); None builds the
            controller's from ``gains``.
        plant: the simulated plant's kind, :data:`trimule_mj.names.PLANTS`: "nominal" (the
            axisymmetric plant the analytic model describes) or "cad" (motors beside the
            screws, off-axis centres of mass: :mod:`trimule_mj.plant.cad`). The law's model
            is the nominal analytic one either way.
        settle: a settled start (s, a whole number of ticks): the run first holds the path's
            first pose this long, the law running (so an integrator takes up gravity), the
            disturbance's noise acting; the motion starts after it. The traces hold the hold
            at negative times (``settling`` marks its rows); the metrics leave it out.
        drive: the drives between the law and the plant: None, the ideal drive (rigid
            screws, exact encoders, no delay), or a servo drive
            (:class:`~trimule_mj.plant.drive.ServoDrive`, read by
            :func:`~trimule_mj.plant.drive.load_drive`).
        model: the parameters of the law's analytic model (M_J, C_J, G_J, the held start's
            G_J); None: the robot's own (nominal). An identified model's
            (:func:`~trimule_mj.model.identified.load_identified`).
        friction_ff: per screw motor (FC N m, FV N m s/rad): friction feedforward
            FC sign(theta_r_dot) + FV theta_r_dot from the reference rate, added to the law's
            torque at every tick; None: none.
    """

    controller: str = "msmc"
    disturbance: str = "dis1"
    seed: int = 0
    variant: str = "exact"
    duration: float | None = None
    gains: GainSet | None = None
    name: str = ""
    law: Any = None
    plant: str = "nominal"
    settle: float = 0.0
    drive: ServoDrive | None = None
    model: TriMuleParameters | None = None
    friction_ff: tuple[tuple[float, float], ...] | None = None

    def friction_feedforward(self, ref_dot: np.ndarray) -> np.ndarray | None:
        """The screw motors' friction feedforward per tick (n, 3; N m): FC_i
        sign(theta_r_dot_i) + FV_i theta_r_dot_i from the reference rates ``ref_dot`` (n, 5;
        rad/s), as a CNC drive computes it from the commanded velocity (encoder noise cannot
        chatter its sign); None without ``friction_ff``."""
        if self.friction_ff is None:
            return None
        f = np.asarray(self.friction_ff, dtype=float)
        rate = ref_dot[:, :3]
        return f[:, 0] * np.sign(rate) + f[:, 1] * rate

    def label(self) -> str:
        """The run's name, or
        controller-disturbance[-plant][-drive][-settled][-identified][-ff]-seed."""
        if self.name:
            return self.name
        parts = [self.controller, self.disturbance]
        parts += [self.plant] if self.plant != "nominal" else []
        parts += [self.drive.name] if self.drive is not None else []
        parts += [f"settle{self.settle:g}s"] if self.settle else []
        parts += ["identified"] if self.model is not None else []
        parts += ["ff"] if self.friction_ff is not None else []
        return "-".join(parts) + f"-seed{self.seed}"


@dataclass
class RunResult:
    """Traces (one row per control tick) and metrics of a finished run."""

    spec: RunSpec
    traces: dict[str, np.ndarray]
    metrics: dict[str, Any] = field(default_factory=dict)
    recording: Path | None = None
    """The run's Rerun recording, if one was written (:func:`trimule_mj.api.simulate`)."""
    model: mujoco.MjModel | None = None
    """The plant model the run stepped (its plant and drive, the disturbance's damping in it):
    what its recording draws and its qpos columns index; None once dropped (a study's runs
    past seed 0 keep neither traces nor model)."""


def resolve_gains(spec: RunSpec) -> GainSet:
    """The spec's gains, or the bundled ones of its controller in the gain set of its drive
    (:func:`~trimule_mj.control.gains.gain_set_of`), checked against the controller."""
    if spec.gains is None:
        which = WRIST_GAINS_OF if spec.law is not None else spec.controller
        return bundled_gains(which, gain_set_of(spec.drive))
    if spec.law is None and spec.gains.controller != spec.controller:
        raise InputError(
            f"gains from {spec.gains.source} are for {spec.gains.controller!r}, "
            f"not {spec.controller!r}"
        )
    return spec.gains


def validate_spec(spec: RunSpec, trajectory: Reference) -> tuple[GainSet, float]:
    """Check a spec before any work: returns (gains, duration). Raises InputError."""
    check_variant(spec.variant)
    if spec.law is not None:
        from trimule_mj.control.user import check_law

        check_law(spec.law, f"law {spec.controller!r}")
    gains = resolve_gains(spec)
    check_disturbance(spec.disturbance)
    check_plant(spec.plant)
    duration = trajectory.duration if spec.duration is None else spec.duration
    duration = check_duration(duration, "duration", CONTROL_DT)
    if isinstance(spec.seed, bool) or not isinstance(spec.seed, int) or spec.seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {spec.seed!r}")
    check_settle(spec.settle)
    if spec.drive is not None:
        from trimule_mj.plant.drive import ServoDrive

        if not isinstance(spec.drive, ServoDrive):
            raise InputError(
                f"drive = {spec.drive!r}: expected None (ideal) or a ServoDrive "
                "(trimule_mj.plant.drive.load_drive)"
            )
    return gains, duration


SETTLE_MAX = 10.0
"""Longest settled start (s): long past any law's transient, short of a wasted run."""


def check_settle(settle: object, label: str = "settle") -> float:
    """A settled start's length (s): 0, or a whole number of control ticks up to SETTLE_MAX.

    Raises:
        InputError: naming ``label`` and the value.
    """
    ok = isinstance(settle, int | float) and not isinstance(settle, bool)
    if not ok or not (0.0 <= float(settle) <= SETTLE_MAX):  # type: ignore[arg-type]
        raise InputError(f"{label} = {settle!r}: expected seconds in [0, {SETTLE_MAX:g}]")
    ticks = float(settle) / CONTROL_DT  # type: ignore[arg-type]
    if abs(ticks - round(ticks)) > 1e-9:
        raise InputError(
            f"{label} = {settle!r}: expected a whole number of control ticks ({CONTROL_DT} s)"
        )
    return float(settle)  # type: ignore[arg-type]


@dataclass
class PreparedRun:
    """A run ready to step: its plant, MjData at the trajectory's first state, and arrays.

    ``icfg``, ``consts``, ``schedule``, ``rows`` and ``work`` are the run's own arrays
    (:mod:`trimule_mj.sim.plant_side`), ``arrays`` every tick array with MjData's
    (:class:`~trimule_mj.sim.tick_arrays.TickArrays`); ``tick`` the law's compiled tick (None
    for a Python law, whose tick is ``python_tick``).
    """

    spec: RunSpec
    law: Any
    model: mujoco.MjModel
    data: mujoco.MjData
    tick: Any
    python_tick: Any
    icfg: np.ndarray
    consts: np.ndarray
    schedule: np.ndarray
    rows: np.ndarray
    work: np.ndarray
    n_ticks: int
    hold_ticks: int
    n_steps: int
    t: np.ndarray
    reference: tuple[np.ndarray, np.ndarray, np.ndarray]
    disturbance: Any
    reference_tip: np.ndarray
    arrays: tuple[np.ndarray, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from trimule_mj.sim.tick_arrays import tick_arrays

        self.arrays = tick_arrays(
            self.data, self.icfg, self.consts, self.schedule, self.rows, self.work
        )

    def session(self, tick: Any, through_python: bool = False) -> Any:
        """A :class:`~trimule_mj.sim.native.NativeRun` of this run's arrays with ``tick``
        (entered, it registers the run with the one native callback)."""
        from trimule_mj.sim.metrics import CONTROL_DT
        from trimule_mj.sim.native import NativeRun

        return NativeRun(tick, self.data, self.arrays, CONTROL_DT, through_python=through_python)
