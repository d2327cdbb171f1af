"""Receiving a live session: frames as they arrive, whatever the network does.

A datagram over :data:`~fap.net.wire.MAX_DATAGRAM` bytes, a datagram that is not ours, or bytes that
do not decode are dropped and counted; the receiver then waits for the next I-plane (a lost datagram
costs at most the frames up to it; a late joiner starts there). Waiting is bounded: every read has a
timeout, and ``idle`` seconds without data end the session.

A session with a voice (``A`` and ``S`` datagrams, over UDP or, where the sender offered it, over TCP
as length-prefixed datagrams) has a :class:`~fap.net.playout.Playout`: its packets go to the jitter
buffer as they come, and each face is held until its instant on the voice's clock, so that faces and
voice leave the receiver together. A session without one yields each face the moment it is decoded,
as it always did.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
import warnings
from collections import deque
from collections.abc import Iterator

from ..errors import FapError, FapWarning
from ..fba.tables import PLANE_START_CODES
from ..frame import Frame
from ..words import count
from .datagrams import DatagramDecoder, ReceiverStats
from .opus import parse_description
from .others import XFACE_CONNECTION_OK, XFACE_END, VrengReader, xface_messages, xface_upload
from .playout import DEPTH, Playout
from .urls import Endpoint, bound_socket
from .wire import (
    AUDIO,
    DATAGRAMS,
    MAX_DATAGRAM,
    MAX_PREAMBLE,
    OFFER,
    RECORD,
    SOUND,
    parse_datagram,
    unwrap,
)

#: Seconds a connecting receiver keeps trying to reach a sender that is not listening yet.
CONNECT_WAIT = 15.0

#: The largest Xface task taken (a whole .fap text: 10 minutes of all 68 FAPs at 30 fps is ~10 MB).
MAX_TASK = 64 << 20

#: Seconds the faces of a session that announced a voice wait for its first packet before they are
#: shown without it.
VOICE_WAIT = 0.3


class Receiver:
    """Iterate for frames. ``conformation`` holds the performer's once it has arrived."""

    def __init__(
        self,
        endpoint: Endpoint,
        *,
        idle: float | None = None,
        max_frames: int | None = None,
        xface: bool = False,
        voice: bool = True,
        depth: float = DEPTH,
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
        #: The session's voice, once it has announced one or its first packet has come (None: silent).
        self.voice: Playout | None = None
        self._want_voice, self._depth = voice, depth
        self._voice_refused = False  # a sound this receiver does not play (said once)
        self._last_stamp: int | None = None
        self._held: deque[Frame] = deque()  # faces waiting for their instant on the voice's clock
        self._held_since: float | None = None
        if voice:  # FFmpeg's libraries take 0.3 s to load: not in the middle of the first packets
            threading.Thread(target=_load_opus, daemon=True).start()
        if endpoint.scheme == "udp":
            self._sock = bound_socket(endpoint)
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        elif endpoint.listen:
            self._listener = bound_socket(endpoint, backlog=1)
        self._sock_timeout = 0.2

    # --------------------------------------------------------------------------------------- decoding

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
            yield from self._release(drain=True)  # the faces still held, each at its instant
        finally:
            self.close()

    def _full(self) -> bool:
        return self.max_frames is not None and self.stats.frames >= self.max_frames

    def _due(self, frame: Frame) -> float:
        """The wall-clock instant a held face is shown: its time on the voice's clock, or, while the
        first packet of an announced voice has not come, VOICE_WAIT after the first face was held."""
        t = frame.time if frame.time is not None else frame.index / self.fps
        due = self.voice.due(t) if self.voice is not None else None
        return self._held_since + VOICE_WAIT if due is None else due

    def _wait(self) -> float:
        """How long a read may wait: until the next held face's instant, at most the usual timeout."""
        if not self._held:
            return self._sock_timeout
        return min(self._sock_timeout, max(self._due(self._held[0]) - time.monotonic(), 0.0005))

    def _release(self, drain: bool = False) -> Iterator[Frame]:
        """The held faces whose instant has come (``drain``: all of them, each waited for), and the
        voice played up to now where no sound card plays it."""
        if self.voice is None:
            return
        now = time.monotonic()
        self.voice.advance(now)
        while self._held and not self._full():
            due = self._due(self._held[0])
            if due > now:
                if not drain:
                    return
                time.sleep(due - now)
                self.voice.advance(time.monotonic())
            elif due < now - 0.5 / self.fps:
                self.stats.late_faces += 1
            self.stats.frames += 1
            yield self._held.popleft()
            now = time.monotonic()
        if self._full():
            self.ended = True

    def _counted(self, frames: list[Frame]) -> Iterator[Frame]:
        if self.voice is not None:  # a session with a voice: each face at its instant
            if frames and self._held_since is None:
                self._held_since = time.monotonic()
            self._held.extend(frames)
            yield from self._release()
            return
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
            if self._held:
                sock.settimeout(self._wait())
            try:
                data = sock.recv(MAX_DATAGRAM + 1)
            except TimeoutError:
                yield from self._release()
                # ``idle`` counts from the last datagram, once the session has begun
                if self.idle is not None and started and time.monotonic() - last > self.idle:
                    return
                continue
            started = True
            last = time.monotonic()
            self.stats.datagrams += 1
            parsed = parse_datagram(data) if len(data) <= MAX_DATAGRAM else None
            if parsed is None:
                if len(data) <= MAX_DATAGRAM and VrengReader.looks_like(data):
                    yield from self._vreng(data)
                else:
                    self.stats.dropped += 1
                continue
            yield from self._datagram(parsed, last)
            if not self._held:
                sock.settimeout(self._sock_timeout)

    def _datagram(self, parsed: tuple[int, bytes, int, bytes], now: float) -> Iterator[Frame]:
        """One of our datagrams (over UDP, or a record over TCP), arrived at ``now``."""
        seq, kind, first, payload = parsed
        if kind in (AUDIO, SOUND):  # the voice: a sequence of its own
            self._take_voice(kind, first, payload, now)
            yield from self._release()
            return
        frames = self._live.take(parsed)  # the planes' sequence, the conformation, the frames
        self.ended = self.ended or self._live.ended
        yield from self._counted(frames)

    def _take_voice(self, kind: bytes, stamp: int, payload: bytes, now: float) -> None:
        if not self._want_voice or self._voice_refused:
            return
        if kind == SOUND:
            other = parse_description(payload)
            if other is not None:
                self._voice_refused = True
                warnings.warn(
                    FapWarning(f"{self.endpoint}: the session's sound is {other!r}: not played"), stacklevel=2
                )
                return
        if self.voice is None:
            self.voice = Playout(self._depth)
        if kind == AUDIO:
            self._last_stamp = unwrap(stamp, self._last_stamp)
            self.voice.push(self._last_stamp, payload, now)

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
        asked = False  # the sender offered the voice and this receiver took it up
        records: bytearray | None = None  # the session as length-prefixed datagrams
        scanning = False  # after undecodable bytes: looking for the next plane start code
        self._live.start()
        for data in self._received(sock, ticks=True):
            if data is None:  # no data for a while: the held faces whose instant has come
                yield from self._release()
                continue
            if records is not None:
                if not data:
                    return
                records += data
                yield from self._records(records)
                continue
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
                    fdp = buffer[newline + 1 : newline + 1 + size]
                    self._live.take_fdp(fdp)
                    buffer = buffer[newline + 1 + size :]
                    if self._want_voice and OFFER.encode() in fdp:
                        try:
                            sock.sendall(DATAGRAMS)
                            asked = True
                        except OSError:
                            return
                if asked:  # the answer: the session as datagrams, or (too late) the stream as before
                    if DATAGRAMS.startswith(buffer):
                        continue
                    if buffer.startswith(DATAGRAMS):
                        records = bytearray(buffer[len(DATAGRAMS) :])
                        self._live.reset()
                        yield from self._records(records)
                        continue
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

    def _records(self, buffer: bytearray) -> Iterator[Frame]:
        """The whole datagrams in ``buffer`` (each after its 16-bit length), taken out of it."""
        now = time.monotonic()
        while len(buffer) >= RECORD.size and not self.ended:
            (size,) = RECORD.unpack_from(buffer)
            if size > MAX_DATAGRAM:  # the records are out of step: nothing after this can be trusted
                self.stats.dropped += 1
                self.stats.fault = f"a record of {size} bytes (at most {MAX_DATAGRAM})"
                self.ended = True
                return
            if len(buffer) < RECORD.size + size:
                return
            data = bytes(buffer[RECORD.size : RECORD.size + size])
            del buffer[: RECORD.size + size]
            self.stats.datagrams += 1
            parsed = parse_datagram(data)
            if parsed is None:
                self.stats.dropped += 1
                continue
            yield from self._datagram(parsed, now)

    def _received(self, sock: socket.socket, ticks: bool = False) -> Iterator[bytes | None]:
        """What a TCP connection brings, as it comes, ending with b"" when the peer closes; it stops
        quietly after ``idle`` seconds without data, on a socket error, or once the session has ended.
        ``ticks``: None after a read that timed out (reads then wait at most until a held face's
        instant)."""
        last = time.monotonic()
        while not self.ended:
            if ticks:
                sock.settimeout(self._wait())
            try:
                data = sock.recv(65536)
            except TimeoutError:
                if self.idle is not None and time.monotonic() - last > self.idle:
                    return
                if ticks:
                    yield None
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
            ) + self._voice_summary()
        if self.xface:
            return f"{count(s.datagrams, 'task')}, {s.dropped} not understood"
        line = f"{s.dropped} bad, {count(s.resyncs, 'resynchronisation')}"
        return line + self._voice_summary()

    def _voice_summary(self) -> str:
        if self.voice is None:
            return ""
        late = (
            f", {count(self.stats.late_faces, 'face')} decoded after its instant"
            if self.stats.late_faces
            else ""
        )
        return f"; {self.voice.summary()}{late}"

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
        if self.voice is not None:
            self.voice.finish()  # what is left of the voice is played (and kept)


def _load_opus() -> None:
    with contextlib.suppress(ImportError):
        import av  # noqa: F401
