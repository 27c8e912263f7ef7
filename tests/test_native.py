"""The native control callback: the Python callback's traces bit for bit, failures, isolation."""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import pytest
from numba import njit

import trimule_mj as tm
from trimule_mj.control import bundled_gains_path, load_gains
from trimule_mj.control.observation import OUT
from trimule_mj.names import DISTURBANCES, LAWS
from trimule_mj.sim import native
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.closed_loop import (
    CONTROL_DT,
    RunSpec,
    prepare_run,
    run_closed_loop,
    step,
)


@pytest.fixture(scope="module")
def s_path() -> tm.Trajectory:
    return tm.s_path()


def _same_bits(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        x, y = np.ascontiguousarray(a[key]), np.ascontiguousarray(b[key])
        assert x.shape == y.shape and x.dtype == y.dtype, key
        assert np.array_equal(x.view(np.uint8), y.view(np.uint8)), key


@pytest.mark.parametrize("disturbance", DISTURBANCES)
@pytest.mark.parametrize("controller", LAWS)
def test_native_traces_equal_the_python_callbacks_bit_for_bit(
    robot, s_path, controller: str, disturbance: str
) -> None:
    spec = RunSpec(controller, disturbance, 7, duration=0.25)
    before, python = native.registrations(), native.python_registrations()
    fast = run_closed_loop(robot, s_path, spec)
    assert native.python_registrations() == python  # the built-in law ran natively
    slow = run_closed_loop(robot, s_path, spec, native=False)
    assert native.python_registrations() == python + 1  # its tick called from Python
    assert native.registrations() == before + 2  # both through the one callback
    _same_bits(fast.traces, slow.traces)
    assert mujoco.get_mjcb_control() is None


@njit(cache=True, error_model="numpy")
def _late_nan(obs: np.ndarray, gains: np.ndarray, state: np.ndarray, out: np.ndarray) -> None:
    out[OUT.tau] = 0.0 if obs[0] < gains[0] else np.nan
    out[OUT.tau + 1] = 0.0
    out[OUT.tau + 2] = 0.0


def test_failing_tick_raises_the_same_error_and_unsets_the_callback(robot, s_path) -> None:
    law = tm.NumbaLaw(_late_nan, [0.05], name="late_nan")
    spec = RunSpec(law=law, disturbance="dis0", duration=0.2, name="bad")
    messages = []
    for use_native in (True, False):
        with pytest.raises(tm.SimulationError) as info:
            run_closed_loop(robot, s_path, spec, native=use_native)
        assert mujoco.get_mjcb_control() is None
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert (
        "law 'late_nan' returned non-finite torques [nan, 0.0, 0.0] N m at t = 0.05"
        in (messages[0])
    )


def test_divergence_from_the_native_callback_names_the_tick(robot, s_path) -> None:
    gains = load_gains(bundled_gains_path("pid")).with_active(
        kp=[1e-6] * 3, ki=[0.0] * 3, kd=[1e-6] * 3
    )
    spec = RunSpec("pid", "dis0", 0, duration=1.0, gains=gains, name="limp")
    messages = []
    for use_native in (True, False):
        with pytest.raises(tm.SimulationError, match=r"run limp diverged: \|e\| beyond") as info:
            run_closed_loop(robot, s_path, spec, native=use_native)
        messages.append(str(info.value))
        assert mujoco.get_mjcb_control() is None
    assert messages[0] == messages[1]


def _session(prepared):  # noqa: ANN001, ANN202
    return native.NativeRun(prepared.tick, prepared.data, prepared.arrays, CONTROL_DT)


def test_the_tick_arrays_are_declared_once_and_read_by_name(robot, s_path) -> None:
    prepared = prepare_run(robot, s_path, RunSpec("msmc", "dis1", 0, duration=0.01))
    arrays = prepared.arrays
    assert type(arrays) is tuple and len(arrays) == len(io.TickArrays._fields) == 13
    named = io.TickArrays(*arrays)
    assert named.work is prepared.work and named.icfg is prepared.icfg
    assert np.shares_memory(named.qfrc_applied, prepared.data.qfrc_applied)
    # the native row holds each array's address in the declaration's order
    assert native.array_columns(native.R) == tuple(
        getattr(native.R, name) for name in io.TickArrays._fields
    )

    @njit
    def work_and_icfg(arrays):  # noqa: ANN001, ANN202
        return io.tick_array(arrays, "work"), io.tick_array(arrays, "icfg")

    work, icfg = work_and_icfg(arrays)
    assert np.shares_memory(work, prepared.work) and icfg.dtype == np.int64
    assert io.tick_array(arrays, "schedule") is prepared.schedule
    obs, gains, state, out = io.law_io(arrays)
    assert np.shares_memory(obs, prepared.work) and np.shares_memory(gains, prepared.consts)
    assert len(obs) == io.WORK.slot("obs").size and len(out) == io.WORK.slot("out").size

    @njit
    def misspelt(arrays):  # noqa: ANN001, ANN202
        return io.tick_array(arrays, "wrok")

    with pytest.raises(Exception, match="wrok"):
        misspelt(arrays)


def test_two_runs_stepped_alternately_each_get_their_own_traces(robot, s_path) -> None:
    specs = [RunSpec("msmc", "dis1", 1, duration=0.2), RunSpec("pid", "dis2", 2, duration=0.2)]
    alone = [run_closed_loop(robot, s_path, spec).traces for spec in specs]
    runs = [prepare_run(robot, s_path, spec) for spec in specs]
    stranger = mujoco.MjData(robot.model)
    missed = native.misses()
    with _session(runs[0]) as a, _session(runs[1]) as b:
        assert mujoco.get_mjcb_control() is not None
        for _ in range(runs[0].n_steps // 10):
            for run in runs:
                mujoco.mj_step(run.model, run.data, 10)
        mujoco.mj_step(robot.model, stranger, 3)  # nobody's: left alone, counted
        assert a.status == b.status == 0
    assert mujoco.get_mjcb_control() is None
    assert native.misses() == missed + 3
    assert not np.any(stranger.ctrl) and not np.any(stranger.qfrc_applied)
    for run, traces in zip(runs, alone, strict=True):
        assert np.array_equal(io.TRACE.view(run.rows, "theta"), traces["theta"])
        assert np.array_equal(io.TRACE.view(run.rows, "tau"), traces["tau"])


def test_runs_in_threads_with_separate_mjdata_match_sequential_runs(robot, s_path) -> None:
    specs = [RunSpec(law, "dis1", 3, duration=0.3) for law in ("msmc", "smc", "ctc")]
    alone = [run_closed_loop(robot, s_path, spec).traces for spec in specs]
    got: dict[int, dict[str, np.ndarray]] = {}

    def work(i: int) -> None:
        got[i] = run_closed_loop(robot, s_path, specs[i]).traces

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(specs))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for i, traces in enumerate(alone):
        _same_bits(got[i], traces)
    assert mujoco.get_mjcb_control() is None


def test_step_unsets_the_callback_when_the_run_fails(robot, s_path) -> None:
    law = tm.NumbaLaw(_late_nan, [0.02], name="late_nan")
    prepared = prepare_run(robot, s_path, RunSpec(law=law, disturbance="dis0", duration=0.1))
    with pytest.raises(tm.SimulationError, match="non-finite torques"):
        step(prepared, _session(prepared))
    assert mujoco.get_mjcb_control() is None


def test_the_first_run_of_a_cold_cache_announces_the_compile(tmp_path) -> None:
    # A fresh kernel cache: the first run compiles and says so on stderr, once; the second
    # loads the cache and says nothing.
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    command = [sys.executable, "-m", "trimule_mj.cli", "run", "--duration", "0.01", "--no-rrd"]
    first = subprocess.run(
        [*command, "--out", str(tmp_path / "a")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert first.returncode == 0, first.stderr
    assert first.stderr.count("compiling the controller (first run only, ~") == 1
    second = subprocess.run(
        [*command, "--out", str(tmp_path / "b")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert second.returncode == 0, second.stderr
    assert "compiling" not in second.stderr


@pytest.mark.parametrize("which", ["icfg", "consts", "schedule", "rows", "work"])
@pytest.mark.parametrize("fault", ["dtype", "strided", "read-only"])
def test_a_native_run_refuses_an_array_it_cannot_hand_to_machine_code(
    robot, s_path, which: str, fault: str
) -> None:
    # The native tick reads raw addresses: every array must be its dtype, C-contiguous and
    # writable, or the run is refused before it is registered (found by a mutation run: no
    # test passed a wrong array).
    from trimule_mj.sim.closed_loop import RunSpec, prepare_run
    from trimule_mj.sim.metrics import CONTROL_DT
    from trimule_mj.sim.native import NativeRun

    prepared = prepare_run(robot, s_path, RunSpec("pid", "dis0", 0, "exact", 0.01))
    arrays = {
        "icfg": prepared.icfg,
        "consts": prepared.consts,
        "schedule": prepared.schedule,
        "rows": prepared.rows,
        "work": prepared.work,
    }
    a = arrays[which]
    if fault == "dtype":
        a = a.astype(np.float32 if a.dtype == np.int64 else np.int64)
    elif fault == "strided":
        a = np.repeat(a, 2, axis=-1)[..., ::2]
    else:
        a = a.copy()
        a.flags.writeable = False
    arrays[which] = a
    with pytest.raises(ValueError, match=f"{which} must be a writable C-contiguous"):
        NativeRun(
            prepared.tick,
            prepared.data,
            io.tick_arrays(prepared.data, *arrays.values()),
            CONTROL_DT,
        )
