"""Where frames come from: a webcam, a video file, an image folder or glob, or the synthetic actor.

``open_source(spec)`` gives an iterable of ``(index, frame)`` (BGR images) with ``fps``, ``name``,
``live`` (a camera: no end, frames as they come) and ``count`` (frames, when known).
"""

from __future__ import annotations

import glob
import os
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from fap.errors import FapError

from .synthetic import SyntheticActor, actor

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm"}


class Source:
    fps: float = 30.0
    name: str = ""
    live: bool = False
    count: int | None = None
    #: Sound of its own on the frames' clock (the actor's voice), or None (a file's is read from the file).
    sound = None
    #: For a live source, the instant (time.monotonic) it delivered frame 0: the clock a microphone
    #: or a take's own sound is placed on beside it.
    start: float | None = None

    def __iter__(self) -> Iterator[tuple[int, np.ndarray]]:
        raise NotImplementedError

    def close(self) -> None:
        pass


class SyntheticSource(Source):
    def __init__(self, spec: str) -> None:
        self.actor: SyntheticActor = actor(spec)
        self.fps = self.actor.fps
        self.name = f"synthetic:{self.actor.performance.name}"
        self.count = self.actor.frames

    @property
    def sound(self):
        """The performance's voice on the frames' clock (None: silent), kept beside the stream: made when
        asked for (espeak-ng takes a moment), after the frames."""
        return self.actor.sound()

    def __iter__(self):
        for i in range(self.actor.frames):
            yield i, self.actor.render(i)[0]


class CaptureSource(Source):
    """A camera or a video file through OpenCV."""

    def __init__(self, target: int | str, name: str, live: bool, fps: float | None) -> None:
        # OpenCV logs its own warnings for a missing camera; the one line below says it better.
        logging = cv2.utils.logging
        level = logging.getLogLevel()
        logging.setLogLevel(logging.LOG_LEVEL_ERROR)
        try:
            self.cap = cv2.VideoCapture(target)
        finally:
            logging.setLogLevel(level)
        self.name, self.live = name, live
        if not self.cap.isOpened():
            if live:
                raise FapError(
                    f"no camera at {name} (OpenCV could not open it); to try the toolkit without one, use the"
                    " built-in actor: fap-encode synthetic"
                )
            raise FapError(f"{name}: OpenCV cannot read this video")
        reported = self.cap.get(cv2.CAP_PROP_FPS)
        self.fps = fps or (reported if 1 <= reported <= 240 else 30.0)
        frames = int(self.cap.get(cv2.CAP_PROP_FRAME_COUNT))
        self.count = frames if frames > 0 and not live else None

    def __iter__(self):
        i = 0
        while True:
            ok, frame = self.cap.read()
            if not ok:
                return
            if i == 0 and self.live:
                self.start = time.monotonic()
            yield i, frame
            i += 1

    def close(self) -> None:
        self.cap.release()


class ImageSource(Source):
    def __init__(self, paths: list[str], name: str, fps: float | None) -> None:
        if not paths:
            raise FapError(f"{name}: no images there ({', '.join(sorted(IMAGE_SUFFIXES))})")
        self.paths, self.name, self.fps, self.count = paths, name, fps or 30.0, len(paths)

    def __iter__(self):
        for i, path in enumerate(self.paths):
            frame = cv2.imread(path, cv2.IMREAD_COLOR)
            if frame is None:
                raise FapError(f"{path}: not an image OpenCV can read")
            yield i, frame


def open_source(spec: str, *, fps: float | None = None) -> Source:
    if spec == "synthetic" or spec.startswith("synthetic:"):
        return SyntheticSource(spec)
    if spec == "webcam" or spec.startswith("webcam:"):
        _, _, n = spec.partition(":")
        if n and not n.isdigit():
            raise FapError(f"a camera is webcam or webcam:N (N a number), got {spec!r}")
        return CaptureSource(int(n or 0), spec, True, fps)
    path = Path(spec)
    if path.is_dir():
        files = sorted(str(p) for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        return ImageSource(files, spec, fps)
    if any(ch in spec for ch in "*?["):
        files = sorted(p for p in glob.glob(spec) if os.path.splitext(p)[1].lower() in IMAGE_SUFFIXES)
        return ImageSource(files, spec, fps)
    if not path.exists():
        raise FapError(
            f"{spec}: no such file (a source is a video file, an image folder or glob, webcam[:N] or"
            " synthetic[:NAME])"
        )
    return CaptureSource(str(path), spec, False, fps)


class Paced(Source):
    """Any source played at its own frame rate, as a camera would deliver it (a live source)."""

    def __init__(self, inner: Source) -> None:
        self.inner = inner
        self.fps, self.name, self.count, self.live = inner.fps, inner.name, inner.count, True

    @property
    def sound(self):
        return self.inner.sound

    def __iter__(self):
        start = self.start = time.monotonic()
        for index, frame in self.inner:
            delay = start + index / self.fps - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            yield index, frame

    def close(self) -> None:
        self.inner.close()
