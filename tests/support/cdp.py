"""A small Chrome DevTools Protocol client (websocket over a plain socket), for browser tests.

Enough of RFC 6455 for DevTools on 127.0.0.1: a client handshake, masked text frames out,
unmasked (possibly fragmented) frames in, ping answered. Commands are sent with :meth:`call`;
events that arrive meanwhile are kept in :attr:`events`.
"""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import time
from typing import Any
from urllib.parse import urlparse


class CDPError(RuntimeError):
    """A DevTools command failed, or the connection did."""


class DevTools:
    """One DevTools websocket connection (a browser target's ``webSocketDebuggerUrl``)."""

    def __init__(self, ws_url: str, timeout: float = 30.0) -> None:
        url = urlparse(ws_url)
        self._sock = socket.create_connection((url.hostname, url.port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET {url.path} HTTP/1.1\r\nHost: {url.hostname}:{url.port}\r\n"
            "Upgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        self._sock.sendall(request.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self._sock.recv(4096)
            if not chunk:
                raise CDPError("DevTools closed the connection during the handshake")
            head += chunk
        status, _, self._buffer = head.partition(b"\r\n\r\n")
        if b" 101 " not in status.split(b"\r\n")[0]:
            raise CDPError(f"DevTools refused the websocket: {status[:200]!r}")
        self._next_id = 0
        self.events: list[dict[str, Any]] = []

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()

    def _frame(self) -> tuple[int, int, bytes]:
        """The next whole frame (fin, opcode, payload); nothing is consumed until it is whole."""
        while True:
            buf = self._buffer
            if len(buf) >= 2:
                n, start = buf[1] & 0x7F, 2
                if n == 126 and len(buf) >= 4:
                    (n,), start = struct.unpack(">H", buf[2:4]), 4
                elif n == 127 and len(buf) >= 10:
                    (n,), start = struct.unpack(">Q", buf[2:10]), 10
                if (buf[1] & 0x7F) < 126 or start > 2:
                    if len(buf) >= start + n:
                        self._buffer = buf[start + n :]
                        return buf[0] >> 7, buf[0] & 0x0F, buf[start : start + n]
            chunk = self._sock.recv(1 << 20)
            if not chunk:
                raise CDPError("DevTools closed the connection")
            self._buffer += chunk

    def _send_frame(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 1 << 16:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self._sock.sendall(head + mask + masked)

    def _recv_message(self) -> dict[str, Any]:
        parts: list[bytes] = []
        while True:
            fin, opcode, payload = self._frame()
            if opcode == 0x9:  # ping
                self._send_frame(0xA, payload)
                continue
            if opcode == 0x8:
                raise CDPError("DevTools closed the websocket")
            parts.append(payload)
            if fin:
                return json.loads(b"".join(parts))  # type: ignore[no-any-return]

    def call(self, method: str, timeout: float = 30.0, **params: Any) -> dict[str, Any]:
        """Send one command and return its result (events meanwhile go to :attr:`events`)."""
        self._next_id += 1
        msg_id = self._next_id
        self._send_frame(
            0x1, json.dumps({"id": msg_id, "method": method, "params": params}).encode()
        )
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            self._sock.settimeout(left)
            try:
                msg = self._recv_message()
            except TimeoutError:
                break
            finally:
                self._sock.settimeout(30.0)
            if msg.get("id") == msg_id:
                if "error" in msg:
                    raise CDPError(f"{method}: {msg['error']}")
                return msg.get("result", {})  # type: ignore[no-any-return]
            if "method" in msg:
                self.events.append(msg)
        raise CDPError(f"{method}: no answer in {timeout} s")

    def pump(self, seconds: float) -> None:
        """Collect events for ``seconds`` (s)."""
        deadline = time.monotonic() + seconds
        self._sock.settimeout(0.2)
        try:
            while time.monotonic() < deadline:
                try:
                    msg = self._recv_message()
                except TimeoutError:
                    continue
                if "method" in msg:
                    self.events.append(msg)
        finally:
            self._sock.settimeout(30.0)
