"""``trimule view``: check recording files and open them in the Rerun viewer."""

from __future__ import annotations

import os
import shlex
import shutil
import socket
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from trimule_mj.errors import InputError

RRD_MAGIC = b"RRF2"
"""First four bytes of an .rrd file of this SDK."""
DEFAULT_BIND = "127.0.0.1"
"""Address the viewer's servers listen on: this machine only (rerun's own default is all)."""
DEFAULT_PORT = 9876
"""Rerun's default port of the viewer's gRPC server."""
DEFAULT_WEB_PORT = 9090
"""Rerun's default port of the web viewer's HTTP server."""
MAX_PORT = 2**16 - 1


@dataclass(frozen=True)
class Serve:
    """Where the viewer's servers listen: an address, the gRPC port and the web viewer's port.

    ``web_port`` 0 lets rerun pick a free port.
    """

    bind: str = DEFAULT_BIND
    port: int = DEFAULT_PORT
    web_port: int = DEFAULT_WEB_PORT

    @classmethod
    def of(cls, bind: str | None, port: int | None, web_port: int | None) -> Serve:
        """A Serve from command-line options, None being the default.

        Raises:
            InputError: a port outside 0..65535.
        """
        serve = cls(
            DEFAULT_BIND if bind is None else bind,
            DEFAULT_PORT if port is None else port,
            DEFAULT_WEB_PORT if web_port is None else web_port,
        )
        for option, value in (("--port", serve.port), ("--web-port", serve.web_port)):
            if not 0 <= value <= MAX_PORT:
                raise InputError(f"{option} must be a TCP port, 0..{MAX_PORT}, got {value}")
        return serve

    def flags(self, web: bool) -> list[str]:
        """The rerun CLI flags (the web viewer's port only with ``web``)."""
        out = ["--bind", self.bind, "--port", str(self.port)]
        return out + (["--web-viewer-port", str(self.web_port)] if web else [])

    def check_free(self, web: bool) -> None:
        """Raise if a port the viewer would listen on is taken.

        Raises:
            InputError: naming the port, its option and the address.
        """
        ports = [("--port", self.port)] + ([("--web-port", self.web_port)] if web else [])
        for option, port in ports:
            if port and not port_is_free(self.bind, port):
                raise InputError(
                    f"port {port} on {self.bind} is in use ({option}); pick another with {option}"
                )


def port_is_free(bind: str, port: int) -> bool:
    """Whether a TCP server can listen on ``bind``:``port`` now.

    Raises:
        InputError: ``bind`` is not an address of this machine.
    """
    try:
        family, kind, proto, _, address = socket.getaddrinfo(
            bind, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )[0]
    except socket.gaierror as exc:
        raise InputError(f"cannot listen on {bind!r} (--bind): {exc.strerror}") from None
    with socket.socket(family, kind, proto) as s:
        # As a server does: a port left in TIME_WAIT by a closed connection is free.
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(address)
        except OSError:
            return False
    return True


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


def viewer_command(
    paths: Sequence[str | os.PathLike[str]], web: bool = False, serve: Serve | None = None
) -> list[str]:
    """The command that opens ``paths`` in the rerun-sdk's viewer (``--web-viewer``: browser).

    ``serve`` adds where its servers listen (:meth:`Serve.flags`); None adds nothing.
    """
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    base = [exe] if Path(exe).is_file() else [sys.executable, "-m", "rerun"]
    flags = [] if serve is None else serve.flags(web)
    return [
        *base,
        *(["--web-viewer"] if web else []),
        *flags,
        *(str(Path(p).resolve()) for p in paths),
    ]


def view(
    paths: Sequence[str | os.PathLike[str]], web: bool = False, serve: Serve | None = None
) -> int:
    """``trimule view``: open the recordings at once in the Rerun viewer (one process).

    All files load into one viewer, as recordings of the application ``trimule-mj``: they
    share its blueprint and the ``sim_time`` timeline. ``web`` serves the web viewer instead
    (``rerun --web-viewer``). Without a display (CI, or no DISPLAY / WAYLAND_DISPLAY) and
    without ``web``, nothing is launched: the command to run is printed instead. In CI
    nothing is launched either way.

    The viewer's servers listen where ``serve`` says (default :class:`Serve`: 127.0.0.1, rerun's
    ports); a port already taken is refused before anything starts.

    Returns:
        The viewer's exit code, or 0 when nothing was launched.

    Raises:
        InputError: no files, or a file that is missing, unreadable or not an .rrd; a port
            in use (naming it).
    """
    if not paths:
        raise InputError("no recordings to view")
    files = [check_recording_file(p) for p in paths]
    serve = Serve() if serve is None else serve
    cmd = viewer_command(files, web, serve)
    ci = _in_ci(os.environ)
    if ci or (not web and not has_display()):
        names = " ".join(shlex.quote(str(f.resolve())) for f in files)
        why = "CI" if ci else "DISPLAY and WAYLAND_DISPLAY are unset"
        print(
            f"trimule view: no display ({why}); not starting the Rerun viewer.\n"
            f"To open the recordings on a machine with a display (rerun-sdk 0.41 installed):\n"
            f"    rerun {names}\n"
            f"or, here, serve them to a web browser:\n"
            f"    {shlex.join(viewer_command(files, web=True, serve=serve))}\n"
            f"    (same as: trimule view --web {names})"
        )
        return 0
    serve.check_free(web)
    try:
        return subprocess.call(cmd)
    except KeyboardInterrupt:
        return 130
    except OSError as exc:
        raise InputError(f"cannot start the Rerun viewer ({shlex.join(cmd)}): {exc}") from None
