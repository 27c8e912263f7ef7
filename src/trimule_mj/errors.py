"""The package's single exception hierarchy."""

from __future__ import annotations


class TriMuleError(Exception):
    """Root of every error this package raises on purpose."""


class WorkspaceError(TriMuleError):
    """A pose is outside the workspace: a joint or stroke limit, or unreachable."""


class SingularityError(TriMuleError):
    """A pose is at or too near a kinematic singularity."""


class ConvergenceError(TriMuleError):
    """A numerical solve (forward kinematics) did not converge."""


class InputError(TriMuleError, ValueError):
    """A malformed input file or argument (path file, gain file, option, name).

    Also a ValueError, so that callers that catch bad values the standard way catch it too.
    """


class SimulationError(TriMuleError):
    """A simulation failed or diverged."""
