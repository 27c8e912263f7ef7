"""The control tick as MuJoCo's native control callback: no Python runs between physics steps.

MuJoCo calls one C function, ``mjcb_control(const mjModel*, mjData*)``, for every mjData of
the process. :data:`dispatch` is that function, compiled by numba: it finds the run the
``mjData*`` belongs to in a process-wide int64 table (one row per registered run, columns
of :data:`ROW`: the ``mjData*`` as key, the law, the addresses and sizes of the run's MjData arrays
and of its ``icfg``, ``consts``, ``schedule``, ``rows`` and ``work``, the last tick, the
status), computes the tick index from ``d->time`` exactly as the Python callback does, and
runs the tick: a built-in law's through :func:`~trimule_mj.sim.ticks.builtin_tick` with
the law's number, a user law's through the address of its row tick, a small C function
``int64(row_address, k)`` that rebuilds the run's arrays from the row and calls the law's
compiled tick on them. Either is the same machine code the Python callback calls, so the
traces are the same bit for bit.

MjData's arrays never move, so their addresses are read once per run from ``.ctypes.data``;
only ``d->time`` is read through the struct, at the offset of MuJoCo's own introspection
tables, verified on the live MjData with sentinels. An unregistered mjData (another
simulation of the process) is left untouched and counted. Nothing here may raise inside
MuJoCo: failures are status codes in the run's row, which the Python side turns into
:class:`~trimule_mj.errors.SimulationError` after each chunk of steps.

numba bakes a global's value into cached machine code, so the compiled dispatcher finds the
table through one external symbol (bound to this process's cell before any code loads), and
row ticks get the row address as an argument. The dispatcher, with the built-in tick in it,
is cached on disk; a user kernel's row tick is compiled once per process.
"""

from __future__ import annotations

import ctypes
import math
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.core.ccallback import CFunc
from numba.core.sigutils import normalize_signature
from numba.extending import intrinsic

from trimule_mj.jit import JIT
from trimule_mj.layout import Layout, slot
from trimule_mj.sim import drive_loop, ticks
from trimule_mj.sim import plant_side as io
from trimule_mj.sim.mjdata_access import address, call_row_tick, pointer, verified_time_offset

_SYMBOL = "trimule_mj_native_table_v3"
"""The external symbol holding the table's address (bump the suffix when the layout changes)."""
_CELL = ctypes.c_int64(0)
llvm.add_symbol(_SYMBOL, ctypes.addressof(_CELL))

H_NROWS = 0
"""Header word: rows of the table."""
H_TIME_OFFSET = 1
"""Header word: byte offset of ``time`` in mjData."""
H_MISSES = 2
"""Header word: callback calls from mjData that no run registered."""
H_LAST_MISS = 3
"""Header word: the last such ``mjData*``."""
HEADER = 8
"""Words of the header."""

ROW = Layout(
    "native_row",
    [
        slot("key", (), "", "the run's mjData* (0: a free row); published last, retracted first"),
        slot("tick", (), "", "a user law's row tick (C function address), 0 for a built-in law"),
        *[
            slot(name, (), "", f"address of the tick array {name}")
            for name in io.TickArrays._fields
        ],
        slot("nq", (), "", "nq"),
        slot("nv", (), "", "nv"),
        slot("nu", (), "", "nu"),
        slot("nsite", (), "", "nsite"),
        slot("nbody", (), "", "nbody"),
        slot("nicfg", (), "", "entries of icfg"),
        slot("nconsts", (), "", "entries of consts"),
        slot("nticks", (), "", "ticks of the run (rows)"),
        slot("ncols", (), "", "columns of the trace rows"),
        slot("nschedule", (), "", "columns of the schedule"),
        slot("nwork", (), "", "entries of work"),
        slot("dt", (), "s", "control period (float64 bits)"),
        slot("last_tick", (), "", "the last tick index run (-1 before the first)"),
        slot("status", (), "", "the run's status (plant_side.OK or a failure)"),
        slot("fail_time", (), "s", "d->time of the failed tick (float64 bits)"),
        slot("calls", (), "", "ticks run"),
        slot("law", (), "", "built-in law number, -1 for a user law"),
        slot("loop_dt", (), "s", "the drive velocity loop's period (float64 bits; 0: no loop)"),
        slot("last_loop", (), "", "the last velocity-loop update index run (-1 before)"),
    ],
    dtype=np.int64,
)
"""One registered run in the native table (``dt`` and ``fail_time`` hold float64 bits)."""
R = ROW.at
N_COLUMNS = ROW.size
"""Words per row."""
MAX_RUNS = 64
"""Runs registered at once in one process (threads)."""


