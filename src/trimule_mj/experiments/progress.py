"""The job bar of ``trimule reproduce``: its rate and time left count from warm jobs only.

On a cold cache each worker process compiles the kernels inside its first job (about 80 s,
``sim.native.announce_cold_compile``), and the jobs after it take seconds. tqdm's own
estimate divides the time so far by the jobs done, so the first jobs' compile made the first
run promise hours (``1/191 [01:22<4:21:03]``) for a job that ends in minutes. Here the clock
of the rate starts when each worker's first closed-loop run (where the controller compiles)
has finished; until then the time left shows as ``?``. The elapsed time stays the whole
run's.
"""

from __future__ import annotations

from typing import Any

from tqdm import tqdm


def warm_rate(n: int, now: float, start: tuple[float, int] | None) -> float | None:
    """Jobs per second since the clock ``start`` = (time (s), jobs done then), or None.

    None (the bar shows no rate and no time left): the clock has not started, or no job has
    finished since, or no time has passed.
    """
    if start is None:
        return None
    t0, n0 = start
    if n <= n0 or now <= t0:
        return None
    return (n - n0) / (now - t0)


class JobBar(tqdm):  # type: ignore[type-arg]
    """A tqdm bar of jobs whose rate and time left leave out the jobs that compile.

    Args:
        cold: the compiling jobs whose time holds the compile: one per worker process (each
            compiles in its first); the clock starts when that many have finished.
        **kwargs: tqdm's.
    """

    def __init__(self, *args: Any, cold: int = 1, **kwargs: Any) -> None:
        self.cold = max(int(cold), 0)
        self.clock: tuple[float, int] | None = None
        super().__init__(*args, **kwargs)
        if self.cold == 0:
            self.clock = (self._time(), self.n)

    def update(self, n: float | None = 1, compiling: bool = True) -> bool | None:
        """Count ``n`` more jobs done, of a kind that compiles in a worker's first one or not
        (a torque check compiles no controller); the ``cold``-th compiling one starts the
        clock of the rate, and every job done before it is left out of the rate."""
        if self.clock is None and compiling:
            self.cold -= int(n or 0)
            if self.cold <= 0:
                self.clock = (self._time(), int(self.n + (n or 0)))
        return super().update(n)

    @property
    def format_dict(self) -> dict[str, Any]:
        """tqdm's fields, with the rate (and so the time left) of the warm jobs."""
        d = dict(super().format_dict)
        # 0, not None: tqdm shows 0 as an unknown rate ("?"), and takes None for "use n / elapsed".
        d["rate"] = warm_rate(self.n, self._time(), self.clock) or 0.0
        return d
