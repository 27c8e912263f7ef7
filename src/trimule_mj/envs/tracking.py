"""The closed-loop plant as a Gymnasium environment: one control tick per ``step``, or k.

The environment is :func:`trimule_mj.simulate`'s run with the law taken out: the same plant,
path (or part program), disturbance, drive, encoder-only observation, wrist PID, torque
saturation and failure checks, stepped one 1 kHz tick at a time by the caller, or
``ticks_per_step=k`` ticks at a time with the action held. Each tick runs as a
:func:`simulate` tick does, in MuJoCo's control callback: the encoders are read (``sense``)
at the end of the previous ``step`` (or in ``reset``) and handed out as the observation;
``step(action)`` writes the motor torques and applies them with the wrist's PID, the
saturation and the disturbance (``actuate``), then steps the physics over the tick. The k - 1
ticks after the first of a step sense in the callback, as :func:`simulate`'s do, and apply
the same action (the same residual on the law's fresh torque).

Spaces (SI units):

* observation: ``Box`` of the :class:`~trimule_mj.control.Observation` vector in its layout
  order (``trimule_mj.control.observation.OBS``): t, dt, theta, theta_dot, theta_r,
  theta_r_dot, theta_r_ddot, e, e_dot (23 floats: s, rad, rad/s, rad/s^2), and with
  ``model_terms=True`` M_J, C_J (row-major) and G_J of the analytic model at the encoder state
  (44 floats). :func:`observation` turns a vector back into an ``Observation``.
* action: the three motor torques (N m), a ``Box`` within the motor torque limit; with
  ``residual_to="msmc"`` (any built-in law) a torque added to that law's own before the
  package saturates the sum.

Reward: by default -sum(e_i^2) over the three motors at the new observation (rad^2), the
negative squared tracking error; ``reward=f(obs: Observation, action: ndarray) -> float``
replaces it. With k ticks a step it is the sum of the k ticks' rewards, each at the
observation after its tick (the last one's is the step's observation). ``terminated`` is True
when the run fails (divergence, the law's torques, the plant's own checks), with the reason in
``info["failure"]``, the step stopping at the failed tick; ``truncated`` at the end of the
path (or ``duration``), whose last step may run fewer than k ticks: ``info["ticks"]`` is the
number of ticks a step ran (its rewards' count). The last step's ``info["metrics"]`` holds
the episode's metrics as metrics.json does, and ``env.unwrapped.result`` its
:class:`~trimule_mj.sim.spec.RunResult`.
``record=PATH`` writes the episode's Rerun recording on ``close()``; ``render_mode="rgb_array"``
renders the plant with MuJoCo's renderer (it needs an OpenGL context: ``MUJOCO_GL=egl`` or
``osmesa`` on a machine without a display).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from trimule_mj.control.observation import N_OBS, OBS, OUTPUT, Observation
from trimule_mj.errors import InputError, SimulationError, TriMuleError
from trimule_mj.names import LAWS
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.metrics import CONTROL_DT

N_PLAIN = OBS.at.M_J
"""Entries of the observation without the model terms (they come last in its layout)."""

Reward = Callable[[Observation, np.ndarray], float]


def tracking_reward(obs: Observation, action: np.ndarray) -> float:
    """The default reward: -sum(e_i^2) over the three motors (rad^2)."""
    e = np.asarray(obs.e, dtype=float)
    return -float(e @ e)


def observation(vector: np.ndarray) -> Observation:
    """The :class:`Observation` of an environment's observation vector (23 or 44 floats)."""
    v = np.full(N_OBS, np.nan)
    v[: len(vector)] = vector
    return Observation.from_vector(v, len(vector) == N_OBS)


def _uses_model(law: str) -> bool:
    from trimule_mj.control.registry import law_class

    return bool(getattr(law_class(law), "uses_model", False))


class _ActionLaw:
    """The environment's stand-in law: the caller's action is the law (never called itself)."""

    name = "env"

    def __init__(self, uses_model: bool) -> None:
        self.uses_model = uses_model

    def reset(self) -> None:
        """Nothing to forget."""

    def __call__(self, obs: Observation) -> np.ndarray:  # pragma: no cover - never called
        raise RuntimeError("the environment's law is the action given to step()")


