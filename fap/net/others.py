"""Other tools' wire forms: VREng's one-datagram frames and Xface's TCP task protocol."""

from __future__ import annotations

import socket
import time
from xml.sax.saxutils import escape

from ..errors import FapError
from ..formats.fap_text import write_fap_text
from ..frame import FapSequence, Frame
from .urls import Endpoint

XFACE_PORT = 50011


def vreng_datagram(frame: Frame, fps: float) -> bytes:
    """One frame as VREng's vaps server sends it: the mask line, a blank line, the value line."""
    text = write_fap_text(FapSequence([frame], fps=fps), dialect="vreng-2.0", keep_frame_numbers=True)
    lines = [line for line in text.splitlines() if line.strip()]
    mask, values = lines[-2], lines[-1]
    return f"{mask}\n\n{values}\n".encode("ascii")


class VrengSender:
    def __init__(self, endpoint: Endpoint, fps: float) -> None:
        if endpoint.scheme != "udp":
            raise FapError("VREng frames travel over UDP: give --to udp://HOST:PORT")
        self.target = (endpoint.host or "127.0.0.1", endpoint.port)
        self.fps = fps
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.sent = self.dropped = 0

    def send_frame(self, frame: Frame) -> None:
        try:
            self.sock.sendto(vreng_datagram(frame, self.fps), self.target)
            self.sent += 1
        except OSError:
            self.dropped += 1

    def close(self) -> None:
        self.sock.close()


def xface_task(fap_text: str, task_id: int = 1) -> bytes:
    """Xface's UPLOAD_FAP task: the whole .fap text as the task's one parameter."""
    head = f'<task name="UPLOAD_FAP" ownerId="mpeg4-fap" taskId="{task_id}">'
    return (head + f"<param>{escape(fap_text)}</param></task>\n").encode()


def push_to_xface(endpoint: Endpoint, sequence: FapSequence, timeout: float = 5.0) -> str:
    """Send a session to an Xface player; returns what it answered on connecting (its notify)."""
    if endpoint.scheme != "tcp":
        raise FapError(f"Xface listens on TCP (port {XFACE_PORT}): give --to tcp://HOST:PORT")
    try:
        sock = socket.create_connection((endpoint.host or "127.0.0.1", endpoint.port), timeout=timeout)
    except OSError as err:
        raise FapError(f"{endpoint}: cannot reach an Xface player there ({err.strerror or err})") from None
    with sock:
        sock.settimeout(0.5)
        greeting = b""
        deadline = time.monotonic() + 1.0
        while b"/>" not in greeting and time.monotonic() < deadline:  # <notify name="CONNECTION_OK" .../>
            try:
                part = sock.recv(4096)
            except TimeoutError:
                continue
            if not part:
                break
            greeting += part
        sock.settimeout(timeout)
        sock.sendall(xface_task(write_fap_text(sequence, dialect="xface")))
    return greeting.decode("utf-8", "replace")
