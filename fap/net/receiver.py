"""Receiving a live session: frames as they arrive, whatever the network does.

A datagram over :data:`~fap.net.wire.MAX_DATAGRAM` bytes, a datagram that is not ours, or bytes that
do not decode are dropped and counted; the receiver then waits for the next I-plane (a lost datagram
costs at most the frames up to it; a late joiner starts there). Waiting is bounded: every read has a
timeout, and ``idle`` seconds without data end the session.
"""

from __future__ import annotations

import socket
import time
import warnings
from collections.abc import Iterator

from ..errors import FapError, FapWarning
from ..fba.tables import PLANE_START_CODES
from ..frame import Frame
from ..words import count
from .datagrams import DatagramDecoder, ReceiverStats
from .others import XFACE_CONNECTION_OK, XFACE_END, VrengReader, xface_messages, xface_upload
from .urls import Endpoint, bound_socket
from .wire import MAX_DATAGRAM, MAX_PREAMBLE, parse_datagram

__all__ = ["Receiver", "ReceiverStats"]

#: Seconds a connecting receiver keeps trying to reach a sender that is not listening yet.
CONNECT_WAIT = 15.0

#: The largest Xface task taken (a whole .fap text: 10 minutes of all 68 FAPs at 30 fps is ~10 MB).
MAX_TASK = 64 << 20


