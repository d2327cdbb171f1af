"""Sound cards: the microphone of a live session and the speaker of its receiver, through ``sounddevice``
(PortAudio; ``pip install "mpeg4-fap[audio]"`` and the system's PortAudio library, Debian's
``libportaudio2``). A missing library or device is one :class:`~fap.errors.FapError` line.

Both streams run at 48 kHz mono (Opus's rate) in blocks of 20 ms and report their samples' instants on
``time.monotonic()``'s clock: PortAudio's own stream clock is tied to it at each callback (the
difference between the callback's ``currentTime`` and the buffer's ADC / DAC time is added to the
monotonic time of the callback).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .errors import FapError

RATE = 48000
BLOCK = 960


def _sounddevice(what: str):
    try:
        import sounddevice
    except ImportError:
        raise FapError(
            f"no {what}: the sound library is not installed (pip install 'mpeg4-fap[audio]')"
        ) from None
    except OSError as err:  # sounddevice is there, PortAudio is not
        raise FapError(
            f"no {what}: {err} (install the system's PortAudio, e.g. apt-get install libportaudio2)"
        ) from None
    return sounddevice


def _device(sd, device: str | int | None, kind: str, what: str):
    """The device to open (None: the default), or one clear line saying there is none."""
    try:
        info = sd.query_devices(device, kind=kind)
    except (ValueError, sd.PortAudioError) as err:
        have = [d["name"] for d in sd.query_devices() if d[f"max_{kind}_channels"] > 0]
        listed = f"; the {what}s here: {', '.join(have)}" if have else f"; this machine has no {what}"
        named = f" {device!r}" if device is not None else ""
        raise FapError(f"no {what}{named} ({err}){listed}") from None
    return info


class _Stream:
    """A PortAudio stream at the session's rate, in 20 ms blocks, mono, float samples, on one device:
    opened at once (or one clear line), then ``start()`` and ``close()``."""

    def __init__(self, kind: str, what: str, device: str | int | None, callback) -> None:
        sd = _sounddevice(what)
        self.name = _device(sd, device, kind, what)["name"]
        stream = sd.InputStream if kind == "input" else sd.OutputStream
        try:
            self._stream = stream(
                samplerate=RATE,
                blocksize=BLOCK,
                channels=1,
                dtype="float32",
                device=device,
                callback=callback,
            )
        except sd.PortAudioError as err:
            raise FapError(f"the {what} {self.name!r} cannot be opened ({err})") from None

    def start(self) -> None:
        self._stream.start()

    def close(self) -> None:
        self._stream.stop(ignore_errors=True)
        self._stream.close(ignore_errors=True)


class Microphone(_Stream):
    """Calls ``on_block(first_sample_instant, samples)`` with 20 ms of mono float samples as they are
    captured (in PortAudio's thread), from ``start()`` to ``close()``."""

    def __init__(
        self, on_block: Callable[[float, np.ndarray], None], device: str | int | None = None
    ) -> None:
        def callback(indata, frames, when, status) -> None:  # noqa: ARG001
            instant = time.monotonic() - (when.currentTime - when.inputBufferAdcTime)
            on_block(instant, indata[:, 0].copy())

        super().__init__("input", "microphone", device, callback)


class Speaker(_Stream):
    """Plays what ``source(count, instant)`` gives (``count`` samples, the first to leave the speaker
    at ``instant`` on the monotonic clock), from ``start()`` to ``close()``."""

    def __init__(self, source: Callable[[int, float], np.ndarray], device: str | int | None = None) -> None:
        def callback(outdata, frames, when, status) -> None:  # noqa: ARG001
            instant = time.monotonic() + (when.outputBufferDacTime - when.currentTime)
            outdata[:, 0] = source(frames, instant)

        super().__init__("output", "sound card", device, callback)
