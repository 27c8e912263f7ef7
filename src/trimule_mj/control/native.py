"""The control tick as MuJoCo's native control callback: no Python runs between physics steps.

MuJoCo calls one C function, ``mjcb_control(const mjModel*, mjData*)``, for every mjData of
the process. :data:`dispatch` is that function, compiled by numba: it finds the run the
``mjData*`` belongs to in a process-wide int64 table (one row per registered run, columns
``R_*``: the ``mjData*`` as key, the law, the addresses and sizes of the run's MjData arrays
and of its ``icfg``, ``consts``, ``schedule``, ``rows`` and ``work``, the last tick, the
status), computes the tick index from ``d->time`` exactly as the Python callback does, and
runs the tick: a built-in law's through :func:`~trimule_mj.control.tick.builtin_tick` with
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
import os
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

from trimule_mj.control import plant_io as io
from trimule_mj.control import tick as ticks
from trimule_mj.control.mjdata_access import address, call_row_tick, pointer, verified_time_offset
from trimule_mj.jit import JIT

_SYMBOL = "trimule_mj_native_table_v2"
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

(R_KEY, R_TICK, R_QPOS, R_QVEL, R_SITE_XPOS, R_SITE_XMAT, R_XIPOS, R_CTRL, R_QFRC, R_XFRC,
 R_ICFG, R_CONSTS, R_SCHEDULE, R_ROWS, R_WORK, R_NQ, R_NV, R_NU, R_NSITE, R_NBODY, R_NICFG,
 R_NCONSTS, R_NTICKS, R_NCOLS, R_NSCHEDULE, R_NWORK, R_DT, R_LAST_TICK, R_STATUS,
 R_FAIL_TIME, R_CALLS, R_LAW) = range(32)  # fmt: skip
N_COLUMNS = 32
"""Words per row (``R_DT`` and ``R_FAIL_TIME`` hold float64 bits)."""
MAX_RUNS = 64
"""Runs registered at once in one process (threads)."""


@intrinsic
def _table_address(typingctx: Any) -> Any:
    """The int64 stored at the external symbol: the table's address, or 0."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        gv = builder.module.globals.get(_SYMBOL)
        if gv is None:
            gv = ir.GlobalVariable(builder.module, ir.IntType(64), _SYMBOL)
        return builder.load(gv)

    return types.int64(), codegen


_ND = np.ndarray


@njit(**JIT)
def _views(row_address: int) -> tuple[_ND, _ND, _ND, _ND, _ND, _ND, _ND, _ND, _ND, _ND, _ND,
                                      _ND, _ND]:  # fmt: skip
    """The run's arrays, in the tick's argument order, from the row at ``row_address``."""
    row = carray(pointer(row_address), (N_COLUMNS,), np.int64)  # type: ignore[call-arg]
    f64 = np.float64
    return (carray(pointer(row[R_QPOS]), (row[R_NQ],), f64),
            carray(pointer(row[R_QVEL]), (row[R_NV],), f64),
            carray(pointer(row[R_SITE_XPOS]), (row[R_NSITE], 3), f64),
            carray(pointer(row[R_SITE_XMAT]), (row[R_NSITE], 9), f64),
            carray(pointer(row[R_XIPOS]), (row[R_NBODY], 3), f64),
            carray(pointer(row[R_CTRL]), (row[R_NU],), f64),
            carray(pointer(row[R_QFRC]), (row[R_NV],), f64),
            carray(pointer(row[R_XFRC]), (row[R_NBODY], 6), f64),
            carray(pointer(row[R_ICFG]), (row[R_NICFG],), np.int64),
            carray(pointer(row[R_CONSTS]), (row[R_NCONSTS],), f64),
            carray(pointer(row[R_SCHEDULE]), (row[R_NTICKS], row[R_NSCHEDULE]), f64),
            carray(pointer(row[R_ROWS]), (row[R_NTICKS], row[R_NCOLS]), f64),
            carray(pointer(row[R_WORK]), (row[R_NWORK],), f64))  # fmt: skip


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
        if table[i, R_KEY] == key:
            r = i
            break
    if r < 0:
        header[H_MISSES] += 1
        header[H_LAST_MISS] = key
        return
    if table[r, R_STATUS] != io.OK:
        return
    offset = header[H_TIME_OFFSET] // 8
    t = carray(d, (offset + 1,), np.float64)[offset]
    k = int(round(t / floats[r, R_DT]))
    if k == table[r, R_LAST_TICK] or k >= table[r, R_NTICKS]:
        return
    table[r, R_LAST_TICK] = k
    table[r, R_CALLS] += 1
    status = _run_tick(table[r, R_LAW], table[r, R_TICK], base + 8 * (HEADER + N_COLUMNS * r), k)
    if status != io.OK:
        table[r, R_STATUS] = status
        floats[r, R_FAIL_TIME] = t


