"""``udp://HOST:PORT``, ``tcp://HOST:PORT`` (connect), ``udp://:PORT`` / ``tcp://:PORT`` (listen)."""

from __future__ import annotations

import socket
from dataclasses import dataclass

from ..errors import FapError

#: Where a listener binds when the URL names no host: this machine only, unless told otherwise.
DEFAULT_BIND = "127.0.0.1"


@dataclass(frozen=True)
class Endpoint:
    scheme: str  # "udp" or "tcp"
    host: str  # "" for a listener with no host given
    port: int

    @property
    def listen(self) -> bool:
        return self.host == "" or self.host in ("0.0.0.0", "::")

    @property
    def bind_host(self) -> str:
        return self.host or DEFAULT_BIND

    def __str__(self) -> str:
        return f"{self.scheme}://{self.host}:{self.port}"


def is_url(text: str) -> bool:
    return text.startswith(("udp://", "tcp://"))


def parse_url(text: str) -> Endpoint:
    scheme, sep, rest = text.partition("://")
    if not sep or scheme not in ("udp", "tcp"):
        raise FapError(f"a network address is udp://HOST:PORT or tcp://HOST:PORT, got {text!r}")
    host, colon, port = rest.rpartition(":")
    if not colon or not port.isdigit() or not 0 < int(port) < 65536:
        raise FapError(
            f"{text}: give a port number 1..65535 (e.g. {scheme}://127.0.0.1:5000 or {scheme}://:5000)"
        )
    return Endpoint(scheme, host.strip("[]"), int(port))


def bound_socket(endpoint: Endpoint, backlog: int = 16) -> socket.socket:
    """A socket bound where ``endpoint`` says (listening, for TCP), or one clear error."""
    kind = socket.SOCK_DGRAM if endpoint.scheme == "udp" else socket.SOCK_STREAM
    sock = socket.socket(socket.AF_INET, kind)
    if kind == socket.SOCK_STREAM:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((endpoint.bind_host, endpoint.port))
    except OSError as err:
        sock.close()
        raise FapError(f"{endpoint}: cannot listen there ({err.strerror})") from None
    if kind == socket.SOCK_STREAM:
        sock.listen(backlog)
    return sock
