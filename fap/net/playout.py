"""A live session's voice at the receiving end: a jitter buffer, Opus's concealment, one clock for the
voice and the faces, and the sound played kept for ``--record`` and ``-o out.mp4``.

The clock: the first packet to arrive is played :data:`DEPTH` after its arrival (the fastest of the first
second's packets, in the end), and everything else
follows from the counts: the sample numbered s plays at ``anchor + s / 48000`` and the face numbered n
is shown at ``anchor + n / fps`` (sample 0 and frame 0 are one instant on the sender's clock). So a
packet may arrive up to DEPTH later than the first one did, relative to its place in the sound, and
still be played; a face is held until its instant (it comes before its sound does: the voice waits for
20 ms of samples before a packet leaves, a face is sent as soon as it is tracked).

Who plays: a sound card (``pull``, from its callback, asking for the samples at its output instant) or,
where there is none, the receiver itself (``advance``), which resolves each 20 ms slot once it is due
and either its packet or a later one has come; a slot whose packet never came is concealed (Opus
decodes a loss), and slots after the last packet are not played at all.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from ..audio import Sound
from .opus import PACKET, RATE, OpusDecoder

#: The jitter buffer's depth in seconds: how much later than the first packet a packet may arrive and
#: still be played (a packet and a half of 20 ms). Audio latency added: 20 ms of packet, Opus's 2.5 ms
#: of look-ahead, this depth, and the transport.
DEPTH = 0.030
#: Packets over which the clock is refined: a packet of the session's first second that comes faster
#: than the first one did (which may have waited behind the receiver's own start, loading the decoder or
#: building a face) moves the clock earlier, to the path's true delay; after that it holds.
REFINE = 50


@dataclass
class VoiceStats:
    packets: int = 0  # packets that arrived
    played: int = 0  # 20 ms slots played
    concealed: int = 0  # slots played without their packet (lost, or later than the buffer's depth)
    late: int = 0  # packets that arrived after their slot's instant (played only if still pending)
    dropped: int = 0  # packets too late to play, repeated, or not Opus


class PlayedSound:
    """The sound played so far, as it grows: a :class:`~fap.audio.Sound` for the part written
    (``segment``, ``rate``, ``channels``; ``available`` is the sample after the last one played)."""

    rate = RATE
    channels = 1

    def __init__(self) -> None:
        self._buf = np.zeros((0, 1), np.float32)
        self.start: int | None = None  # the first sample's index
        self.available = 0  # the end (no samples before the start: silence there)
        self._lock = threading.Lock()

    def append(self, first: int, samples: np.ndarray) -> None:
        with self._lock:
            if self.start is None:
                self.start = self.available = first
            n = self.available - self.start
            if n + len(samples) > len(self._buf):
                grown = np.zeros((max(2 * len(self._buf), n + len(samples), RATE), 1), np.float32)
                grown[:n] = self._buf[:n]
                self._buf = grown
            self._buf[n : n + len(samples), 0] = samples
            self.available += len(samples)

    def segment(self, start: int, count: int) -> np.ndarray:
        """``count`` samples from sample ``start`` (silence where nothing has been played)."""
        out = np.zeros((count, 1), np.float32)
        with self._lock:
            if self.start is None:
                return out
            lo, hi = max(start, self.start), min(start + count, self.available)
            if hi > lo:
                out[lo - start : hi - start] = self._buf[lo - self.start : hi - self.start]
        return out

    def sound(self) -> Sound:
        """What was played, as a Sound whose sample 0 is frame number 0's instant."""
        return Sound(self.segment(0, max(self.available, 0)), RATE)