TICK_SLACK = 1.0e-3
"""The share of a control period by which MuJoCo's time may fall short of a tick's start and
still count as that tick (its sum of timesteps drifts by ~1e-12 of a period over a run; a
servo plant's substeps lie at least 1 / 1000 of a period inside it)."""


@intrinsic
def _table_address(typingctx: Any) -> Any:
    """The int64 stored at the external symbol: the table's address, or 0."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        gv = builder.module.globals.get(_SYMBOL)
        if gv is None:
            gv = ir.GlobalVariable(builder.module, ir.IntType(64), _SYMBOL)
        return builder.load(gv)

    return types.int64(), codegen


@njit(**JIT)
def _views(row_address: int) -> io.Arrays:
    """The run's tick arrays (:class:`~trimule_mj.sim.tick_arrays.TickArrays`, in its order)
    from the row at ``row_address``: each array's address and shape from the row
    (:func:`self_check` holds the order to the declaration)."""
    row = carray(pointer(row_address), (N_COLUMNS,), np.int64)  # type: ignore[call-arg]
    f64 = np.float64
    return (
        carray(pointer(row[R.qpos]), (row[R.nq],), f64),
        carray(pointer(row[R.qvel]), (row[R.nv],), f64),
        carray(pointer(row[R.site_xpos]), (row[R.nsite], 3), f64),
        carray(pointer(row[R.site_xmat]), (row[R.nsite], 9), f64),
        carray(pointer(row[R.xipos]), (row[R.nbody], 3), f64),
        carray(pointer(row[R.ctrl]), (row[R.nu],), f64),
        carray(pointer(row[R.qfrc_applied]), (row[R.nv],), f64),
        carray(pointer(row[R.xfrc_applied]), (row[R.nbody], 6), f64),
        carray(pointer(row[R.icfg]), (row[R.nicfg],), np.int64),
        carray(pointer(row[R.consts]), (row[R.nconsts],), f64),
        carray(pointer(row[R.schedule]), (row[R.nticks], row[R.nschedule]), f64),
        carray(pointer(row[R.rows]), (row[R.nticks], row[R.ncols]), f64),
        carray(pointer(row[R.work]), (row[R.nwork],), f64),
    )


def _dispatch(m: Any, d: Any) -> None:
    """``mjcb_control``: the registered run's tick at a new tick index, else nothing."""
    base: int = _table_address()  # type: ignore[call-arg]
    if base == 0:
        return
    header = carray(pointer(base), (HEADER,), np.int64)
    n_rows = header[H_NROWS]
    table = carray(pointer(base + 8 * HEADER), (n_rows, N_COLUMNS), np.int64)
    floats = carray(pointer(base + 8 * HEADER), (n_rows, N_COLUMNS), np.float64)
    key = address(d)
    r = -1
    for i in range(n_rows):
        if table[i, R.key] == key:
            r = i
            break
    if r < 0:
        header[H_MISSES] += 1
        header[H_LAST_MISS] = key
        return
    if table[r, R.status] != io.OK:
        return
    offset = header[H_TIME_OFFSET] // 8
    t = carray(d, (offset + 1,), np.float64)[offset]
    # The tick whose period holds t: MuJoCo's summed time falls a little below k dt, and a
    # servo plant steps several times per tick (floor, not round, from the tick's start).
    k = int(math.floor(t / floats[r, R.dt] + TICK_SLACK))
    if k >= table[r, R.nticks]:
        return
    new_tick = k != table[r, R.last_tick]
    if new_tick:
        table[r, R.last_tick] = k
        table[r, R.calls] += 1
        row = base + 8 * (HEADER + N_COLUMNS * r)
        status = _run_tick(table[r, R.law], table[r, R.tick], row, k)
        if status != io.OK:
            table[r, R.status] = status
            floats[r, R.fail_time] = t
            return
    loop_dt = floats[r, R.loop_dt]
    if loop_dt > 0.0:  # the drive's velocity loop, at its own rate between the ticks
        j = int(math.floor(t / loop_dt + TICK_SLACK))
        if j != table[r, R.last_loop]:
            table[r, R.last_loop] = j
            _drive_step(base + 8 * (HEADER + N_COLUMNS * r), k, new_tick)