@njit(**JIT)
def _run_tick(law: int, function: int, row: int, k: int) -> int:
    """Tick k of the run at ``row``: built-in law number ``law`` (>= 0), else the row tick at
    ``function``."""
    if law >= 0:
        return ticks.builtin_tick(law, k, *_views(row))
    return call_row_tick(function, row, k)  # type: ignore[call-arg]


_ROW_SIG = types.int64(types.int64, types.int64)
_DISPATCH_SIG = types.void(types.voidptr, types.voidptr)
_CFUNCS: dict[Any, CFunc] = {}
_COMPILE_LOCK = threading.Lock()
_NOTICE_GIVEN: list[bool] = []
ANNOUNCED_ENV = "TRIMULE_MJ_COMPILE_CHECKED"
"""Set by the command line once it has checked the cache (and said so if cold): the workers it
starts inherit it and stay quiet."""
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
    warm = numba_cf._cache.load_overload(numba_cf._sig,
                                         numba_cf._targetdescr.target_context) is not None
    return cf, warm


def announce_cold_compile() -> None:
    """Say on stderr, once per process and before any kernel compiles, that this first run
    compiles the controller: when the dispatcher's cache is cold, every kernel's is (they share
    the package stamp), and the compile takes seconds where a warm load takes milliseconds."""
    if _NOTICE_GIVEN or _dispatch in _CFUNCS or os.environ.get(ANNOUNCED_ENV):
        return
    cf, warm = _cached_cfunc(_dispatch, _DISPATCH_SIG)
    _CHECKED[_dispatch] = cf  # compiled (or loaded) by dispatcher(), not checked again
    if not warm:
        _NOTICE_GIVEN.append(True)
        print(f"compiling the controller (first run only, ~{COLD_COMPILE_S} s)",
              file=sys.stderr, flush=True)  # fmt: skip


def _compile(pyfunc: Callable[..., Any], sig: Any, cache: bool) -> CFunc:
    """A C function from ``pyfunc``; with ``cache``, loaded from numba's cache when warm, else
    compiled after the notice of :func:`announce_cold_compile`."""
    if cache:
        announce_cold_compile()
        cf = _CHECKED.pop(pyfunc, None) or _cached_cfunc(pyfunc, sig)[0]
    else:
        cf = _new_cfunc(pyfunc, sig)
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
        return tick(k, *_views(row))  # type: ignore[no-any-return]

    return _cfunc(tick, lambda: _compile(user_row, _ROW_SIG, cache=False))


_TABLE = np.zeros(HEADER + MAX_RUNS * N_COLUMNS, dtype=np.int64)
_TABLE[H_NROWS] = MAX_RUNS
_ROWS = _TABLE[HEADER:].reshape(MAX_RUNS, N_COLUMNS)
_FLOATS = _ROWS.view(np.float64)
_CELL.value = int(_TABLE.ctypes.data)
_LOCK = threading.Lock()
_ACTIVE: list[int] = [0]


def registrations() -> int:
    """Runs registered with the native callback so far in this process."""
    return _REGISTRATIONS[0]


_REGISTRATIONS: list[int] = [0]


def misses() -> int:
    """Callback calls so far from mjData that no run had registered (left untouched)."""
    return int(_TABLE[H_MISSES])


