"""Signals during a command's writes: SIGTERM and SIGHUP unwind like an exception (so cleanup
runs), and no handler runs between the renames that swap an output into place."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

SWAP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})
"""Held back by :func:`signals_blocked` (SIGKILL cannot be: the next writer recovers from it)."""


@contextmanager
def signals_raise() -> Iterator[None]:
    """SIGTERM and SIGHUP raise SystemExit(128 + signal number) in the main thread, for the
    block, where they would otherwise kill the process without cleanup. Handlers a caller
    installed are kept; outside the main thread (where Python runs no handler) it does
    nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    saved = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is signal.SIG_DFL:
            saved[sig] = signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in saved.items():
            signal.signal(sig, old)


@contextmanager
def signals_blocked() -> Iterator[None]:
    """No handler of :data:`SWAP_SIGNALS` runs inside the block: they are delivered after it."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, SWAP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