@njit(**JIT)
def _run_tick(law: int, function: int, row: int, k: int) -> int:
    """Tick k of the run at ``row``: built-in law number ``law`` (>= 0), else the row tick at
    ``function``."""
    if law >= 0:
        return ticks.builtin_tick(law, k, _views(row))
    return call_row_tick(function, row, k)  # type: ignore[call-arg]


@njit(**JIT)
def _drive_step(row: int, k: int, record: bool) -> None:
    """One update of the drive velocity loop of the run at ``row`` (tick k; ``record``: the
    tick's first, :func:`~trimule_mj.sim.drive_loop.drive_step`)."""
    drive_loop.drive_step(k, record, _views(row))


_ROW_SIG = types.int64(types.int64, types.int64)
_DISPATCH_SIG = types.void(types.voidptr, types.voidptr)
_CFUNCS: dict[Any, CFunc] = {}
_COMPILE_LOCK = threading.Lock()
_NOTICE_GIVEN: list[bool] = []
_QUIET: list[bool] = []
"""Set in a worker whose parent has checked the cache (and said so if cold)."""
_CHECKED: dict[Any, CFunc] = {}

COLD_COMPILE_S = 20
"""Wall time (s) of the first run with a cold cache on two shared cores, rounded up (the notice's
estimate: the reference and model kernels, the built-in tick, the plant kernels and the
dispatcher compile; 15-17 s measured on a quiet machine)."""


def _new_cfunc(pyfunc: Callable[..., Any], sig: Any) -> CFunc:
    """``pyfunc`` as a C function of signature ``sig``, not compiled yet."""
    return CFunc(pyfunc, normalize_signature(sig), {}, {"error_model": JIT["error_model"]})


def _cached_cfunc(pyfunc: Callable[..., Any], sig: Any) -> tuple[CFunc, bool]:
    """``pyfunc`` as a disk-cached C function, not compiled yet, and whether its cache is warm
    (the stamp of :mod:`trimule_mj.jit` covers every source it inlines)."""
    cf = _new_cfunc(pyfunc, sig)
    cf.enable_caching()
    numba_cf: Any = cf  # numba's cache API is not typed
    warm = (
        numba_cf._cache.load_overload(numba_cf._sig, numba_cf._targetdescr.target_context)
        is not None
    )
    return cf, warm


def quiet_compile_notice() -> None:
    """This process (a worker of one that has checked the cache) says nothing of a compile."""
    _QUIET.append(True)


def compile_notice_checked() -> bool:
    """Whether this process has checked the cache for the notice (or was told to keep quiet)."""
    return bool(_NOTICE_GIVEN or _QUIET or _dispatch in _CHECKED or _dispatch in _CFUNCS)


def announce_cold_compile() -> None:
    """Say on stderr, once per process and before any kernel compiles, that this first run
    compiles the controller: when the dispatcher's cache is cold, every kernel's is (they share
    the package stamp), and the compile takes seconds where a warm load takes milliseconds."""
    if compile_notice_checked():
        return
    cf, warm = _cached_cfunc(_dispatch, _DISPATCH_SIG)
    _CHECKED[_dispatch] = cf  # compiled (or loaded) by dispatcher(), not checked again
    if not warm:
        _NOTICE_GIVEN.append(True)
        print(
            f"compiling the controller (first run only, ~{COLD_COMPILE_S} s)",
            file=sys.stderr,
            flush=True,
        )


def _compile(pyfunc: Callable[..., Any], sig: Any, cache: bool) -> CFunc:
    """A C function from ``pyfunc``; with ``cache``, loaded from numba's cache when warm, else
    compiled after the notice of :func:`announce_cold_compile`."""
    if cache:
        announce_cold_compile()
        cf = _CHECKED.pop(pyfunc, None) or _cached_cfunc(pyfunc, sig)[0]
    else:
        cf = _new_cfunc(pyfunc, sig)
    with ticks.first_class_quiet():
        cf.compile()
    return cf


