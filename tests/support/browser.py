"""Rerun's web viewer in headless Chromium: serve a recording, load it, screenshot, console.

:func:`view_in_chromium` starts ``rerun --web-viewer`` on 127.0.0.1 (free ports) for an .rrd,
starts Chromium headless with WebGL on SwiftShader (software rendering) and the DevTools
protocol on a free port, opens the viewer's page, waits for it to draw, and returns the
screenshot (PNG bytes) with every console message and log entry the page produced.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from support.cdp import CDPError, DevTools

CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
WINDOW = (1600, 1000)
"""Browser viewport (CSS px) of the screenshot."""


def find_chromium() -> str | None:
    """The path of a Chromium (or Chrome) executable, or None."""
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_http(url: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while True:
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


@contextmanager
def _process(cmd: list[str], **kwargs: object) -> Iterator[subprocess.Popen[bytes]]:
    """``cmd`` in a session of its own, ended with every process it started.

    The ``rerun`` entry point is a Python script that starts the viewer binary as a child:
    ending the script alone leaves the binary serving (and spinning) after the test.
    """
    proc = subprocess.Popen(cmd, start_new_session=True, **kwargs)  # type: ignore[call-overload]
    try:
        yield proc
    finally:
        _signal_group(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            _signal_group(proc.pid, signal.SIGKILL)
            proc.wait()
        # The group outlives its leader while a child is in it (its id is not reused then).
        deadline = time.monotonic() + 5.0
        while _signal_group(proc.pid, 0) and time.monotonic() < deadline:
            time.sleep(0.1)
        _signal_group(proc.pid, signal.SIGKILL)


def _signal_group(pgid: int, sig: int) -> bool:
    """Send ``sig`` to the process group; whether it still had a process."""
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        return False
    return True


@dataclass
class BrowserView:
    """What the page showed: the screenshot and what its console said."""

    png: bytes
    console: list[tuple[str, str]]
    """(level, text) of every console API call and log entry, in order."""


def view_in_chromium(
    rrd: Path,
    rerun_cmd: list[str],
    chromium: str,
    ready: Callable[[bytes], bool],
    timeout_s: float = 90.0,
    poll_s: float = 3.0,
) -> BrowserView:
    """Serve ``rrd`` with Rerun's web viewer on 127.0.0.1 and screenshot it in Chromium.

    Screenshots are taken every ``poll_s`` (s) until ``ready(png)`` holds or ``timeout_s``
    (s) have passed; the last one is returned (software rendering on a busy machine takes
    from seconds to a minute to draw).

    Args:
        rrd: the recording.
        rerun_cmd: the command that runs the ``rerun`` CLI.
        chromium: the Chromium executable.
        ready: whether a screenshot (PNG bytes) shows what the caller waits for.
    """
    grpc, web, devtools = free_port(), free_port(), free_port()
    serve = [
        *rerun_cmd,
        "--web-viewer",
        "--bind",
        "127.0.0.1",
        "--port",
        str(grpc),
        "--web-viewer-port",
        str(web),
        "--renderer",
        "webgl",
        str(rrd),
    ]
    env = dict(os.environ, BROWSER="true")  # rerun must not open a browser of its own
    with (
        tempfile.TemporaryDirectory(prefix="trimule-chromium-") as profile,
        _process(serve, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL),
    ):
        _wait_http(f"http://127.0.0.1:{web}/", 30)
        browser = [
            chromium,
            "--headless",
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--ignore-gpu-blocklist",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-default-apps",
            "--mute-audio",
            f"--user-data-dir={profile}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
            f"--remote-debugging-port={devtools}",
            "--remote-allow-origins=*",
            "about:blank",
        ]
        with _process(browser, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL):
            _wait_http(f"http://127.0.0.1:{devtools}/json/version", 30)
            with urllib.request.urlopen(f"http://127.0.0.1:{devtools}/json/list") as r:
                targets = json.load(r)
            page = next(t for t in targets if t.get("type") == "page")
            cdp = DevTools(page["webSocketDebuggerUrl"])
            try:
                cdp.call("Runtime.enable")
                cdp.call("Log.enable")
                cdp.call("Page.enable")
                cdp.call(
                    "Emulation.setDeviceMetricsOverride",
                    width=WINDOW[0],
                    height=WINDOW[1],
                    deviceScaleFactor=1,
                    mobile=False,
                )
                source = quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
                cdp.call(
                    "Page.navigate", url=f"http://127.0.0.1:{web}/?url={source}&renderer=webgl"
                )
                deadline = time.monotonic() + timeout_s
                png = b""
                while True:
                    cdp.pump(poll_s)
                    try:
                        shot = cdp.call("Page.captureScreenshot", timeout=90, format="png")
                    except CDPError:
                        # While the page commits its navigation (a new renderer) it is not
                        # attached: try again at the next poll.
                        if time.monotonic() > deadline:
                            raise
                        continue
                    png = base64.b64decode(shot["data"])
                    if ready(png) or time.monotonic() > deadline:
                        break
                cdp.pump(1.0)  # the console messages of the last frames
            finally:
                cdp.close()
    console = []
    for event in cdp.events:
        params = event.get("params", {})
        if event["method"] == "Runtime.consoleAPICalled":
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"])
            console.append((params.get("type", ""), text))
        elif event["method"] == "Log.entryAdded":
            entry = params["entry"]
            console.append((entry.get("level", ""), entry.get("text", "")))
        elif event["method"] == "Runtime.exceptionThrown":
            details = params.get("exceptionDetails", {})
            console.append(("exception", str(details.get("exception", details.get("text")))))
    return BrowserView(png, console)
