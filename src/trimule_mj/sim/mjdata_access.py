"""Reaching mjData from machine code: pointer casts, indirect calls and the ``time`` field.

numba intrinsics for the native control callback (:mod:`trimule_mj.sim.native`), and the
byte offset of ``mjData.time`` from MuJoCo's own introspection tables, verified on a live
MjData with sentinels (the offset moved between MuJoCo 4.0 and 4.1; nothing is guessed).
"""

from __future__ import annotations

import ctypes
import struct
from typing import Any

import mujoco
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def pointer(typingctx: Any, address: Any) -> Any:
    """int64 -> void*."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(types.int64), codegen


@intrinsic
def address(typingctx: Any, pointer: Any) -> Any:
    """void* -> int64."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.ptrtoint(args[0], ir.IntType(64))

    return types.int64(types.voidptr), codegen


@intrinsic
def call_row_tick(typingctx: Any, function: Any, row: Any, k: Any) -> Any:
    """Call the C function ``int64 f(int64 row, int64 k)`` at address ``function``."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        i64 = ir.IntType(64)
        fnty = ir.FunctionType(i64, [i64, i64])
        return builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1], args[2]])

    return types.int64(types.int64, types.int64, types.int64), codegen


def _time_offset() -> int:
    """Byte offset of ``time`` in mjData, from MuJoCo's introspection tables (C layout)."""
    from mujoco.introspect import enums, structs

    scalars = {
        "mjtNum": ctypes.c_double,
        "double": ctypes.c_double,
        "float": ctypes.c_float,
        "int": ctypes.c_int,
        "unsigned int": ctypes.c_uint,
        "mjtSize": ctypes.c_int64,
        "size_t": ctypes.c_size_t,
        "uintptr_t": ctypes.c_size_t,
        "mjtBool": ctypes.c_ubyte,
        "mjtByte": ctypes.c_ubyte,
        "char": ctypes.c_char,
        "unsigned char": ctypes.c_ubyte,
        "uint64_t": ctypes.c_uint64,
        "int64_t": ctypes.c_int64,
    }
    built: dict[str, Any] = {}

    def ctype(t: Any) -> Any:
        kind = type(t).__name__
        if kind == "PointerType":
            return ctypes.c_void_p
        if kind == "ArrayType":
            c = ctype(t.inner_type)
            for n in reversed(t.extents):
                c = c * n
            return c
        if t.name in scalars:
            return scalars[t.name]
        if t.name in enums.ENUMS:
            return ctypes.c_int
        return compound(t.name)

    def compound(name: str) -> Any:
        if name not in built:
            fields = [(f.name, ctype(f.type)) for f in structs.STRUCTS[name].fields]
            built[name] = type(name, (ctypes.Structure,), {"_fields_": fields})
        return built[name]

    return int(compound("mjData").time.offset)


_TIME_OFFSET: list[int] = []


def verified_time_offset(data: mujoco.MjData) -> int:
    """The offset of ``time``, checked on ``data``: two sentinels must read back through it."""
    if not _TIME_OFFSET:
        _TIME_OFFSET.append(_time_offset())
    offset = _TIME_OFFSET[0]
    saved = data.time
    try:
        for sentinel in (struct.unpack("<d", bytes.fromhex("0123456789abcdc0"))[0], -1.25e-77):
            data.time = sentinel
            if ctypes.c_double.from_address(data._address + offset).value != sentinel:
                raise RuntimeError(
                    f"mjData.time is not at byte {offset} in mujoco {mujoco.__version__}"
                )
    finally:
        data.time = saved
    return offset