def _cfunc(key: Any, make: Callable[[], CFunc]) -> CFunc:
    with _COMPILE_LOCK:
        if key not in _CFUNCS:
            _CFUNCS[key] = make()
        return _CFUNCS[key]


def dispatcher() -> CFunc:
    """The compiled ``mjcb_control`` (kept alive here: MuJoCo holds only its address)."""
    return _cfunc(_dispatch, lambda: _compile(_dispatch, _DISPATCH_SIG, cache=True))


def row_tick(tick: Any) -> CFunc | None:
    """A user law's row tick, compiled once per process; None for a built-in law's tick (the
    dispatcher calls those directly)."""
    if isinstance(tick, ticks.BuiltinTick):
        return None

    def user_row(row: int, k: int) -> int:
        return tick(k, _views(row))  # type: ignore[no-any-return]

    return _cfunc(tick, lambda: _compile(user_row, _ROW_SIG, cache=False))


_TABLE = np.zeros(HEADER + MAX_RUNS * N_COLUMNS, dtype=np.int64)
_TABLE[H_NROWS] = MAX_RUNS
_ROWS = _TABLE[HEADER:].reshape(MAX_RUNS, N_COLUMNS)
_FLOATS = _ROWS.view(np.float64)
_CELL.value = int(_TABLE.ctypes.data)
_LOCK = threading.Lock()
_ACTIVE: list[int] = [0]
_PREVIOUS: list[Any] = []
"""The control callback installed before the first registered run (put back after the last)."""


def python_registrations() -> int:
    """Runs so far in this process whose tick runs in Python (:class:`PythonRowTick`)."""
    return _REGISTRATIONS[1]


def registrations() -> int:
    """Runs registered with the native callback so far in this process (every run)."""
    return _REGISTRATIONS[0]


_REGISTRATIONS: list[int] = [0, 0]


def misses() -> int:
    """Callback calls so far from mjData that no run had registered (left untouched)."""
    return int(_TABLE[H_MISSES])


_PY_ROW_TICK = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, ctypes.c_int64)
"""The C type of a row tick, ``int64 tick(int64 row, int64 k)``, for one written in Python."""


class PythonRowTick:
    """A tick run by Python (a Python law's, or a compiled tick called from Python) that the
    native dispatcher reaches as a row tick, through a ctypes callback (which takes the GIL).

    Nothing may escape into MuJoCo: the law's misbehaviour (:class:`~.ticks.LawFailure`) is
    status BAD_TORQUE with its reason in :attr:`why`; anything else it raises, SystemExit and
    KeyboardInterrupt included, is status LAW_RAISED with the exception in :attr:`raised`,
    which the stepping loop raises or reports after the chunk of steps.

    Args:
        tick: ``tick(k, arrays) -> status`` (:mod:`~trimule_mj.sim.ticks`).
        arrays: the tick's arrays (:class:`~trimule_mj.sim.tick_arrays.TickArrays`).
    """

    def __init__(self, tick: Any, arrays: io.Arrays) -> None:
        self._tick = tick
        self._args = arrays
        self.why = ""
        self.raised: BaseException | None = None
        self._thunk = _PY_ROW_TICK(self._call)
        self.address = int(ctypes.cast(self._thunk, ctypes.c_void_p).value or 0)

    def _call(self, row: int, k: int) -> int:
        try:
            return int(self._tick(k, self._args))
        except ticks.LawFailure as exc:
            self.why = str(exc)
            return io.BAD_TORQUE
        except BaseException as exc:  # noqa: BLE001 - nothing may unwind through MuJoCo
            self.raised = exc
            return io.LAW_RAISED


