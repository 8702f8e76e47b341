"""Fixtures of the live tests: an OSC receiver on 127.0.0.1 (the Fox model is the session's
``fox_model_path`` of tests/conftest.py)."""

from __future__ import annotations

import socket
import threading
import time

import pytest


class OscReceiver:
    """Collects every datagram on a port bound to 0 on 127.0.0.1, decoded by python-osc (an
    independent decoder): ``bundles`` is a list of lists of (address, params)."""

    def __init__(self):
        from pythonosc.osc_packet import OscPacket

        self._packet = OscPacket
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.bundles: list[list[tuple[str, list]]] = []
        self.errors = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            try:
                pkt = self._packet(data)
            except Exception:
                self.errors += 1
                continue
            self.bundles.append([(m.message.address, list(m.message.params)) for m in pkt.messages])

    def wait_for(self, n: int, timeout_s: float = 5.0) -> None:
        end = time.monotonic() + timeout_s
        while len(self.bundles) < n and time.monotonic() < end:
            time.sleep(0.01)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=1.0)
        self.sock.close()


@pytest.fixture
def osc_receiver():
    r = OscReceiver()
    yield r
    r.close()