class Playout:
    """Packets in (``push``), the voice out, the instant of every face (``due``)."""

    def __init__(self, depth: float = DEPTH) -> None:
        self.depth = depth
        self.anchor: float | None = None  # the wall-clock instant (time.monotonic) of sample 0
        self.stats = VoiceStats()
        self.played = PlayedSound()
        self.device = None  # a sound card pulling the voice; None: the receiver plays it (advance)
        self._decoder = OpusDecoder()
        self._packets: dict[int, bytes] = {}  # slot (its first sample) -> packet
        self._first: int | None = None  # the first packet's stamp: the slots' grid
        self._next: int | None = None  # the next slot to play
        self._newest: int | None = None  # the latest slot a packet came for
        self._out = np.zeros(0, np.float32)  # decoded for the sound card, not yet taken
        self._out_at: int | None = None  # the sample index of _out[0]
        self._lock = threading.Lock()

    # ------------------------------------------------------------------------------------- the clock

    def due(self, seconds: float) -> float | None:
        """The wall-clock instant of the session's time ``seconds`` (None before the first packet)."""
        return None if self.anchor is None else self.anchor + seconds

    def media(self, now: float) -> float:
        """The session's time at the wall-clock instant ``now``."""
        return now - self.anchor

    # --------------------------------------------------------------------------------------- packets

    def push(self, stamp: int, packet: bytes, now: float) -> None:
        """A packet whose first sample is ``stamp``, arrived at ``now`` (time.monotonic)."""
        with self._lock:
            self.stats.packets += 1
            if self.anchor is None:
                self.anchor = now + self.depth - stamp / RATE
                self._first = self._next = stamp
            elif self.stats.packets <= REFINE:
                self.anchor = min(self.anchor, now + self.depth - stamp / RATE)
            slot = self._first + round((stamp - self._first) / PACKET) * PACKET  # on the 20 ms grid
            if now > self.anchor + slot / RATE:
                self.stats.late += 1
            if slot < self._next or slot in self._packets:
                self.stats.dropped += 1  # its slot is played already, or it came twice
                return
            self._packets[slot] = packet
            if self._newest is None or slot > self._newest:
                self._newest = slot

    def _play_slot(self) -> np.ndarray:
        packet = self._packets.pop(self._next, None)
        pcm = self._decoder.decode(packet)
        if packet is None:
            self.stats.concealed += 1
        self.stats.played += 1
        self.played.append(self._next, pcm)
        self._next += PACKET
        return pcm

    def advance(self, now: float) -> None:
        """Play, as a sound card would, every slot whose instant has come: its packet, or Opus's
        concealment once a later packet shows the slot's packet was lost (slots after the newest
        packet wait: the session may be over). A sound card attached plays for itself."""
        if self.device is not None or self.anchor is None:
            return
        with self._lock:
            while (
                self._newest is not None
                and self._next <= self._newest
                and self.anchor + self._next / RATE <= now
            ):
                self._play_slot()

    def finish(self) -> None:
        """The session is over: play what is left (up to the newest packet, concealing the gaps)."""
        with self._lock:
            if self.device is None:
                while self._newest is not None and self._next <= self._newest:
                    self._play_slot()

    def pull(self, count: int, at: float) -> np.ndarray:
        """``count`` samples for a sound card whose first one leaves its output at the wall-clock
        instant ``at``: the first call places the voice on the clock (silence until its first sample),
        later ones follow on. Slots without their packet are concealed; before the first packet,
        silence."""
        with self._lock:
            if self.anchor is None:
                return np.zeros(count, np.float32)
            # on the clock: placed there first, placed again if the card has drifted half a packet
            # from it (or the clock moved): a jump, never a slow slide out of sync
            target = round((at - self.anchor) * RATE)
            if self._out_at is None or abs(target - self._out_at) > PACKET // 2:
                self._out_at, self._out = target, np.zeros(0, np.float32)
            out = np.zeros(count, np.float32)
            filled = 0
            while filled < count:
                if not len(self._out):
                    if self._out_at < self._next:  # before the voice's first sample: silence
                        n = min(count - filled, self._next - self._out_at)
                        filled += n
                        self._out_at += n
                        continue
                    if self._out_at >= self._next + PACKET:  # behind the card's clock: skip a slot
                        self._packets.pop(self._next, None)
                        self._next += PACKET
                        continue
                    pcm = self._play_slot()
                    self._out = pcm[self._out_at - (self._next - PACKET) :]
                n = min(count - filled, len(self._out))
                out[filled : filled + n] = self._out[:n]
                self._out = self._out[n:]
                filled += n
                self._out_at += n
            return out

    def summary(self) -> str:
        s = self.stats
        return (
            f"voice: {s.packets} packets, {s.played * PACKET / RATE:.2f} s played, {s.concealed} of 20 ms"
            f" concealed, {s.late} late"
        )