class _EnvTick:
    """One tick of the environment inside MuJoCo's control callback: the action (plus the
    residual law's torque) -> the package's actuation (wrist PID, saturation, disturbance).

    A step's first tick uses the observation sensed before it (by ``reset`` or the previous
    step); each later tick of the step senses first, as :func:`simulate`'s tick does, and
    keeps its observation in :attr:`seen` for the previous tick's reward.

    Args:
        kernel: the residual law's kernel, or None.
        law_io: the run's (obs, gains, state, out) views (:func:`plant_side.law_io`).
        n_obs: the observation's length (23 or 44).
        ticks_per_step: the ticks of one step (:attr:`seen` has a row for each but the last).
    """

    def __init__(
        self, kernel: Any, law_io: tuple[np.ndarray, ...], n_obs: int, ticks_per_step: int
    ) -> None:
        self.kernel = kernel
        self.law_io = law_io
        self.obs = law_io[0][:n_obs]
        self.tau = OUTPUT.view(law_io[3], "tau")
        self.tau_ff = OUTPUT.view(law_io[3], "tau_ff")
        self.action = np.zeros(3)
        self.seen = np.empty((max(ticks_per_step - 1, 1), n_obs))
        self.first = 0
        self.filled = 0

    def start(self, action: np.ndarray, first: int) -> None:
        """Hold ``action`` from tick ``first`` on, with no observation seen yet."""
        self.action, self.first, self.filled = action, first, 0

    def __call__(self, k: int, arrays: io.Arrays) -> int:
        if k != self.first:  # a later tick of the step senses itself, as simulate's does
            status = int(io.sense(k, arrays))
            if status != io.OK:
                return status
            self.seen[self.filled] = self.obs
            self.filled += 1
        if self.kernel is not None:
            self.kernel(*self.law_io)
            self.tau += self.action
            # a velocity law's torque feedforward too: a drive with its velocity loop adds
            # that after the loop and leaves tau aside (NaN, unused, for a torque law)
            self.tau_ff += self.action
        else:
            self.tau[:] = self.action
        return int(io.actuate(k, arrays))


