"""Decoding a live session, whatever carries it: planes as they arrive (:class:`LiveDecoder`, for a TCP
stream) and one sender's datagrams of the UDP framing (:class:`DatagramDecoder`, for UDP and the relay).

Sequence numbers are checked; the conformation is taken; after a gap (a lost or skipped message) or
bytes that do not decode, nothing is played until the next I-plane, so a wrongly predicted frame is
never shown.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import FapError
from ..fba.decoder import FbaDecoder
from ..formats.fdp_files import read_visage_fdp
from ..frame import Frame
from .sender import RESYNC
from .wire import CONFORMATION, MAX_DATAGRAM, parse_datagram


@dataclass
class ReceiverStats:
    frames: int = 0
    datagrams: int = 0
    dropped: int = 0  # oversized, foreign, repeated or undecodable datagrams / bytes
    lost: int = 0  # sequence numbers that never came
    waiting_for_intra: int = 0  # planes skipped while waiting for an I-plane
    resyncs: int = 0
    fault: str | None = None  # the last decoding problem, in words
    late_faces: int = 0  # faces of a session with a voice decoded after their instant (shown at once)


class LiveDecoder:
    """Planes in, frames out. After a fault the decoder is dropped (``broken``): the next plane must
    be an I-plane, decoded by a fresh decoder (:meth:`fresh`)."""

    def __init__(self, stats: ReceiverStats | None = None) -> None:
        self.stats = stats if stats is not None else ReceiverStats()
        self.conformation = None
        self.fps = 30.0
        self.ended = False
        self._decoder: FbaDecoder | None = None

    @property
    def broken(self) -> bool:
        return self._decoder is None

    def start(self) -> None:
        """A decoder for a stream that begins with its object start code (a TCP stream)."""
        self._decoder = FbaDecoder()

    def fresh(self) -> None:
        """A decoder primed to read a plane that starts right away; it must be an I-plane."""
        self._decoder = FbaDecoder()
        self._decoder.feed(RESYNC)

    def reset(self) -> None:
        self._decoder = None

    def decode(self, data: bytes) -> list[Frame]:
        if self._decoder is None:
            self.fresh()
        planes = self._decoder.feed(data)
        self.fps = self._decoder.frame_rate
        fault = self._decoder.fault
        if fault is not None:
            if fault.field == "is_intra":
                self.stats.waiting_for_intra += 1  # a P-plane with nothing to predict from
            else:
                self.stats.dropped += 1
                self.stats.fault = str(fault)
            self._decoder = None
        elif self._decoder.end is not None:
            self.ended = True
        return [p.frame for p in planes if p.frame is not None]

    def close(self) -> list[Frame]:
        """The frames the stream's last bytes complete."""
        planes = self._decoder.close() if self._decoder is not None else []
        return [p.frame for p in planes if p.frame is not None]

    def take_fdp(self, payload: bytes) -> None:
        try:
            self.conformation = read_visage_fdp(payload.decode("utf-8"), source="the sender's FDP")
        except (UnicodeDecodeError, FapError):
            self.stats.dropped += 1


class DatagramDecoder(LiveDecoder):
    """One sender's datagrams, in the order they came (the caller counts datagrams and frames)."""

    def __init__(self, stats: ReceiverStats | None = None) -> None:
        super().__init__(stats)
        self.duplicates = 0  # repeated sequence numbers
        self.expected: int | None = None

    def restart(self) -> None:
        """Forget the position: the next datagram starts a new run (a catch-up from a key)."""
        self.expected = None
        self._decoder = None

    def feed(self, data: bytes) -> list[Frame]:
        parsed = parse_datagram(data) if len(data) <= MAX_DATAGRAM else None
        if parsed is None:
            self.stats.dropped += 1
            return []
        return self.take(parsed)

    def take(self, parsed: tuple[int, bytes, int, bytes]) -> list[Frame]:
        """One datagram already parsed (:func:`fap.net.wire.parse_datagram`)."""
        seq, kind, first, payload = parsed
        if self.expected is not None and seq != self.expected:
            gap = (seq - self.expected) & 0xFFFFFFFF
            if gap >= 1 << 31:  # one already seen
                self.duplicates += 1
                self.stats.dropped += 1
                return []
            self.stats.lost += gap  # resume at the next I-plane
            self.stats.resyncs += 1
            self._decoder = None
        self.expected = (seq + 1) & 0xFFFFFFFF
        if kind == CONFORMATION:
            self.take_fdp(payload)
            return []
        frames = self.decode(payload)
        for k, f in enumerate(frames):  # numbered by the datagram: right even after a loss
            f.index = first + k
            f.time = f.index / self.fps
        return frames
