"""fap-encode's voice for ``--to``: the take's own sound played out beside its frames (``--realtime``), or
the microphone (``--audio``), sent as Opus packets on the frames' clock (fap.net.voice)."""

from __future__ import annotations

import sys
from pathlib import Path

from fap.audio import read_audio
from fap.errors import FapError
from fap.net.opus import PACKET, RATE
from fap.net.voice import PacedSound, VoiceSender


def _device(text: str | None) -> str | int | None:
    return int(text) if text is not None and text.isdigit() else text


def _has_sound(path: Path) -> bool:
    import av

    try:
        with av.open(str(path)) as container:
            return bool(container.streams.audio)
    except (av.FFmpegError, OSError):
        return False


class LiveVoice:
    """Opened before the session starts (a missing microphone fails at once), started with the senders
    at the first tracked frame, closed before them."""

    def __init__(self, args, source) -> None:
        self.sound = self.mic = self.voice = self.paced = None
        self.source = source
        self._next: int | None = None  # the microphone's next sample index
        if args.audio:
            if not source.live:
                raise FapError("--audio captures a microphone beside a live source: webcam[:N] or --realtime")
            from fap.devices import Microphone

            self.mic = Microphone(self._block, _device(args.audio_device))
            return
        path = Path(source.name)
        if not args.to or args.wire != "fba" or not path.is_file() or not _has_sound(path):
            return
        if not source.live:
            if not args.quiet:
                print(
                    f"fap-encode: {path}'s sound goes live only with --realtime (frames at their own pace)",
                    file=sys.stderr,
                )
            return
        self.sound = read_audio(path)

    @property
    def active(self) -> bool:
        return self.sound is not None or self.mic is not None

    def start(self, senders: list) -> None:
        self.voice = VoiceSender(senders)
        if self.sound is not None:
            self.paced = PacedSound(self.sound, self.voice, self.source.start)
            self.paced.begin()
        if self.mic is not None:
            self.mic.start()

    def _block(self, instant: float, samples) -> None:
        """A microphone block: placed on the frames' clock by its instant the first time (and after a
        dropout of more than a packet), then by counting, so the packets follow on without a gap."""
        if self.voice is None or self.source.start is None:
            return
        at = round((instant - self.source.start) * RATE)
        if self._next is None or abs(at - self._next) > PACKET:
            self._next = at
        self.voice.push(self._next, samples)
        self._next += len(samples)

    def close(self) -> None:
        if self.paced is not None:
            self.paced.stop()
        if self.mic is not None:
            self.mic.close()
