"""Output folders: checked up front, replaced whole, one writer at a time, nothing left beside."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from trimule_mj import outputs
from trimule_mj.errors import InputError
from trimule_mj.outputs import (
    MARKER,
    check_out_dir,
    check_out_file,
    marker_command,
    output_lock,
    save_npz,
    staged_output,
)

SRC = Path(__file__).resolve().parents[1] / "src"


def _write(out: Path | str, text: str, command: str = "test") -> None:
    with staged_output(out, command) as tmp:
        (tmp / "a.txt").write_text(text)
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b.txt").write_text(text)


def _beside(folder: Path) -> list[str]:
    """Entries next to ``folder`` other than it: what staging may have left."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name != folder.name)


def test_a_new_output_appears_whole_with_its_marker_and_normal_modes(tmp_path: Path) -> None:
    out = tmp_path / "deep" / "out"
    old_umask = os.umask(0o022)
    try:
        _write(out, "one")
    finally:
        os.umask(old_umask)
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "a.txt", "sub"]
    assert marker_command(out) == "test"
    assert out.stat().st_mode & 0o777 == 0o755
    assert _beside(out) == []


def test_an_earlier_output_of_the_same_command_is_replaced_whole(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _write(out, "one")
    (out / "stale.txt").write_text("from the first run only")
    _write(out, "two")
    assert (out / "a.txt").read_text() == "two" and not (out / "stale.txt").exists()
    assert _beside(out) == []


def test_a_failure_leaves_the_earlier_output_and_nothing_beside(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _write(out, "one")
    with pytest.raises(RuntimeError, match="boom"):
        with staged_output(out, "test") as tmp:
            (tmp / "a.txt").write_text("two")
            raise RuntimeError("boom")
    assert (out / "a.txt").read_text() == "one" and _beside(out) == []
    new = tmp_path / "p" / "q" / "new"
    with pytest.raises(RuntimeError):
        with staged_output(new, "test"):
            raise RuntimeError("boom")
    assert not (tmp_path / "p").exists()  # the parents made for it went too


def test_a_failed_swap_puts_the_old_output_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    _write(out, "one")
    real = os.rename
    calls = []

    def rename(src: os.PathLike[str], dst: os.PathLike[str]) -> None:
        calls.append((Path(src).name, Path(dst).name))
        if len(calls) == 2:  # old output aside, now the new one into place: fail there
            raise OSError(5, "Input/output error")
        real(src, dst)

    monkeypatch.setattr(outputs.os, "rename", rename)
    with pytest.raises(OSError, match="Input/output"):
        _write(out, "two")
    assert calls[0][0] == "out" and calls[1][1] == "out"
    assert (out / "a.txt").read_text() == "one" and (out / "sub" / "b.txt").read_text() == "one"
    assert _beside(out) == []


KILLED_WRITER = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    from trimule_mj import outputs
    out, kill_at = Path(sys.argv[1]), int(sys.argv[2])
    real, calls = os.rename, []
    def rename(src, dst):
        calls.append(1)
        if len(calls) == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        real(src, dst)
    outputs.os.rename = rename
    with outputs.staged_output(out, "test") as tmp:
        (tmp / "a.txt").write_text("two")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b.txt").write_text("two")
""")


@pytest.mark.parametrize("kill_at", [1, 2])
def test_a_kill_between_the_renames_never_shows_a_mix(tmp_path: Path, kill_at: int) -> None:
    out = tmp_path / "out"
    _write(out, "one")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.run(
        [sys.executable, "-c", KILLED_WRITER, str(out), str(kill_at)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    if out.exists():  # whichever output is there is one run's, whole
        texts = {(out / "a.txt").read_text(), (out / "sub" / "b.txt").read_text()}
        assert texts == {"one"}
    assert _beside(out)  # the killed run's leftovers: a partial (and old) folder, a lock
    _write(out, "three")  # the next run puts things right and removes them
    assert (out / "a.txt").read_text() == "three" and _beside(out) == []


def test_a_kill_between_the_renames_and_a_look_before_the_next_run(tmp_path: Path) -> None:
    out = tmp_path / "out"
    _write(out, "one")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    subprocess.run([sys.executable, "-c", KILLED_WRITER, str(out), "2"], env=env, timeout=60)
    assert not out.exists()  # the kill came with the old output aside: a reader sees none
    with output_lock(out):  # what the next writer does first
        outputs.recover(out)
    assert (out / "a.txt").read_text() == "one" and _beside(out) == []


@pytest.mark.parametrize("content", ["user", "other", "cwd"])
def test_a_folder_trimule_did_not_write_is_refused_untouched(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, content: str
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    if content == "user":
        (out / "thesis.tex").write_text("mine")
        match = "holds files that trimule did not write"
    elif content == "other":
        (out / MARKER).write_text(json.dumps({"command": "study"}))
        match = "holds the output of trimule study, not of trimule test"
    else:
        monkeypatch.chdir(out)
        match = "is the current folder"
    before = sorted(out.iterdir())
    with pytest.raises(InputError, match=match):
        _write(out if content != "cwd" else Path("."), "x")
    assert sorted(out.iterdir()) == before and _beside(out) == []


def test_an_empty_folder_is_taken(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    _write(out, "one")
    assert (out / "a.txt").read_text() == "one"


@pytest.mark.parametrize(
    ("make", "value", "match"),
    [
        (None, "", "expected a folder name"),
        ("file", "afile", "exists and is not a folder"),
        ("file", "afile/sub", "afile is a file, not a folder"),
        (None, "x" * 240, "leave room for the temporary names"),
        (None, "x" * 300 + "/y", "more than the filesystem's"),
        (None, "/proc/trimule-out", "kernel interface"),
        (None, "/sys/trimule-out", "kernel interface"),
        (None, "/dev/null", "kernel interface"),
        ("proclink", "plink/out", "/proc is a kernel interface"),
        ("link", "alink", "is a symbolic link"),
    ],
)
def test_bad_output_paths_are_refused_before_anything(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, make: str | None, value: str, match: str
) -> None:
    monkeypatch.chdir(tmp_path)
    if make == "file":
        (tmp_path / "afile").write_text("keep")
    if make == "link":
        (tmp_path / "real").mkdir()
        (tmp_path / "alink").symlink_to(tmp_path / "real")
    if make == "proclink":  # a kernel interface reached through a link is one too
        (tmp_path / "plink").symlink_to("/proc")
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(InputError, match=match) as info:
        check_out_dir(value, "test")
    assert str(info.value).startswith(f"--out {value!r}")
    with pytest.raises(InputError, match=match):
        _write(value, "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.skipif(not Path("/dev/shm").is_dir(), reason="no /dev/shm")
def test_shared_memory_is_the_one_place_under_dev_taken(tmp_path: Path) -> None:
    out = Path("/dev/shm") / f"trimule-test-{os.getpid()}" / "out"
    assert check_out_dir(out, "test") == out
    try:
        _write(out, "one")
        assert (out / "a.txt").read_text() == "one" and _beside(out) == []
    finally:
        shutil.rmtree(out.parent, ignore_errors=True)
    with pytest.raises(InputError, match="/dev is a kernel interface"):
        check_out_dir("/dev/shmx/out", "test")


def test_an_unwritable_place_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Root may write anywhere: stand in for a folder without write permission.
    monkeypatch.setattr(outputs.os, "access", lambda path, mode: False)
    with pytest.raises(InputError, match=rf"cannot create folders in {tmp_path} \(permission"):
        check_out_dir(tmp_path / "out", "test")
    assert list(tmp_path.iterdir()) == []


def test_a_json_file_option_is_checked(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="--json .*is a folder"):
        check_out_file(tmp_path, "--json")
    with pytest.raises(InputError, match="--json .*is a kernel interface"):
        check_out_file("/proc/bench.json", "--json")
    assert check_out_file(tmp_path / "b.json", "--json") == tmp_path / "b.json"
    (tmp_path / "b.json").write_text("{}")  # an earlier result: replaced, not refused
    assert check_out_file(tmp_path / "b.json", "--json") == tmp_path / "b.json"


def test_a_second_writer_is_refused_at_once_naming_the_first(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with staged_output(out, "test") as tmp:
        (tmp / "a.txt").write_text("first")
        with pytest.raises(InputError, match=rf"in use by process {os.getpid()}"):
            _write(out, "second")
    assert (out / "a.txt").read_text() == "first" and _beside(out) == []


def test_a_lock_of_a_killed_holder_is_free(tmp_path: Path) -> None:
    out = tmp_path / "out"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; "
            "from trimule_mj.outputs import output_lock\n"
            "with output_lock(Path(sys.argv[1])):\n print('held', flush=True); time.sleep(60)",
            str(out),
        ],
        env={**os.environ, "PYTHONPATH": str(SRC)},
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match=rf"in use by process {holder.pid} \(.*python"):
            with output_lock(out):
                pass
    finally:
        holder.kill()
        holder.wait()
    with output_lock(out):  # the kernel dropped the killed holder's flock
        pass
    assert _beside(out) == [] and not out.exists()


def test_sigterm_inside_the_block_removes_the_partial_folder(tmp_path: Path) -> None:
    out = tmp_path / "out"
    code = (
        "import os, signal, sys\nfrom pathlib import Path\nfrom trimule_mj import outputs\n"
        "with outputs.staged_output(Path(sys.argv[1]), 'test') as tmp:\n"
        "    (tmp / 'a.txt').write_text('x')\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    signal.pause()\n"
    )
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    proc = subprocess.run(
        [sys.executable, "-c", code, str(out)], timeout=60, env=env, capture_output=True
    )
    assert proc.returncode == 128 + signal.SIGTERM and b"Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_report_names_files_relative_to_its_folder_and_bundled_ones_by_name(tmp_path) -> None:
    from trimule_mj.control import bundled_gains_path
    from trimule_mj.outputs import relative_to

    mine = tmp_path / "gains" / "msmc.toml"
    report = tmp_path / "out" / "reproduce"
    assert relative_to(mine, report) == "../../gains/msmc.toml"
    assert relative_to(f"{mine} with overrides ['C']", report) == (
        "../../gains/msmc.toml with overrides ['C']"
    )
    assert relative_to(bundled_gains_path("pid"), report) == "controllers/pid.toml (bundled)"
    assert relative_to("drive servo", report) == "drive servo"  # no file name: as it is
    # A file of the clone outside the bundled folders is the user's: relative, not "bundled".
    repo = bundled_gains_path("pid").parents[1]
    assert relative_to(repo / "out" / "g" / "msmc.toml", repo / "out" / "reproduce") == (
        "../g/msmc.toml"
    )


def test_an_npz_is_deflated_and_gives_back_every_bit(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    arrays = {
        "t": np.arange(2000) * 1e-3,
        "theta": rng.standard_normal((2000, 5)),
        "tool_force": np.zeros((2000, 3)),
        "settling": rng.random(2000) < 0.25,
        "odd": np.array([np.nan, -0.0, np.inf, 5e-324, -np.inf]),
    }
    save_npz(tmp_path / "a.npz", arrays)
    with zipfile.ZipFile(tmp_path / "a.npz") as z:
        infos = {i.filename: i for i in z.infolist()}
    assert sorted(infos) == sorted(f"{k}.npy" for k in arrays)
    assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in infos.values())
    assert infos["tool_force.npy"].compress_size < infos["tool_force.npy"].file_size / 100
    with np.load(tmp_path / "a.npz") as back:
        for k, v in arrays.items():
            assert back[k].dtype == v.dtype and back[k].shape == v.shape, k
            assert back[k].tobytes() == v.tobytes(), k  # bit for bit: NaN, -0.0, subnormals
