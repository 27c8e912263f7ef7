"""Output folders that appear whole or not at all, one writer at a time; JSON and npz writers.

A command writes into a fresh hidden folder beside its ``--out`` (``.NAME-partial-PID-TOKEN``)
and, once everything is written, puts it in place: an earlier output is renamed aside
(``.NAME-old-PID-TOKEN``), the new folder renamed to ``NAME``, and the old one removed. A reader
sees the old output or the new one, never a mix. Every output folder holds a marker file
(:data:`MARKER`) naming the command that wrote it; only such a folder, written by the same
command, is ever replaced. A lock file beside the output (``.NAME.lock``, ``flock``-ed, so a
killed holder releases it) keeps a second writer out, and whoever holds the lock removes the
partial and old folders that a killed run left, first putting an old output back if the
kill came between the two renames.
"""

from __future__ import annotations

import contextvars
import fcntl
import json
import os
import secrets
import shutil
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from trimule_mj.errors import InputError
from trimule_mj.signals import signals_blocked, signals_raise

MARKER = ".trimule-output"
"""File in every output folder: JSON ``{"command": ...}``, the command that wrote it."""
TOKEN_BYTES = 4
"""Random bytes (hex in names) that keep two temporary names of one process apart."""
PID_MAX = 2**22
"""Largest PID Linux hands out (``/proc/sys/kernel/pid_max`` can be raised no higher)."""
KERNEL_ROOTS = (Path("/proc"), Path("/sys"), Path("/dev"))
"""Kernel interfaces that look like folders, refused by path (see :func:`check_out_path`)."""
SHARED_MEMORY = Path("/dev/shm")
"""The one ordinary folder under /dev (a tmpfs any process may write)."""

_COMMAND: contextvars.ContextVar[str] = contextvars.ContextVar("trimule_command", default="trimule")


@contextmanager
def output_command(name: str) -> Iterator[None]:
    """Within this block, output folders are marked (and replaced only) as ``name``'s."""
    token = _COMMAND.set(name)
    try:
        yield
    finally:
        _COMMAND.reset(token)


def _partial_name(name: str, pid: int, token: str) -> str:
    return f".{name}-partial-{pid}-{token}"


def _old_name(name: str, pid: int, token: str) -> str:
    return f".{name}-old-{pid}-{token}"


def _lock_name(name: str) -> str:
    return f".{name}.lock"


def _name_room() -> int:
    token = "0" * (2 * TOKEN_BYTES)
    return max(
        len(_partial_name("", PID_MAX, token)),
        len(_old_name("", PID_MAX, token)),
        len(_lock_name("")),
    )


NAME_ROOM = _name_room()
"""Bytes the temporary names beside an output add to its name (so they fit the filesystem)."""


# ----------------------------------------------------------------------------- checks


def _label(option: str, text: str) -> str:
    return f"{option} {text!r}" if option else repr(text)


def _existing_ancestor(path: Path) -> Path:
    p = path
    while not os.path.lexists(p):
        p = p.parent
    return p


def _kernel_root(out: Path) -> Path | None:
    """The kernel interface (/proc, /sys, /dev but /dev/shm) ``out`` lies in, or None; as
    written and with its symbolic links resolved."""
    for p in (out, Path(os.path.realpath(out))):
        if p == SHARED_MEMORY or SHARED_MEMORY in p.parents:
            continue
        for root in KERNEL_ROOTS:
            if p == root or root in p.parents:
                return root
    return None