class TrackingEnv(gym.Env[np.ndarray, np.ndarray]):
    """Track a path (the S path by default) with the three motor torques, one tick a step
    (or ``ticks_per_step``, the action held).

    Args:
        disturbance: dis0, dis1, dis2 or cut (:data:`trimule_mj.names.DISTURBANCES`).
        path: the reference: None (the S path), a Trajectory or ProgramTrajectory, or a file
            (``.toml`` path file or G-code program).
        plant: "nominal" or "cad".
        drive: None / "ideal", "servo" or a drive file.
        variant: the analytic model's variant ("exact" or "paper").
        residual_to: a built-in law whose torque the action is added to; None: the action is
            the torque.
        model_terms: include M_J, C_J, G_J in the observation.
        duration: simulated time of an episode (s; None: the whole path).
        settle: hold the path's first pose this long first (s), the action acting.
        reward: ``f(obs, action) -> float`` (default :func:`tracking_reward`).
        render_mode: None or "rgb_array".
        record: write the episode's Rerun recording here on ``close()`` (None: none).
        width, height: rgb_array frame size (pixels).
        action_limit: the action Box's bound (N m; default the motor torque limit): a
            residual learner's range. The package saturates the torque it applies either way.
        ticks_per_step: control ticks one ``step`` runs with its action held (an int >= 1;
            1: one tick a step). The reward is the sum of the ticks' rewards.

    Raises:
        InputError: a bad argument, before anything is built.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        disturbance: str = "dis1",
        path: Any = None,
        plant: str = "nominal",
        drive: Any = None,
        variant: str = "exact",
        residual_to: str | None = None,
        model_terms: bool = False,
        duration: float | None = None,
        settle: float = 0.0,
        reward: Reward | None = None,
        render_mode: str | None = None,
        record: str | os.PathLike[str] | None = None,
        width: int = 480,
        height: int = 360,
        action_limit: float | None = None,
        ticks_per_step: int = 1,
    ) -> None:
        from trimule_mj.path.excitation import ExcitationTrajectory
        from trimule_mj.path.motion import Trajectory
        from trimule_mj.path.program import ProgramTrajectory, Reference
        from trimule_mj.path.programs import load_reference
        from trimule_mj.plant.robot import load_robot
        from trimule_mj.sim.api import law_spec

        self.ticks_per_step = _checked_arguments(residual_to, render_mode, reward, ticks_per_step)
        self.robot = load_robot()
        self.trajectory: Reference
        if isinstance(path, Trajectory | ProgramTrajectory | ExcitationTrajectory):
            self.trajectory = path
        else:
            self.trajectory = load_reference(None if path is None else str(path))
        law: Any = residual_to if residual_to is not None else _ActionLaw(model_terms)
        self.residual_to = residual_to
        self.run_spec = law_spec(law, disturbance, 0, duration, variant, plant, settle, drive)
        from trimule_mj.sim.spec import validate_spec

        validate_spec(self.run_spec, self.trajectory)  # a bad spec fails here, not at reset
        if model_terms and residual_to is not None and not _uses_model(residual_to):
            raise InputError(
                f"model_terms with residual_to = {residual_to!r}: that law does not evaluate "
                "the analytic model; use a model-based law or no residual"
            )
        self.model_terms = model_terms
        self.n_obs = N_OBS if model_terms else N_PLAIN
        limit = _action_limit(self.run_spec.drive, self.robot.params, action_limit)
        self.action_space = gym.spaces.Box(-limit, limit, shape=(3,), dtype=np.float64)
        self.observation_space = gym.spaces.Box(
            -np.inf, np.inf, shape=(self.n_obs,), dtype=np.float64
        )
        self.reward_fn: Reward = tracking_reward if reward is None else reward
        self.render_mode = render_mode
        self.record = None if record is None else Path(record)
        self._size = (int(width), int(height))
        self._renderer: Any = None
        self._prepared: Any = None
        self._session: Any = None
        self._tick: _EnvTick | None = None
        self._k = 0
        self._done = True
        self.result: Any = None

    # -- the episode -------------------------------------------------------------------------

    def _spec_for(self, seed: int) -> Any:
        from dataclasses import replace

        spec = replace(self.run_spec, seed=seed)
        if self.residual_to is None:  # a fresh stand-in law per episode
            spec = replace(spec, law=_ActionLaw(self.model_terms))
        return spec

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the path's first pose, at rest; ``seed`` (>= 0) seeds the
        disturbance as :func:`trimule_mj.simulate`'s ``seed`` does (None: drawn from the
        environment's generator). Returns the first observation and ``info``."""
        from trimule_mj.sim.closed_loop import load_kernels, prepare_run

        if seed is not None and (not isinstance(seed, int | np.integer) or seed < 0):
            raise InputError(f"seed = {seed!r}: expected a non-negative integer")
        super().reset(seed=None if seed is None else int(seed))
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        spec = self._spec_for(run_seed)
        self._startup = load_kernels(self.robot, self.trajectory, spec)
        self._wall0 = time.perf_counter()
        prepared = prepare_run(self.robot, self.trajectory, spec)
        kernel = prepared.law.kernel if self.residual_to is not None else None
        views = io.law_io(prepared.arrays)
        self._obs = views[0]
        self._tick = _EnvTick(kernel, views, self.n_obs, self.ticks_per_step)
        self._session = prepared.session(self._tick, through_python=True)
        self._prepared = prepared
        self._steps_per_tick = prepared.n_steps // prepared.n_ticks
        self._k = 0
        self._done = False
        self.result = None
        self._step0 = time.perf_counter()
        self._stepping = 0.0
        status = self._sense()
        if status != io.OK:  # pragma: no cover - the first pose is checked by prepare_run
            raise SimulationError(f"the first observation failed with status {status}")
        return self._observation(), {"t": float(prepared.t[0]), "tick": 0}

    def _sense(self) -> int:
        return int(io.sense(self._k, self._prepared.arrays))

    def _observation(self) -> np.ndarray:
        return self._obs[: self.n_obs].copy()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` (N m) over ``ticks_per_step`` control ticks (fewer at the path's
        end or at a failure); see the module docstring."""
        from trimule_mj.sim.stepping import _failure, _plant_failure

        if self._done or self._tick is None:
            raise InputError("step() after the episode ended (or before reset()): call reset()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise InputError(f"action = {action!r}: expected 3 finite motor torques (N m)")
        tick, p = self._tick, self._prepared
        tick.start(a, self._k)
        info: dict[str, Any] = {"tick": self._k}
        ticks = min(self.ticks_per_step, p.n_ticks - self._k)
        t0 = time.perf_counter()
        with self._session as run:
            for _ in range(ticks):  # tick by tick, to stop at a failed one
                mujoco.mj_step(p.model, p.data, self._steps_per_tick)
                if run.status != io.OK:
                    break
            status, fail_time = run.status, run.fail_time
        self._stepping += time.perf_counter() - t0
        failure = ""
        if status != io.OK:
            failure = str(_failure(p, self._session, status, fail_time))
        else:
            failure = _plant_failure(p.data)
        self._k += ticks
        terminated = truncated = False
        if not failure and self._k < p.n_ticks:
            status = self._sense()
            if status != io.OK:
                failure = str(_failure(p, self._session, status, self._k * CONTROL_DT))
        obs = self._observation()
        if failure:
            terminated, self._done = True, True
            info["failure"] = failure
        elif self._k >= p.n_ticks:
            truncated, self._done = True, True
            try:
                self.result = self._collect()
                info["metrics"] = self.result.metrics
            except TriMuleError as exc:  # the loops opened: the package's own check
                terminated, info["failure"] = True, str(exc)
        rewards = [self._reward(row, a) for row in tick.seen[: tick.filled]]
        reward = sum(rewards, 0.0) + self._reward(obs, a)  # the ticks' rewards, in their order
        info["t"] = float(obs[OBS.at.t])
        info["ticks"] = tick.filled + 1
        return obs, reward, terminated, truncated, info

    def _reward(self, obs: np.ndarray, action: np.ndarray) -> float:
        if self.reward_fn is tracking_reward:  # without building an Observation
            e = obs[OBS.at.e : OBS.at.e + 3]
            return -float(e @ e)
        return float(self.reward_fn(observation(obs), action))

    def _collect(self) -> Any:
        from trimule_mj.sim.closed_loop import collect_run

        return collect_run(
            self._prepared,
            self.robot,
            self.trajectory,
            wall0=self._wall0,
            step0=self._step0,
            stepping_wall=self._stepping,
            startup=self._startup,
        )

    # -- outputs -----------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The plant as an RGB frame (height, width, 3) uint8 with ``render_mode="rgb_array"``
        (None otherwise).

        Raises:
            SimulationError: this machine has no OpenGL context for MuJoCo's renderer.
        """
        if self.render_mode != "rgb_array" or self._prepared is None:
            return None
        if self._renderer is None:
            width, height = self._size
            try:
                self._renderer = mujoco.Renderer(self._prepared.model, height, width)
            except Exception as exc:  # noqa: BLE001 - no GL context: say so, once
                raise SimulationError(
                    f"cannot render: MuJoCo's renderer has no OpenGL context here ({exc}); "
                    "set MUJOCO_GL=egl or MUJOCO_GL=osmesa"
                ) from None
        self._renderer.update_scene(self._prepared.data)
        return np.asarray(self._renderer.render())

    def close(self) -> None:
        """Write the episode's recording if asked (and the episode finished), free the
        renderer."""
        if self.record is not None and self.result is not None:
            from trimule_mj.record import write_run_recording

            result = self.result
            tips = self.trajectory.tool_tip(result.traces["t"][::40])
            write_run_recording(
                self.record,
                result.traces,
                result.metrics,
                result.model,
                f"env-{self.run_spec.label()}",
                reference_tip=tips,
            )
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()


def _checked_arguments(
    residual_to: str | None, render_mode: str | None, reward: Any, ticks_per_step: Any
) -> int:
    """The environment's arguments that need nothing built to check; returns
    ``ticks_per_step`` as an int.

    Raises:
        InputError: an unknown ``residual_to`` law or render mode, a reward that is not a
            function, or ``ticks_per_step`` not a whole number >= 1.
    """
    if residual_to is not None and residual_to not in LAWS:
        raise InputError(f"residual_to = {residual_to!r}: expected one of {list(LAWS)}")
    if render_mode not in (None, "rgb_array"):
        raise InputError(f"render_mode = {render_mode!r}: expected None or 'rgb_array'")
    if reward is not None and not callable(reward):
        raise InputError(f"reward = {reward!r}: expected a function (obs, action) -> float")
    whole = isinstance(ticks_per_step, int | np.integer) and not isinstance(ticks_per_step, bool)
    if not (whole and ticks_per_step >= 1):
        raise InputError(
            f"ticks_per_step = {ticks_per_step!r}: expected a whole number of control ticks >= 1"
        )
    return int(ticks_per_step)


def _action_limit(drive: Any, params: Any, action_limit: float | None) -> float:
    """The action's bound (N m): the drives' limit (a servo drive's screw motors' peak, the
    ideal drive's own), or ``action_limit`` within it.

    Raises:
        InputError: ``action_limit`` not a torque in (0, the drives' limit].
    """
    from trimule_mj.plant.drive import torque_limits

    limit = float(torque_limits(drive, params)[0])
    if action_limit is None:
        return limit
    if not (isinstance(action_limit, int | float) and 0 < action_limit <= limit):
        raise InputError(f"action_limit = {action_limit!r}: expected a torque in (0, {limit}] N m")
    return float(action_limit)
