"""What the two avatar-app bridges share: their URLs, turning ARKit weights and a head pose into FAP frames
and back, and a receiving loop with bounded waits.

``livelink://HOST:PORT`` (Live Link Face's UDP stream, :mod:`fap.net.livelink`) and ``vmc://HOST:PORT``
(the VMC protocol, OSC over UDP, :mod:`fap.net.vmc`); ``livelink://:11111`` / ``vmc://:39540`` listen
(on 127.0.0.1 unless a host is given: ``livelink://0.0.0.0:11111`` for a phone on the LAN).
"""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..arkit import NUM_SHAPES, get_map
from ..errors import FapError
from ..fapu import AU
from ..frame import Frame
from ..table import NUM_FAPS
from ..words import count
from .urls import Endpoint

SCHEMES = {"livelink": 11111, "vmc": 39539}


def is_bridge_url(text: str) -> bool:
    return text.startswith(tuple(f"{s}://" for s in SCHEMES))


def parse_bridge_url(text: str) -> Endpoint:
    """``livelink://HOST:PORT`` or ``vmc://HOST:PORT`` (the port may be left out: the protocol's own)."""
    scheme, sep, rest = text.partition("://")
    if not sep or scheme not in SCHEMES:
        raise FapError(f"expected livelink://HOST:PORT or vmc://HOST:PORT, got {text!r}")
    host, colon, port = rest.rpartition(":")
    if not colon:
        host, port = rest, str(SCHEMES[scheme])
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise FapError(f"{text}: give a port number 1..65535 (e.g. {scheme}://127.0.0.1:{SCHEMES[scheme]})")
    return Endpoint(scheme, host.strip("[]"), int(port))


def frame_from_arkit(
    weights: np.ndarray,
    pose: tuple[float, float, float] | None,
    index: int,
    fps: float,
    map: str = "semantic",
) -> Frame:
    """One frame's FAPs from its 52 weights (ARKit enum order) and head pose (pitch, yaw, roll in radians
    as FAPs 48-50 define them: down, to the face's left, to its right), if known."""
    m = get_map(map)
    values = m.to_faps(np.asarray(weights, float).reshape(1, NUM_SHAPES))[0]
    mask = np.zeros(NUM_FAPS, bool)
    mask[[f - 1 for f in m.faps]] = True
    if pose is not None:
        for number, angle in zip((48, 49, 50), pose, strict=True):
            values[number - 1], mask[number - 1] = angle / AU, True
    return Frame(values, mask, index=index, time=index / fps)


def arkit_from_frame(frame: Frame, map: str = "semantic") -> tuple[np.ndarray, tuple[float, float, float]]:
    """A frame's 52 weights (bounded least squares) and its head pose in radians (0 where not set)."""
    weights = get_map(map).to_weights(frame.values[None], frame.mask[None])[0]
    pose = tuple(float(frame.values[n - 1] * AU) if frame.mask[n - 1] else 0.0 for n in (48, 49, 50))
    return weights, pose  # type: ignore[return-value]


@dataclass
class BridgeStats:
    frames: int = 0
    datagrams: int = 0
    dropped: int = 0  # datagrams that were not the protocol's


class DatagramReceiver:
    """A UDP listener giving frames as :meth:`_parse` makes them from datagrams. Every read waits at most
    0.2 s; ``idle`` seconds without data (once some came) end it, as ``max_frames`` frames do."""

    what = "datagrams"

    def __init__(self, endpoint: Endpoint, *, idle: float | None = None, max_frames: int | None = None):
        if not endpoint.listen and endpoint.host not in ("127.0.0.1", "localhost"):
            raise FapError(
                f"{endpoint}: a receiver listens: give {endpoint.scheme}://:PORT (or 0.0.0.0:PORT)"
            )
        self.endpoint = endpoint
        self.idle = idle
        self.max_frames = max_frames
        self.stats = BridgeStats()
        self.conformation = None
        self.fps = 60.0
        self.ended = False
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((endpoint.bind_host, endpoint.port))
        except OSError as err:
            self._sock.close()
            raise FapError(f"{endpoint}: cannot listen there ({err.strerror})") from None
        self._sock.settimeout(0.2)

    @property
    def address(self) -> tuple[str, int]:
        return self._sock.getsockname()

    def __iter__(self) -> Iterator[Frame]:
        last = None
        while not self.ended:
            if self.max_frames is not None and self.stats.frames >= self.max_frames:
                return
            try:
                data = self._sock.recv(65536)
            except TimeoutError:
                if self.idle is not None and last is not None and time.monotonic() - last > self.idle:
                    return
                continue
            except OSError:
                return  # closed
            last = time.monotonic()
            self.stats.datagrams += 1
            for frame in self._parse(data):
                self.stats.frames += 1
                yield frame
                if self.max_frames is not None and self.stats.frames >= self.max_frames:
                    return

    def _parse(self, data: bytes) -> list[Frame]:  # pragma: no cover - each protocol has its own
        raise NotImplementedError

    def describe(self) -> str:
        host, port = self.address
        return f"listening for {self.what} on {self.endpoint.scheme}://{host}:{port}"

    def summary(self) -> str:
        s = self.stats
        return f"{count(s.datagrams, 'datagram')}, {s.dropped} not understood"

    def close(self) -> None:
        self.ended = True
        self._sock.close()


class Pacer:
    """Holds frames back to their own instant (frame number over the rate, from the first one sent): an
    avatar app is driven at the frame rate even from a file tracked faster than real time (a camera or
    ``--realtime`` is paced already, and then this never waits)."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self.start: tuple[float, int] | None = None

    def wait(self, index: int) -> None:
        now = time.monotonic()
        if self.start is None or index < self.start[1]:
            self.start = (now, index)
            return
        due = self.start[0] + (index - self.start[1]) / self.fps
        if due > now:
            time.sleep(min(due - now, 1.0))


def udp_sender(endpoint: Endpoint) -> socket.socket:
    if endpoint.listen:
        raise FapError(
            f"{endpoint}: give the host to send to ({endpoint.scheme}://127.0.0.1:{endpoint.port})"
        )
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.connect((endpoint.host, endpoint.port))
    except OSError as err:
        sock.close()
        raise FapError(f"{endpoint}: cannot send there ({err.strerror})") from None
    return sock


def open_bridge_receiver(url: str, *, idle: float | None = None, max_frames: int | None = None):
    endpoint = parse_bridge_url(url)
    if endpoint.scheme == "livelink":
        from .livelink import LiveLinkReceiver

        return LiveLinkReceiver(endpoint, idle=idle, max_frames=max_frames)
    from .vmc import VmcReceiver

    return VmcReceiver(endpoint, idle=idle, max_frames=max_frames)


def open_bridge_sender(url: str, fps: float):
    endpoint = parse_bridge_url(url)
    if endpoint.scheme == "livelink":
        from .livelink import LiveLinkSender

        return LiveLinkSender(endpoint, fps)
    from .vmc import VmcSender

    return VmcSender(endpoint, fps)
