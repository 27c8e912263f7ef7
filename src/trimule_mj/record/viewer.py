"""``trimule view``: check recording files and open them in the Rerun viewer."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from trimule_mj.errors import InputError

RRD_MAGIC = b"RRF2"
"""First four bytes of an .rrd file of this SDK."""


def _read_head(path: Path, n: int) -> bytes:
    with open(path, "rb") as fh:
        return fh.read(n)


def check_recording_file(path: str | os.PathLike[str]) -> Path:
    """``path`` if it is a readable .rrd file (it starts with the RRD magic).

    Raises:
        InputError: naming the file, if it is missing, not a file, unreadable or not an .rrd.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"recording not found: {p}")
    if not p.is_file():
        raise InputError(f"not a recording file: {p} is a directory or special file")
    try:
        head = _read_head(p, len(RRD_MAGIC))
    except OSError as exc:
        raise InputError(f"cannot read recording {p}: {exc.strerror or exc}") from None
    if head != RRD_MAGIC:
        raise InputError(f"not a Rerun .rrd recording: {p} (it does not start with {RRD_MAGIC!r})")
    return p


def _in_ci(env: Mapping[str, str]) -> bool:
    return env.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """Whether a native viewer window can open: not CI, and on Linux an X11/Wayland display."""
    env = os.environ if env is None else env
    if _in_ci(env):
        return False
    if sys.platform.startswith(("linux", "freebsd", "openbsd")):
        return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))
    return True


def viewer_command(paths: Sequence[str | os.PathLike[str]], web: bool = False) -> list[str]:
    """The command that opens ``paths`` in the rerun-sdk's viewer (``--web-viewer``: browser)."""
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    base = [exe] if Path(exe).is_file() else [sys.executable, "-m", "rerun"]
    return [*base, *(["--web-viewer"] if web else []), *(str(Path(p).resolve()) for p in paths)]


def view(paths: Sequence[str | os.PathLike[str]], web: bool = False) -> int:
    """``trimule view``: open the recordings at once in the Rerun viewer (one process).

    All files load into one viewer, as recordings of the application ``trimule-mj``: they
    share its blueprint and the ``sim_time`` timeline. ``web`` serves the web viewer instead
    (``rerun --web-viewer``). Without a display (CI, or no DISPLAY / WAYLAND_DISPLAY) and
    without ``web``, nothing is launched: the command to run is printed instead. In CI
    nothing is launched either way.

    Returns:
        The viewer's exit code, or 0 when nothing was launched.

    Raises:
        InputError: no files, or a file that is missing, unreadable or not an .rrd.
    """
    if not paths:
        raise InputError("no recordings to view")
    files = [check_recording_file(p) for p in paths]
    cmd = viewer_command(files, web)
    ci = _in_ci(os.environ)
    if ci or (not web and not has_display()):
        names = " ".join(shlex.quote(str(f.resolve())) for f in files)
        why = "CI" if ci else "DISPLAY and WAYLAND_DISPLAY are unset"
        print(
            f"trimule view: no display ({why}); not starting the Rerun viewer.\n"
            f"To open the recordings on a machine with a display (rerun-sdk 0.41 installed):\n"
            f"    rerun {names}\n"
            f"or, here, serve them to a web browser:\n"
            f"    {shlex.join(viewer_command(files, web=True))}\n"
            f"    (same as: trimule view --web {names})"
        )
        return 0
    try:
        return subprocess.call(cmd)
    except KeyboardInterrupt:
        return 130
    except OSError as exc:
        raise InputError(f"cannot start the Rerun viewer ({shlex.join(cmd)}): {exc}") from None