class NativeRun:
    """One run registered with the native callback, installed while any run is registered.

    Use as a context manager: entering registers the run (and installs the callback if no run
    was registered, keeping whatever control callback was installed before); leaving retracts
    the row and, when it was the last, puts that callback back, whatever happened inside. The
    callback is never swapped while a run is registered: every run of the process, in any
    thread, is routed by the ``mjData*`` MuJoCo hands it.

    Args:
        tick: the law's tick: a built-in law's (:class:`~.ticks.BuiltinTick`), a compiled
            one (:func:`~.ticks.compiled_tick`) or a Python law's (:class:`~.ticks.PythonTick`).
        data: the run's MjData.
        arrays: the tick's arrays (:func:`~trimule_mj.sim.tick_arrays.tick_arrays` of
            ``data`` and the run's own), kept alive by this object while registered.
        dt: control period (s).
        through_python: run a compiled tick from Python (:class:`PythonRowTick`), as a Python
            law's always is; the traces are the same bits, the cost is Python's.
    """

    def __init__(
        self,
        tick: Any,
        data: mujoco.MjData,
        arrays: io.Arrays,
        dt: float,
        through_python: bool = False,
    ) -> None:
        run = dict(zip(io.TickArrays._fields, arrays, strict=True))
        for name in io.RUN_ARRAYS:
            a, dtype = run[name], np.int64 if name == "icfg" else np.float64
            if a.dtype != dtype or not a.flags.c_contiguous or not a.flags.writeable:
                raise ValueError(f"{name} must be a writable C-contiguous {dtype.__name__} array")
        if run["schedule"].shape[0] != run["rows"].shape[0]:
            raise ValueError("schedule and rows must have one row per tick")
        self._tick = tick
        self._arrays = tuple(arrays)  # a plain tuple (MjData's arrays never move)
        self.python: PythonRowTick | None = None
        self.row_tick: Any = None
        if through_python or isinstance(tick, ticks.PythonTick):
            self.python = self.row_tick = PythonRowTick(tick, self._arrays)
        else:
            self.row_tick = row_tick(tick)
        self.dispatch = dispatcher()
        self.time_offset = verified_time_offset(data)
        self._data = data
        self._dt = dt
        self.slot = -1
        self._packed: np.ndarray | None = None  # the row, packed on the first entry

    def _row(self) -> np.ndarray:
        a = io.TickArrays(*self._arrays)
        row = np.zeros(N_COLUMNS, dtype=np.int64)
        for col, array in zip(array_columns(R), self._arrays, strict=True):
            row[col] = array.ctypes.data
        if self.row_tick is None:
            row[R.law], row[R.tick] = self._tick.law, 0
        else:
            row[R.law], row[R.tick] = -1, int(self.row_tick.address or 0)
        row[R.nq], row[R.nv], row[R.nu] = len(a.qpos), len(a.qvel), len(a.ctrl)
        row[R.nsite], row[R.nbody] = len(a.site_xpos), len(a.xipos)
        row[R.nicfg], row[R.nconsts], row[R.nwork] = len(a.icfg), len(a.consts), len(a.work)
        row[R.nticks], row[R.ncols] = a.rows.shape
        row[R.nschedule] = a.schedule.shape[1]
        row[R.last_tick] = -1
        row[R.last_loop] = -1
        row[R.status] = io.OK
        row.view(np.float64)[R.dt] = self._dt
        loop = a.icfg[io.I.velocity_command] == 1 and a.icfg[io.I.velocity_loop] == 1
        row.view(np.float64)[R.loop_dt] = a.consts[io.F.loop_dt] if loop else 0.0
        return row

    def __enter__(self) -> NativeRun:
        # The arrays never move while this object keeps them: a session entered once per
        # control tick (the Gymnasium environment's step) packs its row once.
        if self._packed is None:
            self._packed = self._row()
        row = self._packed
        with _LOCK:
            free = np.flatnonzero(_ROWS[:, R.key] == 0)
            if free.size == 0:
                raise RuntimeError(f"more than {MAX_RUNS} native runs at once")
            self.slot = int(free[0])
            _ROWS[self.slot, 1:] = row[1:]
            _TABLE[H_TIME_OFFSET] = self.time_offset
            _ROWS[self.slot, R.key] = self._data._address  # published last
            if _ACTIVE[0] == 0:
                _PREVIOUS[:] = [mujoco.get_mjcb_control()]
                mujoco.set_mjcb_control(self.dispatch.ctypes)
            _ACTIVE[0] += 1
            _REGISTRATIONS[0] += 1
            _REGISTRATIONS[1] += self.python is not None
        return self

    def __exit__(self, *exc: object) -> None:
        with _LOCK:
            _ROWS[self.slot, R.key] = 0  # retracted first
            self.final_status, self.final_calls = self.status, int(_ROWS[self.slot, R.calls])
            _ROWS[self.slot, 1:] = 0
            _ACTIVE[0] -= 1
            if _ACTIVE[0] == 0:
                mujoco.set_mjcb_control(_PREVIOUS.pop() if _PREVIOUS else None)

    @property
    def status(self) -> int:
        """The run's status (``plant_side.OK`` or the failure of its failed tick)."""
        return int(_ROWS[self.slot, R.status])

    @property
    def fail_time(self) -> float:
        """``d->time`` (s) of the failed tick."""
        return float(_FLOATS[self.slot, R.fail_time])

    @property
    def last_tick(self) -> int:
        """The last tick index run (-1 before the first)."""
        return int(_ROWS[self.slot, R.last_tick])