class NativeRun:
    """One run registered with the native callback, installed while any run is registered.

    Use as a context manager: entering registers the run (and installs the callback if no run
    was registered); leaving retracts the row and unsets the callback when it was the last,
    whatever happened inside.

    Args:
        tick: the law's compiled tick (:func:`trimule_mj.control.tick.compiled_tick`).
        data: the run's MjData.
        icfg, consts, schedule, rows, work: the run's arrays (:mod:`~.plant_io`), kept alive
            by this object while registered.
        dt: control period (s).
    """

    def __init__(self, tick: Any, data: mujoco.MjData, icfg: _ND, consts: _ND, schedule: _ND,
                 rows: _ND, work: _ND, dt: float) -> None:  # fmt: skip
        for name, a, dtype in (("icfg", icfg, np.int64), ("consts", consts, np.float64),
                               ("schedule", schedule, np.float64), ("rows", rows, np.float64),
                               ("work", work, np.float64)):  # fmt: skip
            if a.dtype != dtype or not a.flags.c_contiguous or not a.flags.writeable:
                raise ValueError(f"{name} must be a writable C-contiguous {dtype.__name__} array")
        if schedule.shape[0] != rows.shape[0]:
            raise ValueError("schedule and rows must have one row per tick")
        self._tick = tick
        self.row_tick = row_tick(tick)
        self.dispatch = dispatcher()
        self.time_offset = verified_time_offset(data)
        self._keep = (data, icfg, consts, schedule, rows, work)
        self._dt = dt
        self.slot = -1

    def _row(self) -> np.ndarray:
        data, icfg, consts, schedule, rows, work = self._keep
        row = np.zeros(N_COLUMNS, dtype=np.int64)
        for col, a in ((R_QPOS, data.qpos), (R_QVEL, data.qvel), (R_SITE_XPOS, data.site_xpos),
                       (R_SITE_XMAT, data.site_xmat), (R_XIPOS, data.xipos), (R_CTRL, data.ctrl),
                       (R_QFRC, data.qfrc_applied), (R_XFRC, data.xfrc_applied), (R_ICFG, icfg),
                       (R_CONSTS, consts),
                       (R_SCHEDULE, schedule), (R_ROWS, rows), (R_WORK, work)):  # fmt: skip
            row[col] = a.ctypes.data
        if self.row_tick is None:
            row[R_LAW], row[R_TICK] = self._tick.law, 0
        else:
            row[R_LAW], row[R_TICK] = -1, int(self.row_tick.address or 0)
        row[R_NQ], row[R_NV], row[R_NU] = len(data.qpos), len(data.qvel), len(data.ctrl)
        row[R_NSITE], row[R_NBODY] = len(data.site_xpos), len(data.xipos)
        row[R_NICFG], row[R_NCONSTS], row[R_NWORK] = len(icfg), len(consts), len(work)
        row[R_NTICKS], row[R_NCOLS] = rows.shape
        row[R_NSCHEDULE] = schedule.shape[1]
        row[R_LAST_TICK] = -1
        row[R_STATUS] = io.OK
        row.view(np.float64)[R_DT] = self._dt
        return row

    def __enter__(self) -> NativeRun:
        row = self._row()
        with _LOCK:
            free = np.flatnonzero(_ROWS[:, R_KEY] == 0)
            if free.size == 0:
                raise RuntimeError(f"more than {MAX_RUNS} native runs at once")
            self.slot = int(free[0])
            _ROWS[self.slot, 1:] = row[1:]
            _TABLE[H_TIME_OFFSET] = self.time_offset
            _ROWS[self.slot, R_KEY] = self._keep[0]._address  # published last
            if _ACTIVE[0] == 0:
                mujoco.set_mjcb_control(self.dispatch.ctypes)
            _ACTIVE[0] += 1
            _REGISTRATIONS[0] += 1
        return self

    def __exit__(self, *exc: object) -> None:
        with _LOCK:
            _ROWS[self.slot, R_KEY] = 0  # retracted first
            self.final_status, self.final_calls = self.status, int(_ROWS[self.slot, R_CALLS])
            _ROWS[self.slot, 1:] = 0
            _ACTIVE[0] -= 1
            if _ACTIVE[0] == 0:
                mujoco.set_mjcb_control(None)

    @property
    def status(self) -> int:
        """The run's status (``plant_io.OK`` or the failure of its failed tick)."""
        return int(_ROWS[self.slot, R_STATUS])

    @property
    def fail_time(self) -> float:
        """``d->time`` (s) of the failed tick."""
        return float(_FLOATS[self.slot, R_FAIL_TIME])

    @property
    def last_tick(self) -> int:
        """The last tick index run (-1 before the first)."""
        return int(_ROWS[self.slot, R_LAST_TICK])


def warm(tick: Any) -> float:
    """Load (or compile) the dispatcher and ``tick``'s row tick; returns the wall time (s)."""
    t0 = time.perf_counter()
    dispatcher()
    row_tick(tick)
    return time.perf_counter() - t0
