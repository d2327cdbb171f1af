"""The tracker against the synthetic actor's ground truth: FAP and pose errors, lost and wrong markers."""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .head import POSE_FAPS, TRACKED_FAPS
from .sources import open_source
from .synthetic import SyntheticActor, actor
from .tracker import Tracker

EXPRESSION_FAPS = tuple(f for f in TRACKED_FAPS if f not in POSE_FAPS)


@dataclass
class Evaluation:
    performance: str
    method: str
    frames: int  # frames compared (all markers visible, and not within 5 frames of reappearing)
    rms: dict[int, float]  # per expression FAP, in FAPU
    overall: float
    pose_rms: tuple[float, float, float]  # pitch, yaw, roll, degrees
    max_rotation: float  # the largest head rotation of the compared frames, degrees
    max_pose_error: float  # the largest error of a reported pitch, yaw or roll, degrees
    wrong_markers: int  # found markers more than 3 px from the truth (a swap would show here)
    lost_frames: int
    reacquire: list[int] = field(default_factory=list)  # frames to find every marker again after hiding
    seconds: float = 0.0  # tracker time for the frames after initialisation
    tracked: int = 0
    focal: float = 0.0  # the focal length the tracker used (estimated or given), pixels


def evaluate(name: str, method: str = "3d", the_actor: SyntheticActor | None = None, **options) -> Evaluation:
    """Track a performance (``the_actor``, else the default actor performing ``name``) and compare
    every frame with its truth; ``options`` go to the :class:`Tracker` (``focal``, ``on_note``...)."""
    a = the_actor or actor(f"synthetic:{name}")
    tracker = Tracker(fps=a.fps, method=method, **options)
    errors, pose_errors, rotations = [], [], []
    wrong = 0
    hidden_until = -10
    reappeared_at = None
    reacquire: list[int] = []
    seconds, tracked = 0.0, 0
    for i in range(a.frames):
        image, truth = a.render(i)
        t = time.perf_counter()
        result = tracker.track(image, i)
        if result is None:
            continue
        seconds += time.perf_counter() - t
        tracked += 1
        if not truth.visible.all():
            hidden_until = i
            reappeared_at = None
            continue
        if hidden_until == i - 1:
            reappeared_at = i
        if reappeared_at is not None and result.found.all():
            reacquire.append(i - reappeared_at)
            reappeared_at = None
        dist = np.linalg.norm(result.markers - truth.markers, axis=1)
        wrong += int((result.found & (dist > 3.0)).sum())
        if i - hidden_until <= 5:
            continue
        errors.append([result.faps[f] - truth.faps[f] for f in EXPRESSION_FAPS])
        p = truth.pose
        pose_errors.append(np.subtract(result.pose, (p.pitch, p.yaw, p.roll)))
        rotations.append(max(abs(p.pitch), abs(p.yaw), abs(p.roll)))
    e = np.array(errors)
    rms = np.sqrt((e**2).mean(0))
    evaluation = Evaluation(
        name,
        method,
        len(e),
        dict(zip(EXPRESSION_FAPS, rms.round(2).tolist(), strict=True)),
        float(np.sqrt((e**2).mean())),
        tuple(np.sqrt((np.array(pose_errors) ** 2).mean(0)).round(3).tolist()),
        float(max(rotations)),
        float(np.abs(pose_errors).max()),
        wrong,
        tracker.lost_frames,
        reacquire,
        seconds,
        tracked,
    )
    evaluation.focal = float(tracker.k[0, 0])
    return evaluation


def evaluate_video(name: str, suffix: str = ".mp4", method: str = "3d") -> tuple[float, float]:
    """The performance written as a video (``.mp4``: lossy mp4v; ``.mkv``: lossless FFV1), read back
    through OpenCV and tracked: (RMS over the expression FAPs, worst FAP's RMS), in FAPU."""
    a = actor(f"synthetic:{name}")
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / f"take{suffix}")
        a.write(path)
        source = open_source(path)
        tracker = Tracker(fps=source.fps, method=method)
        errors = []
        for i, image in source:
            result = tracker.track(image, i)
            if result is not None:
                truth = a.truth(i)
                errors.append([result.faps[f] - truth.faps[f] for f in EXPRESSION_FAPS])
        source.close()
    e = np.array(errors)
    return float(np.sqrt((e**2).mean())), float(np.sqrt((e**2).mean(0)).max())