_SELF_CHECKED: list[bool] = []


def array_columns(r: Any) -> tuple[int, ...]:
    """The columns of a row (offsets ``r``, :data:`R`) that hold the addresses of a tick's
    arrays, in :class:`~trimule_mj.sim.tick_arrays.TickArrays` order (the order :func:`_views`
    rebuilds them in)."""
    return tuple(getattr(r, name) for name in io.TickArrays._fields)


def self_check(data: mujoco.MjData, offsets: Any = None) -> None:
    """Check, once per process, the internals the native callback relies on; raise
    :class:`~trimule_mj.errors.TriMuleError` naming the versions on any mismatch (never a
    crash or wrong numbers later).

    Checked: numba, llvmlite and mujoco are the tested minor releases
    (:data:`trimule_mj.jit.TESTED`); numba's CFunc keeps the cache API :func:`_cached_cfunc`
    uses; ``mjData.time`` reads back through the offset from MuJoCo's introspection
    (``data``, sentinels); and the compiled row reader sees exactly the arrays, shapes and
    addresses the Python side wrote into a row of :data:`ROW` (the table's layout agrees on
    both sides of the call). ``offsets`` replaces the row offsets the Python side writes with
    (:data:`R`; tests give a wrong one to see the check fail).
    """
    if _SELF_CHECKED:
        return
    from trimule_mj.errors import TriMuleError
    from trimule_mj.jit import check_versions, describe_versions

    check_versions()
    probe = _new_cfunc(_dispatch, _DISPATCH_SIG)
    missing = [
        a
        for a in ("enable_caching", "_cache", "_sig", "_targetdescr", "compile")
        if not hasattr(probe, a)
    ]
    probe.enable_caching()
    if missing or not hasattr(getattr(probe, "_cache", None), "load_overload"):
        raise TriMuleError(
            f"numba's CFunc lacks {missing or ['_cache.load_overload']}, which the "
            f"native callback's cache uses ({describe_versions()})"
        )
    try:
        verified_time_offset(data)
    except RuntimeError as exc:
        raise TriMuleError(f"{exc} ({describe_versions()})") from None
    arrays = [np.zeros(n) for n in (3, 4)] + [
        np.zeros((5, 3)),
        np.zeros((5, 9)),
        np.zeros((6, 3)),
        np.zeros(2),
        np.zeros(4),
        np.zeros((6, 6)),
        np.zeros(7, dtype=np.int64),
        np.zeros(8),
        np.zeros((9, 2)),
        np.zeros((9, 10)),
        np.zeros(11),
    ]
    row = np.zeros(N_COLUMNS, dtype=np.int64)
    r = R if offsets is None else offsets
    for col, a in zip(array_columns(r), arrays, strict=True):
        row[col] = a.ctypes.data
    row[r.nq], row[r.nv], row[r.nu], row[r.nsite], row[r.nbody] = 3, 4, 2, 5, 6
    row[r.nicfg], row[r.nconsts], row[r.nwork] = 7, 8, 11
    row[r.nticks], row[r.ncols], row[r.nschedule] = 9, 10, 2
    seen = _views(int(row.ctypes.data))
    for a, b in zip(arrays, seen, strict=True):
        if a.shape != b.shape or a.dtype != b.dtype or a.ctypes.data != b.ctypes.data:
            raise TriMuleError(
                f"the native table's row layout disagrees between Python and "
                f"compiled code ({describe_versions()})"
            )
    _SELF_CHECKED.append(True)


def warm(tick: Any) -> float:
    """Load (or compile) the dispatcher and ``tick``'s row tick; returns the wall time (s)."""
    t0 = time.perf_counter()
    dispatcher()
    row_tick(tick)
    return time.perf_counter() - t0
