"""A live session with a voice, made to be measured: faces whose jaw opens wide for one frame at known
frame numbers and a voice (a quiet hum, so that continuity shows, with a click at each of those
frames' instants), sent in real time through the library's own senders; and a UDP proxy that drops a
share of the datagrams on their way. Shared by ``test_live_audio.py`` and ``tools/bench_live_audio.py``."""

from __future__ import annotations

import random
import socket
import threading
import time

import numpy as np

from fap.audio import RATE, Sound
from fap.fba.streaming import FbaStream
from fap.formats.fdp_files import write_visage_fdp
from fap.frame import Frame
from fap.net.sender import open_sender
from fap.net.urls import parse_url
from fap.net.voice import PacedSound, VoiceSender

from .audio_sync import clicks

#: The hum under the clicks: well below the click detector's threshold (0.2).
HUM = 0.05


def voice(events_s: list[float], seconds: float) -> Sound:
    t = np.arange(round(seconds * RATE)) / RATE
    hum = (HUM * np.sin(2 * np.pi * 220 * t)).astype(np.float32)[:, None]
    return Sound(np.clip(clicks(events_s, seconds) + hum, -1, 1), RATE)


def jaw_frame(n: int, events: list[int]) -> Frame:
    return Frame.from_faps({3: 900.0 if n in events else 0.0}, index=n)


def fdp_text() -> str:
    from players.face import default_conformation

    return write_visage_fdp(default_conformation(), name="performer")


def send_session(
    urls: list[str],
    fps: float,
    first: int,
    count: int,
    events: list[int],
    *,
    with_voice: bool = True,
    intra_interval: float = 0.2,
    on_frame=None,
) -> dict:
    """Frames ``first`` .. ``first + count - 1`` at ``fps`` in real time (frame n leaves at ``start +
    n / fps``), with the voice paced on the same clock; ``on_frame(n, instant)`` is told when each
    frame leaves. Returns what was sent: the sound, the clock's start, the sender objects."""
    sound = voice([n / fps for n in events], (first + count) / fps + 0.1)
    stream = FbaStream(fps, intra_interval=intra_interval, flush_each_frame=True)
    senders = open_sender([parse_url(u) for u in urls], fdp_text(), voice=with_voice)
    start = time.monotonic() - first / fps
    paced = talk = None
    if with_voice:
        talk = VoiceSender(senders)
        paced = PacedSound(sound, talk, start)
        paced.begin()
    for n in range(first, first + count):
        delay = start + n / fps - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        chunk, intra = stream.encode(jaw_frame(n, events))
        if on_frame is not None:
            on_frame(n, time.monotonic())
        for s in senders:
            s.send(chunk, intra, n)
    if paced is not None:  # the voice to the last frame's end (its packet leaves 20 ms after it)
        deadline = time.monotonic() + 0.5
        while (talk.end or 0) < (first + count) / fps * RATE and time.monotonic() < deadline:
            time.sleep(0.005)
        paced.stop()
    for s in senders:
        s.close()
    return {"sound": sound, "start": start, "senders": senders, "voice_end": talk.end if talk else None}


class LossyProxy:
    """Forwards UDP datagrams from ``port`` to ``target``, dropping each with probability ``loss``
    (seeded); counts what it dropped by kind byte (``b"A"`` voice, ``b"P"`` planes...)."""

    def __init__(self, target: int, loss: float, seed: int = 5) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.target, self.loss = ("127.0.0.1", target), loss
        self.rng = random.Random(seed)
        self.dropped: dict[bytes, int] = {}
        self.forwarded = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        while not self._stop.is_set():
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                continue
            if self.rng.random() < self.loss:
                kind = data[8:9]
                self.dropped[kind] = self.dropped.get(kind, 0) + 1
            else:
                out.sendto(data, self.target)
                self.forwarded += 1
        out.close()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.sock.close()
