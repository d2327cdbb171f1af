"""Sending a live session: one sender, any number of receivers, never waiting for a slow one.

The chunks come from :class:`~fap.fba.streaming.FbaStream` with ``flush_each_frame``: one plane each, from its
header to the plane start code written after it, so every chunk is decodable the moment it arrives.
Senders:

* :class:`UdpSender`: one datagram per chunk to each target (kind ``P``), the conformation (kind ``F``)
  before every I-plane; a send that would block is dropped and counted.
* :class:`TcpServer`: listens; each receiver that connects gets the preamble, the object start code and
  the stream from the next I-plane on. Each has a bounded queue: a receiver that falls behind by more
  than ``max_queue`` bytes loses its queue and resumes at the next I-plane (counted), so the sender
  never slows down and never buffers without bound.
* :class:`TcpClient`: connects to one listening receiver; otherwise the same.

With a voice (``voice=True``; packets from :mod:`fap.net.voice` through ``send_audio``), UDP targets get
``A`` datagrams (and the sound description ``S`` before every I-plane), numbered by a sequence of their
own. A TCP receiver is offered the voice in the FDP preamble the moment it connects; one that answers
within :data:`OFFER_WAIT` gets the session as length-prefixed datagrams (the same ``F``, ``S``, ``P``
and ``A`` as over UDP), one that does not gets the FBA stream exactly as before, from the next I-plane
after the wait.
"""

from __future__ import annotations

import select
import socket
import threading
import time
from collections import deque

from ..errors import FapError
from ..fba.tables import END_CODE, OBJECT_START_CODE, PLANE_START_CODE
from .opus import DESCRIPTION
from .urls import Endpoint, bound_socket
from .wire import AUDIO, CONFORMATION, DATAGRAMS, PLANES, SOUND, datagram, preamble, record

OBJECT_START = OBJECT_START_CODE.to_bytes(4, "big")
#: What puts a decoder in front of a chunk: the object start code, a stuffing byte, a plane start code.
RESYNC = OBJECT_START + b"\x7f" + PLANE_START_CODE.to_bytes(4, "big")
END = END_CODE.to_bytes(4, "big")
#: Seconds a TCP sender with a voice waits for a receiver to take up its offer before it sends the
#: FBA stream as before (the receiver answers the moment the preamble arrives: one round trip).
OFFER_WAIT = 0.5


class UdpSender:
    def __init__(self, targets: list[Endpoint], fdp_text: str | None = None, voice: bool = False) -> None:
        self.targets = [(t.host or "127.0.0.1", t.port) for t in targets]
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.fdp = fdp_text
        self.voice = voice
        self.seq = 0
        self.audio_seq = 0  # the voice's own sequence: the planes' stays gapless for older receivers
        self.sent = self.dropped = 0

    def _send(self, kind: bytes, payload: bytes, frame: int = 0) -> None:
        packet = datagram(self.seq, kind, payload, frame)
        self.seq += 1
        self._out(packet)

    def _out(self, packet: bytes) -> None:
        for target in self.targets:
            try:
                self.sock.sendto(packet, target)
                self.sent += 1
            except (BlockingIOError, ConnectionRefusedError, OSError):
                self.dropped += 1  # nobody listening yet, or a full buffer: UDP does not wait

    def send(self, chunk: bytes, intra: bool, frame: int = 0) -> None:
        if intra and self.voice:
            self._out(datagram(0, SOUND, DESCRIPTION.encode("ascii")))
        if intra and self.fdp:
            self._send(CONFORMATION, self.fdp.encode("utf-8"))
        self._send(PLANES, chunk, frame)

    def send_audio(self, stamp: int, packet: bytes) -> None:
        """One Opus packet whose first sample is number ``stamp`` (from the voice's thread)."""
        self._out(datagram(self.audio_seq, AUDIO, packet, stamp))
        self.audio_seq += 1

    def close(self) -> None:
        self._send(PLANES, END)
        self.sock.close()


class _Client:
    def __init__(self, sock: socket.socket, head: bytes) -> None:
        self.sock = sock
        self.head = head  # preamble, sent before the first chunk
        self.queue: deque[bytes] = deque()
        self.queued = 0
        self.synced = False
        self.alive = True
        self.partial = False  # the queue's first item is partly sent
        # With a voice: "offered" (waiting for the answer until ``deadline``), then "datagrams" or
        # "stream"; without one, always "stream".
        self.mode = "stream"
        self.deadline = 0.0
        self.answer = b""
        self.seq = self.audio_seq = 0  # the datagrams' sequences, for a client that takes them