def check_out_path(
    path: str | os.PathLike[str], option: str = "--out", folder: bool = True
) -> Path:
    """``path`` as an absolute folder path that a command can create, checked without side effects.

    Refused (InputError naming ``option`` and the value): an empty name; a name or path longer
    than the filesystem allows (less the room of the temporary names beside it); a path
    through an existing file; a kernel interface (under /proc, /sys or /dev but /dev/shm,
    also through a symbolic link); a place where folders
    cannot be created (read-only or no permission); a symbolic link; with ``folder``, an
    existing file (a file's path, ``folder=False``, may name one: it is replaced).

    Returns:
        The absolute path (``..`` folded, symbolic links above it kept).
    """
    text = os.fspath(path)
    label = _label(option, text)
    if not text.strip():
        raise InputError(
            f"{label}: expected a folder name (an empty one would mean the current folder)"
        )
    if "\0" in text:
        raise InputError(f"{label}: a path cannot hold a NUL character")
    out = Path(os.path.abspath(text))
    if out.parent == out:
        raise InputError(f"{label}: is the root folder; expected a folder to write into")
    ancestor = _existing_ancestor(out.parent)
    try:
        name_max = os.pathconf(ancestor, "PC_NAME_MAX")
        path_max = os.pathconf(ancestor, "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    for part in out.parts[1:]:
        if len(os.fsencode(part)) > name_max:
            raise InputError(
                f"{label}: the name {part[:40]!r}... has {len(os.fsencode(part))} "
                f"bytes, more than the filesystem's {name_max}"
            )
    if len(os.fsencode(out.name)) + NAME_ROOM > name_max:
        raise InputError(
            f"{label}: the name has {len(os.fsencode(out.name))} bytes; at most "
            f"{name_max - NAME_ROOM} leave room for the temporary names beside it "
            f"(the filesystem allows {name_max})"
        )
    if len(os.fsencode(str(out))) + NAME_ROOM >= path_max:
        raise InputError(
            f"{label}: the path has {len(os.fsencode(str(out)))} bytes, too long "
            f"for the filesystem's {path_max}"
        )
    if not ancestor.is_dir():
        raise InputError(f"{label}: {ancestor} is a file, not a folder")
    # By path, not by probing: root passes os.access() and statvfs() in /proc and /sys alike,
    # and /dev is an ordinary writable tmpfs in most containers, where staging beside
    # /dev/null would rename the device aside. Only these three places hold kernel
    # interfaces on Linux; one mounted elsewhere fails cleanly at the lock file.
    root = _kernel_root(out)
    if root is not None:
        raise InputError(f"{label}: {root} is a kernel interface, not a place for output files")
    read_only = bool(os.statvfs(ancestor).f_flag & os.ST_RDONLY)
    if read_only or not os.access(ancestor, os.W_OK | os.X_OK):
        why = "read-only filesystem" if read_only else "permission denied"
        raise InputError(f"{label}: cannot create folders in {ancestor} ({why})")
    if out.is_symlink():
        raise InputError(
            f"{label}: is a symbolic link; give the folder it points to ({os.path.realpath(out)})"
        )
    if folder and os.path.lexists(out) and not out.is_dir():
        raise InputError(f"{label}: exists and is not a folder")
    return out


def marker_command(folder: Path) -> str | None:
    """The command named by ``folder``'s marker file, or None (no marker, or unreadable)."""
    try:
        data = json.loads((folder / MARKER).read_bytes())
    except (OSError, ValueError):
        return None
    command = data.get("command") if isinstance(data, dict) else None
    return command if isinstance(command, str) else None


def check_out_dir(
    path: str | os.PathLike[str], command: str | None = None, option: str = "--out"
) -> Path:
    """:func:`check_out_path`, and an existing folder must be one ``command`` may replace.

    Replaceable: an empty folder (not the current folder or one holding it), or a folder
    whose marker names ``command`` (default: the one set by :func:`output_command`).
    Anything else (a user's own files, another command's output) is refused, untouched.
    """
    out = check_out_path(path, option)
    command = _COMMAND.get() if command is None else command
    label = _label(option, os.fspath(path))
    if not out.is_dir():
        return out
    cwd = Path.cwd()
    if out == cwd or out in cwd.parents:
        raise InputError(
            f"{label}: is the current folder or holds it; expected a folder of "
            "its own for the output"
        )
    written_by = marker_command(out)
    if written_by == command:
        return out
    if written_by is not None:
        raise InputError(
            f"{label}: holds the output of trimule {written_by}, not of trimule "
            f"{command}; choose another folder"
        )
    try:
        entries = sorted(e.name for e in os.scandir(out))
    except OSError as exc:
        raise InputError(f"{label}: cannot list the folder: {exc.strerror or exc}") from None
    if entries:
        shown = ", ".join(entries[:3]) + (", ..." if len(entries) > 3 else "")
        raise InputError(
            f"{label}: exists and holds files that trimule did not write ({shown}); "
            "choose a new or empty folder (it is left as it is)"
        )
    return out


def check_out_file(path: str | os.PathLike[str], option: str) -> Path:
    """``path`` as a file a command can write at its end, checked before any work."""
    text = os.fspath(path)
    out = check_out_path(path, option, folder=False)
    if out.is_dir():
        raise InputError(f"{_label(option, text)}: is a folder; expected a file name")
    if out.exists() and not os.access(out, os.W_OK):
        raise InputError(f"{_label(option, text)}: exists and is not writable")
    return out


# ----------------------------------------------------------------------------- the lock


def _holder(fd: int) -> str:
    try:
        pid = int(os.pread(fd, 32, 0).split()[0])
    except (OSError, ValueError, IndexError):
        return "another trimule process"
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
        cmd = raw.replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        cmd = ""
    return f"process {pid}" + (f" ({cmd.strip()[:120]})" if cmd.strip() else "")


@contextmanager
def output_lock(out: Path, option: str = "--out") -> Iterator[None]:
    """Hold ``out``'s lock file for the block; refuse at once if another process holds it.

    The lock is an ``flock`` on ``.NAME.lock`` beside ``out`` (the kernel drops it when its
    holder dies, kill -9 included); the file is removed on release.

    Raises:
        InputError: another process writes into ``out`` (named with its PID and command).
    """
    lock_path = out.parent / _lock_name(out.name)
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        except OSError as exc:
            raise InputError(
                f"{option} {str(out)!r}: cannot create its lock file {lock_path}: "
                f"{exc.strerror or exc}"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise InputError(
                f"{option} {str(out)!r}: in use by {holder}; wait for it to "
                "finish or choose another folder"
            ) from None
        # The file may have been removed (and another one locked) between open and flock.
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(lock_path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        try:
            os.unlink(lock_path)
        except OSError:
            pass
        os.close(fd)


def _leftovers(out: Path, kind: str) -> list[Path]:
    prefix = f".{out.name}-{kind}-"
    try:
        return sorted(
            p
            for p in out.parent.iterdir()
            if p.name.startswith(prefix) and p.is_dir() and not p.is_symlink()
        )
    except OSError:
        return []


def recover(out: Path) -> None:
    """Undo what a killed writer of ``out`` left (call it holding the lock).

    An old output set aside while ``out`` is missing (a kill between the two renames) is put
    back; every other partial and old folder of ``out`` is removed.
    """
    olds = _leftovers(out, "old")
    if olds and not os.path.lexists(out):
        newest = max(olds, key=lambda p: p.stat().st_mtime_ns)
        os.rename(newest, out)
        olds.remove(newest)
    for p in [*olds, *_leftovers(out, "partial")]:
        shutil.rmtree(p, ignore_errors=True)


# ----------------------------------------------------------------------------- staging


def make_parents(folder: Path, option: str, out: Path) -> list[Path]:
    """Create ``folder`` and its missing ancestors; returns those created, outermost first."""
    missing = []
    p = folder
    while not os.path.lexists(p):
        missing.append(p)
        p = p.parent
    created: list[Path] = []
    for p in reversed(missing):
        try:
            os.mkdir(p)
        except OSError as exc:
            remove_empty(created)
            raise InputError(
                f"{option} {str(out)!r}: cannot create {p}: {exc.strerror or exc}"
            ) from None
        created.append(p)
    return created


def remove_empty(folders: list[Path]) -> None:
    """Remove ``folders`` (as :func:`make_parents` returned them) innermost first, while empty."""
    for p in reversed(folders):
        try:
            p.rmdir()
        except OSError:
            break


def _swap_in(tmp: Path, out: Path) -> None:
    """Put ``tmp`` in ``out``'s place: the old output aside, the new one in, the old removed."""
    old = None
    if os.path.lexists(out):
        old = out.parent / _old_name(out.name, os.getpid(), secrets.token_hex(TOKEN_BYTES))
        os.rename(out, old)
    try:
        os.rename(tmp, out)
    except BaseException:
        if old is not None:
            os.rename(old, out)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


@contextmanager
def staged_output(
    out_dir: str | os.PathLike[str], command: str | None = None, option: str = "--out"
) -> Iterator[Path]:
    """Yield a fresh folder to write everything into; on success it replaces ``out_dir`` whole.

    Args:
        out_dir: the output folder; missing, empty, or an earlier output of ``command``.
        command: the command whose output this is (its marker; default: the one set by
            :func:`output_command`).
        option: the option that named the folder, for messages.

    On success the old output is set aside, the new folder renamed into place, and the old
    removed (:func:`_swap_in`). On any failure, SIGINT, SIGTERM and SIGHUP included, the new
    folder (and any parent folder created for it) is removed and ``out_dir`` is left as it
    was.

    Raises:
        InputError: ``out_dir`` cannot be an output (:func:`check_out_dir`), or another
            process writes into it (:func:`output_lock`); before the block runs.
    """
    command = _COMMAND.get() if command is None else command
    out = check_out_dir(out_dir, command, option)
    created = make_parents(out.parent, option, out)
    tmp: Path | None = None
    try:
        with output_lock(out, option), signals_raise():
            recover(out)
            check_out_dir(out, command, option)  # what recover() put back, or another writer's
            tmp = out.parent / _partial_name(out.name, os.getpid(), secrets.token_hex(TOKEN_BYTES))
            try:
                os.mkdir(tmp)
            except OSError as exc:
                tmp = None
                raise InputError(
                    f"{option} {str(out)!r}: cannot create a folder beside it: "
                    f"{exc.strerror or exc}"
                ) from None
            (tmp / MARKER).write_text(json.dumps({"command": command}) + "\n")
            yield tmp
            with signals_blocked():
                _swap_in(tmp, out)
            tmp = None
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        if not os.path.lexists(out):
            remove_empty(created)
        raise


# ----------------------------------------------------------------------------- writers


def json_text(obj: Any) -> str:
    """``obj`` as indented JSON with NaN written as null (strict JSON, no NaN literals)."""
    return json.dumps(nan_to_none(obj), indent=2, allow_nan=False) + "\n"


def write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON (NaN written as null)."""
    path.write_text(json.dumps(nan_to_none(obj), indent=2) + "\n")


def nan_to_none(obj: Any) -> Any:
    """A copy of nested dicts/lists/tuples with every float NaN replaced by None."""
    if isinstance(obj, float) and obj != obj:
        return None
    if isinstance(obj, dict):
        return {k: nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [nan_to_none(v) for v in obj]
    return obj


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and one rename: all or nothing."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def save_npz(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``arrays`` to the ``.npz`` file ``path``, one entry per key, deflated.

    Lossless (zip's deflate, ``np.savez_compressed``): ``np.load`` gives back every array
    bit for bit. Floating-point traces deflate by about 15 %; a zero array (``tool_force``
    outside ``cut``) to almost nothing.
    """
    # numpy's stubs type **kwds as if a key could be allow_pickle: pass them as one mapping.
    np.savez_compressed(path, **dict(arrays))  # type: ignore[arg-type]


BUNDLED = ("controllers", "drives", "studies", "paths", "models")
"""The repository's folders the wheel bundles (pyproject.toml's force-include; ``controllers``
is ``trimule_mj/gains`` in the wheel, the others keep their names)."""


def relative_to(path: str | os.PathLike[str], folder: str | os.PathLike[str]) -> str:
    """``path`` as a report inside ``folder`` names it, so that a copy of the report names no
    machine's absolute paths: a file the package bundles by its place in the repository
    (``controllers/pid.toml (bundled)``; in an installed wheel ``trimule_mj/gains/pid.toml
    (bundled)``), any other file relative to ``folder`` (POSIX separators). A ``path`` given in
    words after its file name (``"FILE.toml with overrides [...]"``) keeps the words; one that
    is no absolute file name is returned as it is."""
    text = os.fspath(path)
    head, sep, rest = text.partition(" ")
    if not os.path.isabs(head):
        return text
    file = Path(os.path.abspath(head))
    package = Path(__file__).resolve().parent
    repo = package.parents[1]
    folders = [repo / name for name in BUNDLED] if (repo / "pyproject.toml").is_file() else []
    folders += [package / ("gains" if name == "controllers" else name) for name in BUNDLED]
    for bundled in folders:
        if file.is_relative_to(bundled):
            return file.relative_to(bundled.parent).as_posix() + " (bundled)" + sep + rest
    return Path(os.path.relpath(file, os.path.abspath(folder))).as_posix() + sep + rest