class Receiver:
    """Iterate for frames. ``conformation`` holds the performer's once it has arrived."""

    def __init__(
        self,
        endpoint: Endpoint,
        *,
        idle: float | None = None,
        max_frames: int | None = None,
        xface: bool = False,
    ) -> None:
        if xface and not (endpoint.scheme == "tcp" and endpoint.listen):
            raise FapError(f"{endpoint}: an Xface player listens on TCP: give tcp://:PORT (Xface's is 50011)")
        self.endpoint = endpoint
        self.xface = xface
        self.idle = idle
        self.max_frames = max_frames
        self.stats = ReceiverStats()
        # the one decoder of live planes (fap.net.datagrams), with its conformation and frame rate
        self._live = DatagramDecoder(self.stats)
        self._vreng_reader: VrengReader | None = None
        self._sock = None
        self.ended = False
        if endpoint.scheme == "udp":
            self._sock = bound_socket(endpoint)
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        elif endpoint.listen:
            self._listener = bound_socket(endpoint, backlog=1)
        self._sock_timeout = 0.2

    @property
    def conformation(self):
        return self._live.conformation

    @property
    def fps(self) -> float:
        return self._live.fps

    @fps.setter
    def fps(self, value: float) -> None:
        self._live.fps = value

    def _decode(self, data: bytes) -> list[Frame]:
        frames = self._live.decode(data)
        self.ended = self.ended or self._live.ended
        return frames

    # ---------------------------------------------------------------------------------------- reading

    def __iter__(self) -> Iterator[Frame]:
        try:
            if self.endpoint.scheme == "udp":
                yield from self._udp()
            elif self.xface:
                yield from self._xface()
            else:
                yield from self._tcp()
        finally:
            self.close()

    def _counted(self, frames: list[Frame]) -> Iterator[Frame]:
        for f in frames:
            self.stats.frames += 1
            yield f
            if self.max_frames is not None and self.stats.frames >= self.max_frames:
                self.ended = True
                return

    def _udp(self) -> Iterator[Frame]:
        sock = self._sock
        sock.settimeout(self._sock_timeout)
        last = time.monotonic()
        started = False
        while not self.ended:
            try:
                data = sock.recv(MAX_DATAGRAM + 1)
            except TimeoutError:
                # ``idle`` counts from the last datagram, once the session has begun
                if self.idle is not None and started and time.monotonic() - last > self.idle:
                    return
                continue
            started = True
            last = time.monotonic()
            self.stats.datagrams += 1
            if len(data) <= MAX_DATAGRAM and parse_datagram(data) is None and VrengReader.looks_like(data):
                yield from self._vreng(data)
                continue
            frames = self._live.feed(data)  # sequence numbers, conformation, planes
            self.ended = self.ended or self._live.ended
            yield from self._counted(frames)

    def _vreng(self, data: bytes) -> Iterator[Frame]:
        """A VREng datagram (a header, a frame, or the end of the session)."""
        if self._vreng_reader is None:
            self._vreng_reader = VrengReader()
        reader = self._vreng_reader
        try:
            frame = reader.feed(data)
        except FapError as err:
            self.stats.dropped += 1
            self.stats.fault = str(err)
            return
        self.ended = reader.ended
        if reader.fps:
            self.fps = reader.fps
        if frame is not None:
            frame.time = frame.index / self.fps
            yield from self._counted([frame])

    def _tcp(self) -> Iterator[Frame]:
        if self.endpoint.listen:
            self._listener.settimeout(self.idle if self.idle is not None else None)
            try:
                self._sock, _ = self._listener.accept()
            except TimeoutError:
                return
        else:
            self._sock = self._connect()
        sock = self._sock
        sock.settimeout(self._sock_timeout)
        buffer = b""
        head_done = False
        scanning = False  # after undecodable bytes: looking for the next plane start code
        self._live.start()
        for data in self._received(sock):
            if not data:
                yield from self._counted(self._live.close())
                return
            if not head_done:
                buffer += data
                if buffer.startswith(b"FDP "):
                    newline = buffer.find(b"\n")
                    if newline < 0:
                        if len(buffer) > 32:
                            self.stats.dropped += 1
                            return
                        continue
                    try:
                        size = int(buffer[4:newline])
                    except ValueError:
                        size = MAX_PREAMBLE + 1
                    if size > MAX_PREAMBLE:
                        self.stats.dropped += 1
                        return
                    if len(buffer) < newline + 1 + size:
                        continue
                    self._live.take_fdp(buffer[newline + 1 : newline + 1 + size])
                    buffer = buffer[newline + 1 + size :]
                data, buffer, head_done = buffer, b"", True
            if scanning:
                buffer += data
                found = [i for i in (buffer.find(c.to_bytes(4, "big")) for c in PLANE_START_CODES) if i >= 0]
                if not found:
                    buffer = buffer[-3:]
                    continue
                at = min(found) + 4
                data, buffer, scanning = buffer[at:], b"", False
                self._live.fresh()
            frames = self._decode(data)
            if self._live.broken:  # a fault: find the next plane and resume at an I-plane there
                scanning = True
                self.stats.resyncs += 1
            yield from self._counted(frames)

    def _received(self, sock: socket.socket) -> Iterator[bytes]:
        """What a TCP connection brings, as it comes, ending with b"" when the peer closes; it stops
        quietly after ``idle`` seconds without data, on a socket error, or once the session has ended."""
        last = time.monotonic()
        while not self.ended:
            try:
                data = sock.recv(65536)
            except TimeoutError:
                if self.idle is not None and time.monotonic() - last > self.idle:
                    return
                continue
            except OSError:
                return
            last = time.monotonic()
            yield data
            if not data:
                return

    def _connect(self) -> socket.socket:
        """Connect to a listening sender, trying again for CONNECT_WAIT seconds: a receiver may well
        start before its sender (saying so once, as a warning, while it waits)."""
        deadline = time.monotonic() + CONNECT_WAIT
        said = False
        while True:
            try:
                return socket.create_connection((self.endpoint.host, self.endpoint.port), timeout=5.0)
            except OSError as err:
                if time.monotonic() > deadline:
                    raise FapError(
                        f"{self.endpoint}: cannot connect ({err.strerror or err}) after trying for"
                        f" {CONNECT_WAIT:g} s; is the sender listening?"
                    ) from None
                if not said:
                    warnings.warn(
                        FapWarning(
                            f"{self.endpoint}: nobody listens there yet ({err.strerror or err}); trying"
                            f" again for {CONNECT_WAIT:g} s"
                        ),
                        stacklevel=2,
                    )
                    said = True
                time.sleep(0.25)

    def describe(self) -> str:
        """What the receiver is waiting for, in words (for the line a command prints when ready)."""
        e = self.endpoint
        if e.scheme == "udp":
            return f"listening on udp://{e.bind_host}:{e.port} (FBA or VREng datagrams)"
        if self.xface:
            return f"listening as an Xface player on tcp://{e.bind_host}:{e.port}"
        if e.listen:
            return f"listening on tcp://{e.bind_host}:{e.port} for a sender to connect"
        return f"connecting to the sender at {e}"

    def summary(self) -> str:
        """The session's counts in the words of its transport."""
        s = self.stats
        if self.endpoint.scheme == "udp":
            return (
                f"{count(s.datagrams, 'datagram')}, {s.lost} lost, {s.dropped} dropped,"
                f" {count(s.waiting_for_intra, 'plane')} skipped waiting for an I-plane"
            )
        if self.xface:
            return f"{count(s.datagrams, 'task')}, {s.dropped} not understood"
        return f"{s.dropped} bad, {count(s.resyncs, 'resynchronisation')}"

    def _xface(self) -> Iterator[Frame]:
        """As an Xface player: greet the client, then play the sessions its UPLOAD_FAP tasks carry."""
        self._listener.settimeout(self.idle if self.idle is not None else None)
        try:
            self._sock, _ = self._listener.accept()
        except TimeoutError:
            return
        sock = self._sock
        sock.sendall(XFACE_CONNECTION_OK.encode() + XFACE_END)
        sock.settimeout(self._sock_timeout)
        buffer = bytearray()
        for data in self._received(sock):
            if data:
                buffer += data
                if len(buffer) > MAX_TASK:
                    self.stats.dropped += 1
                    self.stats.fault = f"an Xface message over {MAX_TASK} bytes"
                    return
            messages = list(xface_messages(buffer))
            if not data and buffer.strip():
                messages.append(bytes(buffer))  # the client closed right after an unterminated task
            for message in messages:
                self.stats.datagrams += 1
                try:
                    session = xface_upload(message)
                except FapError as err:
                    self.stats.dropped += 1
                    self.stats.fault = str(err)
                    continue
                if session is not None:
                    self.fps = session.fps
                    yield from self._counted(session.frames)
            if not data:
                return

    def close(self) -> None:
        for s in (self._sock, getattr(self, "_listener", None)):
            if s is not None:
                s.close()
