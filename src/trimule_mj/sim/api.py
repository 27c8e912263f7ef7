"""``law_spec``: the RunSpec of a law given by name, by file or as an object.

The public one-call run, :func:`trimule_mj.api.simulate`, is a layer up: it may also write the
run's Rerun recording, and sim does not import the layer that draws.
"""

from __future__ import annotations

from typing import Any

from trimule_mj.errors import InputError
from trimule_mj.names import LAWS
from trimule_mj.sim.closed_loop import RunSpec, law_name


def law_spec(
    law: Any,
    disturbance: str = "dis1",
    seed: int = 0,
    duration: float | None = None,
    variant: str = "exact",
    plant: str = "nominal",
    settle: float = 0.0,
    drive: Any = None,
) -> RunSpec:
    """The RunSpec of ``law``: a built-in name, "FILE.py:NAME", or a law object; ``drive`` as
    :func:`~trimule_mj.plant.drive.load_drive` takes it (None: ideal).

    Raises:
        InputError: an unknown name, or a user law that cannot be loaded.
    """
    from trimule_mj.plant.drive import load_drive

    servo = load_drive(drive)
    if isinstance(law, str):
        if ":" in law:
            from trimule_mj.control.user import load_user_law

            law = load_user_law(law)
        elif law in LAWS:
            return RunSpec(
                law,
                disturbance,
                seed,
                variant,
                duration,
                plant=plant,
                settle=settle,
                drive=servo,
            )
        else:
            raise InputError(f"unknown law {law!r}; expected one of {list(LAWS)} or FILE.py:NAME")
    return RunSpec(
        law_name(law),
        disturbance,
        seed,
        variant,
        duration,
        law=law,
        plant=plant,
        settle=settle,
        drive=servo,
    )
