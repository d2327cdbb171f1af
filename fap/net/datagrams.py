"""One performer's datagrams (the UDP framing, :mod:`fap.net.wire`) in, frames out: sequence numbers
checked, the conformation taken, planes decoded; after a gap (a lost or skipped message) it plays nothing
until the next I-plane, so it never shows a wrongly predicted frame."""

from __future__ import annotations

from ..errors import FapError
from ..fba.decoder import FbaDecoder
from ..formats.fdp_files import read_visage_fdp
from ..frame import Frame
from .receiver import ReceiverStats
from .sender import RESYNC
from .wire import CONFORMATION, MAX_DATAGRAM, parse_datagram


class DatagramDecoder:
    def __init__(self) -> None:
        self.stats = ReceiverStats()
        self.duplicates = 0  # repeated sequence numbers (a late joiner's catch-up overlaps the live ones)
        self.conformation = None
        self.fps = 30.0
        self.ended = False
        self.expected: int | None = None
        self._decoder: FbaDecoder | None = None

    def restart(self) -> None:
        """Forget the position: the next datagram starts a new run (a catch-up from a key)."""
        self.expected = None
        self._decoder = None

    def feed(self, data: bytes) -> list[Frame]:
        self.stats.datagrams += 1
        parsed = parse_datagram(data) if len(data) <= MAX_DATAGRAM else None
        if parsed is None:
            self.stats.dropped += 1
            return []
        seq, kind, first, payload = parsed
        if self.expected is not None and seq != self.expected:
            gap = (seq - self.expected) & 0xFFFFFFFF
            if gap >= 1 << 31:  # one already seen
                self.duplicates += 1
                return []
            self.stats.lost += gap  # resume at the next I-plane
            self.stats.resyncs += 1
            self._decoder = None
        self.expected = (seq + 1) & 0xFFFFFFFF
        if kind == CONFORMATION:
            try:
                self.conformation = read_visage_fdp(payload.decode("utf-8"), source="the performer's FDP")
            except (UnicodeDecodeError, FapError):
                self.stats.dropped += 1
            return []
        frames = self._decode(payload)
        for k, f in enumerate(frames):  # numbered by the datagram: right even after a loss
            f.index = first + k
            f.time = f.index / self.fps
        self.stats.frames += len(frames)
        return frames

    def _decode(self, data: bytes) -> list[Frame]:
        if self._decoder is None:
            self._decoder = FbaDecoder()
            self._decoder.feed(RESYNC)  # primed for a plane that starts at once: it must be an I-plane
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
