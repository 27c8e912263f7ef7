"""argparse types and size checks of the command line: a bad value is a clear message and exit 2.

Every check here runs before any work or allocation; the sizes are bounded by what the
machine can hold (:func:`check_memory`), not by a fixed number.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable

from trimule_mj.errors import InputError

FLOAT_BYTES = 8
"""Bytes of one float64 sample."""


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= minimum."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if value < minimum:
            need = "non-negative" if minimum == 0 else f"at least {minimum}"
            raise argparse.ArgumentTypeError(f"must be {need}, got {value}")
        return value

    return parse


def positive_seconds(text: str) -> float:
    """An argparse type: a finite positive number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


def nonnegative_seconds(text: str) -> float:
    """An argparse type: a finite number of seconds, zero or more."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value >= 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be zero or more seconds, got {text}")
    return value


def point_mm(text: str) -> tuple[float, float, float]:
    """An argparse type: "X,Y,Z", three finite numbers (mm), returned in m."""
    parts = text.split(",")
    try:
        values = tuple(float(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not three numbers X,Y,Z (mm): {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z (mm), got {text!r}")
    return (values[0] / 1e3, values[1] / 1e3, values[2] / 1e3)


def degrees_arg(text: str) -> float:
    """An argparse type: a finite angle in degrees, returned in rad."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite angle in degrees, got {text}")
    return math.radians(value)


def out_dir(command: str) -> Callable[[str], str]:
    """An argparse type: an output folder ``command`` may write (see
    :func:`trimule_mj.outputs.check_out_dir`), checked when the command line is read."""
    from trimule_mj.outputs import check_out_dir

    def parse(text: str) -> str:
        try:
            check_out_dir(text, command, option="")
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return text

    return parse


def out_file(text: str) -> str:
    """An argparse type: a file the command can write at its end (checked up front)."""
    from trimule_mj.outputs import check_out_file

    try:
        check_out_file(text, option="")
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def available_memory() -> int | None:
    """Bytes of memory the system can give without swapping (MemAvailable), or None."""
    try:
        with open("/proc/meminfo", "rb") as fh:
            for line in fh:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return None


def check_memory(nbytes: float, what: str, label: str) -> None:
    """Refuse work whose arrays alone need more memory than is available.

    Args:
        nbytes: bytes the work's arrays hold at once (computed from their sizes).
        what: the work, for the message ("the torque check's 1.6e9 samples").
        label: the option or key and its value (``--dt 1e-09``).

    Raises:
        InputError: ``nbytes`` exceeds :func:`available_memory`.
    """
    avail = available_memory()
    if avail is not None and nbytes > avail:
        raise InputError(
            f"{label}: {what} would need {nbytes / 2**30:.3g} GiB of memory, more "
            f"than the {avail / 2**30:.3g} GiB available"
        )


def check_duration(
    value: float,
    label: str,
    tick: float,
    longest: float | None = None,
    bytes_per_tick: float = 0.0,
) -> float:
    """A simulated duration (s) of at least one control tick, bounded by path and memory.

    Args:
        value: the duration (s).
        label: the option or key, for the message (``--duration``, ``study.toml: duration_s``).
        tick: the control period (s): a run records one row per tick and needs at least one.
        longest: the longest duration allowed (s; the path's), or None.
        bytes_per_tick: bytes the run's arrays hold per tick (for :func:`check_memory`).

    Raises:
        InputError: not finite, shorter than one tick, longer than ``longest`` or than
            memory allows; the message names ``label``, the value and the bound.
    """
    if not (isinstance(value, int | float) and math.isfinite(value)):
        raise InputError(f"{label} = {value!r}: expected a finite number of seconds")
    if value < tick:
        raise InputError(f"{label} = {value!r}: expected at least one control tick ({tick} s)")
    if longest is not None and value > longest:
        raise InputError(f"{label} = {value!r}: expected at most the path's {longest} s")
    n_ticks = round(value / tick)
    check_memory(n_ticks * bytes_per_tick, f"{n_ticks:.3g} control ticks", f"{label} = {value!r}")
    return float(value)
