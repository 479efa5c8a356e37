"""Hostile ``--scheduler`` addresses: another scheme, a closed port, a socket that never
answers and an HTTP server are each refused in one line, exit 2, within the README's 5 s
(an HTTP server used to make dask read ``HTTP/1.1`` as a frame length; ucx and tls gave
tracebacks; a silent socket hung)."""

from __future__ import annotations

import http.server
import socket
import threading
import time

import pytest

from .support import SHORT, refused

pytest.importorskip("distributed", reason="dask.distributed is a test dependency")

LIMIT_S = 5.0


def sweep(tmp_path, address: str) -> tuple[str, float]:
    """Refusal line and elapsed time of a tiny dask sweep pointed at ``address``."""
    started = time.monotonic()
    line = refused(
        "sweep-stiffness",
        *SHORT,
        "--set",
        "materials=[1]",
        "--substrate",
        "pomc",
        "--backend",
        "dask",
        "--scheduler",
        address,
        "--out",
        str(tmp_path / "out"),
    )
    return line, time.monotonic() - started


@pytest.fixture
def listening():
    """A loopback socket that accepts connections and never sends a byte."""
    server = socket.create_server(("127.0.0.1", 0))
    accepted: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except TimeoutError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for conn in accepted:
        conn.close()
    server.close()


@pytest.fixture
def http_server():
    """An HTTP server on loopback (it answers a dask handshake with ``400 Bad Request``)."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server.server_address[1]
    server.shutdown()
    server.server_close()
    thread.join()


@pytest.mark.parametrize(
    "address",
    [
        "ucx://127.0.0.1:8786",
        "tls://127.0.0.1:8786",
        "inproc://127.0.0.1/1/2",
        "ws://127.0.0.1:8786",
        "127.0.0.1",
        "tcp://127.0.0.1:0",
        "tcp://127.0.0.1:99999",
        "tcp://:8786",
        "tcp://host name:8786",
    ],
)
def test_unsupported_address_is_refused(tmp_path, address):
    line, elapsed = sweep(tmp_path, address)
    assert repr(address) in line and "tcp://HOST:PORT" in line, line
    assert elapsed < LIMIT_S
    assert not (tmp_path / "out").exists()  # refused before any work


def closed_port() -> int:
    with socket.create_server(("127.0.0.1", 0)) as s:
        return s.getsockname()[1]


def test_closed_port_is_refused(tmp_path):
    address = f"tcp://127.0.0.1:{closed_port()}"
    line, elapsed = sweep(tmp_path, address)
    assert f"cannot reach the dask scheduler {address}" in line, line
    assert elapsed < LIMIT_S


def test_silent_socket_is_refused_in_time(tmp_path, listening):
    address = f"127.0.0.1:{listening}"  # bare host:port means tcp
    line, elapsed = sweep(tmp_path, address)
    assert f"cannot reach the dask scheduler {address}" in line and "handshake" in line, line
    assert elapsed < LIMIT_S


def test_http_server_is_refused_in_time(tmp_path, http_server):
    address = f"tcp://127.0.0.1:{http_server}"
    line, elapsed = sweep(tmp_path, address)
    assert f"cannot reach the dask scheduler {address}" in line, line
    assert elapsed < LIMIT_S