class _TcpSender:
    def __init__(self, fdp_text: str | None, max_queue: int, voice: bool = False) -> None:
        self.fdp = fdp_text
        self.max_queue = max_queue
        self.clients: list[_Client] = []
        self.resyncs = 0
        # the voice is offered in the FDP preamble: a session without a conformation has none to offer
        self.voice = voice and bool(fdp_text)
        self._lock = threading.Lock()  # the voice's thread sends too

    def _head(self) -> bytes:
        return (preamble(self.fdp) if self.fdp else b"") + OBJECT_START

    def _new(self, sock: socket.socket) -> _Client:
        """A receiver has connected. With a voice, the preamble (with the offer) goes at once."""
        if not self.voice:
            return _Client(sock, self._head())
        client = _Client(sock, OBJECT_START)
        client.mode, client.deadline = "offered", time.monotonic() + OFFER_WAIT
        client.queue.append(preamble(self.fdp, offer=True))
        self._pump(client)
        return client

    def _hear(self, client: _Client) -> None:
        """An offered client: its answer, or the end of the wait."""
        try:
            got = client.sock.recv(len(DATAGRAMS) - len(client.answer))
        except BlockingIOError:
            got = None  # nothing yet
        except OSError:
            got = b""
        if got == b"":  # the receiver has gone
            client.alive = False
            return
        client.answer += got or b""
        if client.answer == DATAGRAMS:
            client.mode = "datagrams"
            client.queue.append(DATAGRAMS)
        elif not DATAGRAMS.startswith(client.answer) or time.monotonic() > client.deadline:
            client.mode = "stream"  # no answer (an older receiver), or not this one: the FBA stream

    def _record(self, client: _Client, kind: bytes, payload: bytes, frame: int = 0) -> None:
        if kind == AUDIO:
            seq, client.audio_seq = client.audio_seq, client.audio_seq + 1
        elif kind == SOUND:
            seq = 0
        else:
            seq, client.seq = client.seq, client.seq + 1
        data = record(datagram(seq, kind, payload, frame))
        client.queue.append(data)
        client.queued += len(data)

    def _offer(self, client: _Client, chunk: bytes, intra: bool, frame: int = 0) -> None:
        if client.mode == "offered":
            return
        if not client.synced:
            if not intra:
                return  # a receiver starts (and resumes) at an I-plane
            client.synced = True
            if client.head is not None and client.mode == "stream":
                client.queue.append(client.head + b"\x7f" + PLANE_START_CODE.to_bytes(4, "big"))
            client.head = None
        if client.mode == "datagrams":
            if intra:
                self._record(client, SOUND, DESCRIPTION.encode("ascii"))
                self._record(client, CONFORMATION, self.fdp.encode("utf-8"))
            self._record(client, PLANES, chunk, frame)
        else:
            client.queue.append(chunk)
            client.queued += len(chunk)
        self._bound(client)

    def _bound(self, client: _Client) -> None:
        if client.queued > self.max_queue:
            # Too far behind: drop what waits, but for the rest of what is half sent; that ends with a
            # plane start code (or a whole datagram), so the next I-plane follows on seamlessly.
            head = client.queue[0] if client.partial else None
            client.queue.clear()
            client.queued = 0
            if head is not None:
                client.queue.append(head)
                client.queued = len(head)
            client.synced = False
            self.resyncs += 1

    def _pump(self, client: _Client) -> None:
        while client.queue and client.alive:
            data = client.queue[0]
            try:
                n = client.sock.send(data)
            except BlockingIOError:
                return
            except OSError:
                client.alive = False
                return
            if n < len(data):
                client.queue[0] = data[n:]
                client.queued -= n
                client.partial = True
                return
            client.partial = False
            client.queue.popleft()
            client.queued -= len(data)

    def send(self, chunk: bytes, intra: bool, frame: int = 0) -> None:
        with self._lock:
            self._accept()
            for client in self.clients:
                if client.mode == "offered":
                    self._hear(client)
                self._offer(client, chunk, intra, frame)
                self._pump(client)
            self.clients = [c for c in self.clients if c.alive]

    def send_audio(self, stamp: int, packet: bytes) -> None:
        """One Opus packet to every client that took the voice (from the voice's thread)."""
        with self._lock:
            for client in self.clients:
                if client.mode == "datagrams" and client.synced and client.alive:
                    self._record(client, AUDIO, packet, stamp)
                    self._bound(client)
                    self._pump(client)

    def _accept(self) -> None:
        pass

    def close(self) -> None:
        for client in self.clients:
            if client.synced and client.mode == "datagrams":
                self._record(client, PLANES, END)
            elif client.synced:
                client.queue.append(END)
            client.sock.setblocking(True)
            client.sock.settimeout(2.0)
            try:
                for data in client.queue:
                    client.sock.sendall(data)
                client.sock.shutdown(socket.SHUT_WR)
            except OSError:
                pass
            client.sock.close()


class TcpServer(_TcpSender):
    def __init__(
        self, endpoint: Endpoint, fdp_text: str | None = None, max_queue: int = 64 * 1024, voice: bool = False
    ) -> None:
        super().__init__(fdp_text, max_queue, voice)
        self.listener = bound_socket(endpoint)
        self.listener.setblocking(False)
        self.endpoint = endpoint

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self.listener.accept()
            except (BlockingIOError, OSError):
                return
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            # A small kernel buffer, so that the bounded queue, not the kernel, decides how far behind
            # a receiver can fall.
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, max(4096, self.max_queue // 2))
            self.clients.append(self._new(sock))

    def close(self) -> None:
        super().close()
        self.listener.close()


class TcpClient(_TcpSender):
    def __init__(
        self, endpoint: Endpoint, fdp_text: str | None = None, max_queue: int = 64 * 1024, voice: bool = False
    ) -> None:
        super().__init__(fdp_text, max_queue, voice)
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.settimeout(5.0)
        try:
            sock.connect((endpoint.host, endpoint.port))
        except OSError as err:
            raise FapError(
                f"{endpoint}: cannot connect ({err.strerror or err}); is the receiver listening?"
            ) from None
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        client = self._new(sock)
        self.clients.append(client)
        # the one receiver's answer to the offer, before the first frame (so that it starts there)
        while client.mode == "offered" and client.alive:
            select.select([sock], [], [], max(client.deadline - time.monotonic(), 0.0))
            self._hear(client)


def open_sender(endpoints: list[Endpoint], fdp_text: str | None = None, voice: bool = False):
    """One sender for a list of ``--to`` addresses (UDP ones share a socket); ``voice``: the session
    has sound (sent through each one's ``send_audio``)."""
    udp = [e for e in endpoints if e.scheme == "udp"]
    senders = [UdpSender(udp, fdp_text, voice)] if udp else []
    for e in endpoints:
        if e.scheme == "tcp":
            kind = TcpServer if e.listen else TcpClient
            senders.append(kind(e, fdp_text, voice=voice))
    return senders
