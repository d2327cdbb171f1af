"""The synthetic actor: a face wearing the 14 markers, rendered under a scripted head pose and scripted
FAPs, with perspective and real depth, and the ground truth of every frame.

Every performance opens with the initialisation protocol (1 s still and neutral, then, still neutral, a
slow nod of about 8 degrees and a turn of about 12 degrees over 2 s); its own part follows. The actor's
head is the generic template with its own small differences (seeded), so a tracker that relied on the
template's depths alone would be measurably wrong.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from fap import AU, FapSequence, Frame
from fap.audio import Sound
from fap.conformation import Conformation
from fap.errors import FapError
from fap.expressions import EXPRESSIONS
from fap.generic_head import feature_points
from fap.high_level import VISEME_TARGETS
from fap.io import write as write_faps
from fap.speech import espeak
from fap.speech.coarticulation import SPEECH_FAPS, viseme_weights
from fap.speech.phones import Phone, Segment, viseme_segments
from fap.speech.voice import generated_voice

from .geometry import HEAD_TO_CAMERA, camera_matrix, project, rotation
from .head import PIVOT, POSE_FAPS, TEMPLATE_POINTS, TRACKED_FAPS, displacements_from_faps, fapu_from_markers
from .layout import NAMES

STILL_S, MOTION_S = 1.0, 2.0
PROTOCOL_S = STILL_S + MOTION_S
MARKER_RADIUS_CM = 0.3
#: Camera-frame translation of the head frame's origin at rest: the face about 51 cm from the camera.
REST = np.array([0.0, 1.0, 60.0])
#: The focal length the actor's camera has unless told otherwise, as a multiple of the image width.
DEFAULT_FOCAL = 1.1


@dataclass(frozen=True)
class HeadShape:
    """A head the actor can wear: the generic template stretched (``scale``: x, y) and its relief in
    front of the reference plane deepened (``relief``), the forehead references set back by
    ``forehead_back`` cm, then every marker moved by its own seeded jitter. The drawn face follows the
    same stretch, so the picture and the markers agree."""

    name: str
    description: str
    scale: tuple[float, float] = (1.0, 1.0)
    relief: float = 1.0
    forehead_back: float = 0.0

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Head-frame points (N x 3, cm) on this head (no jitter)."""
        out = np.asarray(points, dtype=float).copy()
        out[:, 0] *= self.scale[0]
        out[:, 1] *= self.scale[1]
        out[:, 2] = _REFERENCE_Z + self.relief * (out[:, 2] - _REFERENCE_Z)
        return out


#: The reference plane's depth on the template (the cheekbones' and the forehead's markers).
_REFERENCE_Z = float(TEMPLATE_POINTS[:4, 2].mean())
HEADS: dict[str, HeadShape] = {
    "a": HeadShape("a", "the generic head (with a few mm of its own)"),
    # Never tune the tracker to one head: this one is 12 % wider and 8 % shorter, its lips and brows
    # 40 % further in front of the reference plane, its forehead references 0.5 cm further back.
    "b": HeadShape("b", "a wider, shorter face with deeper relief", (1.12, 0.92), 1.4, 0.5),
}


@dataclass(frozen=True)
class Pose:
    """Head pose relative to the neutral one: degrees and centimetres."""

    pitch: float = 0.0
    yaw: float = 0.0
    roll: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0

    def faps(self) -> dict[int, float]:
        """FAPs 48-50 (head pitch, yaw, roll) in AU."""
        return {
            48: math.radians(self.pitch) / AU,
            49: math.radians(self.yaw) / AU,
            50: math.radians(self.roll) / AU,
        }


@dataclass(frozen=True)
class Occlusion:
    start: float  # seconds from the start of the performance's own part (negative: in the protocol)
    end: float
    markers: tuple[str, ...] | None = None  # None: every marker (something passes in front of the face)


@dataclass
class Performance:
    name: str
    description: str
    duration: float  # seconds after the protocol
    faps: Callable[[float], dict[int, float]]
    pose: Callable[[float], Pose]
    noise: float = 0.0  # sigma of Gaussian pixel noise
    blur: float = 0.0  # sigma of a Gaussian blur, pixels
    lighting: Callable[[float], float] = lambda t: 1.0  # of seconds from the part's start (< 0: protocol)
    occlusions: tuple[Occlusion, ...] = ()
    #: The performance's voice, if it has one: the sound of its own part (sample 0 at its start).
    voice: Callable[[], Sound] | None = None

    @property
    def total(self) -> float:
        return PROTOCOL_S + self.duration


# ------------------------------------------------------------------------------ script pieces


def _ramp(t: float, duration: float, edge: float = 0.5) -> float:
    """0 -> 1 over ``edge`` seconds, hold, -> 0 over the last ``edge`` seconds (smooth)."""
    u = min(t / edge, (duration - t) / edge, 1.0)
    return 0.0 if u <= 0 else 0.5 - 0.5 * math.cos(math.pi * u)


def _expression(kind: str, duration: float) -> Callable[[float], dict[int, float]]:
    target = EXPRESSIONS[kind]
    return lambda t: {f: v * _ramp(t, duration) for f, v in target.items()}


def _speech(t: float) -> dict[int, float]:
    """Syllable-like mouth motion at about 3.5 Hz."""
    syllable = 0.5 - 0.5 * math.cos(2 * math.pi * 3.5 * t)
    loud = 0.6 + 0.4 * math.sin(2 * math.pi * 0.7 * t)
    return {
        3: 260 * syllable * loud,
        51: -50 * math.sin(2 * math.pi * 2.1 * t),
        53: 70 * math.sin(2 * math.pi * 1.3 * t),
        54: 70 * math.sin(2 * math.pi * 1.3 * t + 0.3),
        59: 40 * math.sin(2 * math.pi * 0.9 * t),
        60: 40 * math.sin(2 * math.pi * 0.9 * t + 0.2),
    }


#: What ``synthetic:speech`` says, from ``SPEAK_AT`` seconds into its own part (after the fade-in).
SENTENCE = "Hello, this is the synthetic actor speaking to you."
SPEAK_AT = 0.6
#: The sentence's phones (ARPAbet, milliseconds) where espeak-ng is not installed: the timings espeak-ng
#: 1.51 (en-us, 160 words a minute) reported for it, rounded, so both machines see nearly the same face.
SCRIPT_MS = (
    ("HH", 55), ("AH", 55), ("L", 116), ("OW", 248), ("SIL", 188), ("DH", 47), ("IH", 61), ("S", 78),
    ("IH", 70), ("Z", 90), ("DH", 46), ("AH", 60), ("S", 78), ("IH", 61), ("N", 61), ("TH", 89),
    ("EH", 127), ("T", 44), ("IH", 121), ("K", 49), ("AE", 143), ("K", 101), ("T", 43), ("ER", 98),
    ("S", 91), ("P", 35), ("IY", 193), ("K", 59), ("IH", 73), ("NG", 114), ("T", 43), ("AH", 60),
    ("Y", 64), ("UW", 76),
)  # fmt: skip


@lru_cache(maxsize=1)
def spoken_sentence() -> tuple[Sound, tuple[Phone, ...], str]:
    """The actor's sentence: espeak-ng's voice and the phones it reports where espeak-ng is installed,
    else the built-in phones (:data:`SCRIPT_MS`) and a generated voice-like signal for them; and which."""
    if espeak.available():
        sound, phones = espeak.synthesize(SENTENCE, words_per_minute=160)
        return sound, tuple(phones), "espeak-ng"
    t, phones = 0.0, []
    for name, ms in SCRIPT_MS:
        phones.append(Phone(name, t, t + ms / 1000))
        t += ms / 1000
    return generated_voice(phones, t + 0.05), tuple(phones), "generated"


def _spoken_voice() -> Sound:
    sound, _, _ = spoken_sentence()
    return sound.shifted(SPEAK_AT)


@lru_cache(maxsize=1)
def _spoken_segments() -> list[Segment]:
    _, phones, _ = spoken_sentence()
    return viseme_segments([Phone(p.name, p.start + SPEAK_AT, p.end + SPEAK_AT) for p in phones])


def _spoken(t: float) -> dict[int, float]:
    """The jaw and lips of the sentence's visemes, coarticulated, ``t`` seconds into the performance."""
    shape = viseme_weights(_spoken_segments(), np.array([t]))[0] @ VISEME_TARGETS
    out = {f: float(shape[f - 1]) for f in SPEECH_FAPS}
    # One marker (MB) carries the lower lip: its one displacement is the jaw when down and FAP 52 when up,
    # never both (tracker.head), so the truth is written the same way (the visemes' lip lowering joins
    # the jaw, MNS both); otherwise the truth would hold what no marker can show.
    down = out[3] - out[52]
    out[3], out[52] = max(down, 0.0), max(-down, 0.0)
    return out


def _expressive(t: float) -> dict[int, float]:
    """Speech plus moving eyebrows and a smile that comes and goes: every tracked FAP varies."""
    out = _speech(t)
    brow = 150 * math.sin(2 * math.pi * 0.45 * t)
    out |= {31: brow, 32: 0.9 * brow, 33: 1.1 * brow, 34: brow, 35: 0.7 * brow, 36: 0.8 * brow}
    out |= {37: 50 * math.sin(2 * math.pi * 0.3 * t), 38: 45 * math.sin(2 * math.pi * 0.3 * t + 0.5)}
    smile = 90 * max(0.0, math.sin(2 * math.pi * 0.25 * t))
    out[53] += smile
    out[54] += smile
    out[59] += smile
    out[60] += smile
    return out


def _still(t: float) -> Pose:
    return Pose()


def _sway(t: float) -> Pose:
    """The small head motion of a person holding still on purpose (under a degree)."""
    return Pose(
        0.5 * math.sin(1.3 * t), 0.6 * math.sin(0.9 * t + 1), 0.3 * math.sin(0.7 * t), 0.3 * math.sin(0.5 * t)
    )


def _turn(limit: float) -> Callable[[float], Pose]:
    def pose(t: float) -> Pose:
        return Pose(
            0.6 * limit * math.sin(2 * math.pi * 0.23 * t),
            limit * math.sin(2 * math.pi * 0.17 * t),
            0.4 * limit * math.sin(2 * math.pi * 0.29 * t + 0.7),
            1.5 * math.sin(0.8 * t),
            0.8 * math.sin(0.6 * t),
        )

    return pose


def _translate(t: float) -> Pose:
    return Pose(
        0.4 * math.sin(1.1 * t),
        0.5 * math.sin(0.8 * t),
        0.3 * math.sin(0.6 * t),
        4.0 * math.sin(2 * math.pi * 0.2 * t),
        2.0 * math.sin(2 * math.pi * 0.15 * t),
        5.0 * math.sin(2 * math.pi * 0.1 * t),
    )


def _hard_pose(t: float) -> Pose:
    base = _turn(10)(t)
    # A fast turn: 20 degrees and back within half a second, at t = 2 s.
    swing = 20 * math.sin(math.pi * (t - 2.0) / 0.5) if 2.0 <= t <= 2.5 else 0.0
    return Pose(base.pitch, base.yaw + swing, base.roll, base.x, base.y, base.z)


def _hard_light(t: float) -> float:
    return 1.0 - 0.45 * _ramp(t - 0.5, 1.5, 0.4) + 0.25 * _ramp(t - 3.0, 1.5, 0.4)


PERFORMANCES: dict[str, Performance] = {}


def _add(p: Performance) -> None:
    PERFORMANCES[p.name] = p


_add(Performance("neutral", "a neutral face holding still", 3.0, lambda t: {}, _sway))
for _kind in EXPRESSIONS:
    _add(Performance(_kind, f"{_kind}, held for 2 s", 3.0, _expression(_kind, 3.0), _sway))
_add(
    Performance(
        "speech",
        f"saying {SENTENCE!r} (its voice: espeak-ng's, or a generated one without it)",
        5.0,
        _spoken,
        _sway,
        voice=_spoken_voice,
    )
)
_add(
    Performance(
        "nod",
        "nodding +-15 degrees while speaking",
        5.0,
        _speech,
        lambda t: Pose(pitch=15 * math.sin(2 * math.pi * 0.5 * t)),
    )
)
_add(
    Performance(
        "shake",
        "shaking the head +-15 degrees while speaking",
        5.0,
        _speech,
        lambda t: Pose(yaw=15 * math.sin(2 * math.pi * 0.5 * t)),
    )
)
_add(
    Performance(
        "tilt",
        "tilting the head +-15 degrees while speaking",
        5.0,
        _speech,
        lambda t: Pose(roll=15 * math.sin(2 * math.pi * 0.5 * t)),
    )
)
_add(
    Performance(
        "translate",
        "expressive, the head moving 4-5 cm but turning under 1 degree",
        8.0,
        _expressive,
        _translate,
    )
)
_add(Performance("turn15", "expressive, the head turning up to 15 degrees", 8.0, _expressive, _turn(15)))
_add(Performance("turn30", "expressive, the head turning up to 30 degrees", 8.0, _expressive, _turn(30)))
_add(
    Performance(
        "hard",
        "expressive under a lighting change, noise and blur, a fast 20-degree turn, the right lip corner"
        " hidden for 8 frames and every marker hidden for 10",
        5.0,
        _expressive,
        _hard_pose,
        noise=4.0,
        blur=0.8,
        lighting=_hard_light,
        occlusions=(Occlusion(1.0, 1.0 + 8 / 30, ("MR",)), Occlusion(3.5, 3.5 + 10 / 30)),
    )
)


def _rough_light(t: float) -> float:
    """A light that dims by 30 % and comes back during the protocol's still second and nod."""
    return 1.0 - 0.3 * _ramp(t + PROTOCOL_S - 0.3, 1.6, 0.4)


_add(
    Performance(
        "rough",
        "a rough start: noise, the light dimming during the protocol, BR3 hidden for 5 frames of the still"
        " second and ML for 4 frames of the nod; then speech while shaking the head 10 degrees",
        4.0,
        _speech,
        lambda t: Pose(yaw=10 * math.sin(2 * math.pi * 0.5 * t)),
        noise=3.0,
        lighting=_rough_light,
        occlusions=(
            Occlusion(0.4 - PROTOCOL_S, 0.4 - PROTOCOL_S + 5 / 30, ("BR3",)),
            Occlusion(1.4 - PROTOCOL_S, 1.4 - PROTOCOL_S + 4 / 30, ("ML",)),
        ),
    )
)
_add(
    Performance(
        "slide",
        "expressive, the head moving 4-5 cm in every direction without turning at all",
        6.0,
        _expressive,
        lambda t: Pose(0, 0, 0, *(vars(_translate(t))[k] for k in ("x", "y", "z"))),
    )
)


def protocol_pose(t: float) -> Pose:
    """The initialisation protocol: still, then a slow nod, then a slow turn (all neutral)."""
    if t < STILL_S:
        return Pose()
    u = (t - STILL_S) / (MOTION_S / 2)
    if u < 1:
        return Pose(pitch=8 * math.sin(math.pi * u))
    return Pose(yaw=12 * math.sin(math.pi * (u - 1)))


# ---------------------------------------------------------------------------------- rendering


@dataclass
class Truth:
    """What is true of one frame: the FAPs (tracked ones, pose in AU), the pose, the markers' pixels."""

    index: int
    time: float
    faps: dict[int, float]
    pose: Pose
    markers: np.ndarray  # 14 x 2 pixel centres (layout order)
    visible: np.ndarray  # 14 flags
    initialising: bool


@dataclass
class SyntheticActor:
    performance: Performance
    width: int = 640
    height: int = 480
    fps: float = 30.0
    seed: int = 0
    #: The actor's own head: how far its markers differ from the template (cm, z and x/y).
    depth_spread: float = 0.35
    face_spread: float = 0.1
    #: Which head (:data:`HEADS`): "a" the generic one, "b" another shape.
    shape: str = "a"
    #: The camera's focal length as a multiple of the image width (a webcam: 0.5-1.0; zoomed: more).
    focal: float = DEFAULT_FOCAL
    #: The head's distance from the camera (cm, to the head frame's origin; the face is ~9 cm nearer).
    #: None: the face at 51 cm x focal / 1.1, so it fills the same share of the picture at every focal
    #: length (a user frames their face), and a short focal length means a near face, strong perspective.
    distance: float | None = None
    marker_cm: float = MARKER_RADIUS_CM  # the markers' radius
    #: Sigma of Gaussian pixel noise on every frame, the protocol's too (added to the performance's own).
    noise: float = 0.0
    k: np.ndarray = field(init=False)
    head: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        if self.shape not in HEADS:
            raise FapError(f"no synthetic head {self.shape!r}; there are: {', '.join(HEADS)}")
        self.k = camera_matrix(self.width, self.height, self.focal * self.width)
        # The face (the markers' mean depth in front of the head's origin) keeps its distance x focal.
        face = float(TEMPLATE_POINTS[:, 2].mean())
        default = face + (REST[2] - face) * self.focal / DEFAULT_FOCAL
        distance = default if self.distance is None else self.distance
        self.rest = np.array([REST[0], REST[1], distance])
        rng = np.random.default_rng(self.seed)
        jitter = np.column_stack(
            [rng.normal(0, self.face_spread, (len(NAMES), 2)), rng.normal(0, self.depth_spread, len(NAMES))]
        )
        head = HEADS[self.shape]
        self.head = head.apply(TEMPLATE_POINTS) + jitter
        self.head[[NAMES.index("FL"), NAMES.index("FR")], 2] -= head.forehead_back
        self.fapu = fapu_from_markers(self.head)
        cv2.setRNGSeed(self.seed + 1)
        self._background = self._make_background()

    @property
    def frames(self) -> int:
        return int(round(self.performance.total * self.fps))

    def sound(self) -> Sound | None:
        """The performance's voice on the frames' clock (sample 0 is frame 0's instant: the protocol's
        seconds are silent), as long as the performance; None for a silent one."""
        if self.performance.voice is None:
            return None
        voice = self.performance.voice().shifted(PROTOCOL_S)
        return Sound(voice.segment(0, round(self.performance.total * voice.rate)), voice.rate)

    def _make_background(self) -> np.ndarray:
        y = np.linspace(0, 1, self.height)[:, None]
        x = np.linspace(0, 1, self.width)[None, :]
        base = np.stack([70 + 40 * y + 0 * x, 60 + 30 * y + 10 * x, 50 + 20 * x + 0 * y], axis=-1)
        return base.astype(np.uint8)

    def truth(self, index: int) -> Truth:
        t = index / self.fps
        body = t - PROTOCOL_S
        perf = self.performance
        if body < 0:
            pose, faps = protocol_pose(t), {}
        else:
            # The performance fades in over half a second: no jump after the protocol.
            onset = _ramp(body, float("inf"))
            p = perf.pose(body)
            pose = Pose(*(onset * v for v in (p.pitch, p.yaw, p.roll, p.x, p.y, p.z)))
            faps = {f: onset * v for f, v in perf.faps(body).items()}
        faps = {f: float(faps.get(f, 0.0)) for f in TRACKED_FAPS if f not in POSE_FAPS} | pose.faps()
        points = self.points_cam(faps, pose)
        visible = np.ones(len(NAMES), bool)
        for occ in perf.occlusions:
            if occ.start <= body < occ.end:
                for i, n in enumerate(NAMES):
                    if occ.markers is None or n in occ.markers:
                        visible[i] = False
        return Truth(index, t, faps, pose, project(points, self.k), visible, body < 0)

    def points_cam(self, faps: dict[int, float], pose: Pose, points: np.ndarray | None = None) -> np.ndarray:
        """Head-frame points (the markers by default, moved by the FAPs) in camera coordinates."""
        if points is None:
            points = self.head.copy()
            disp = displacements_from_faps(faps, self.fapu)
            points[:, :2] += disp
            mb = NAMES.index("MB")
            points[mb, 2] -= 0.15 * max(
                0.0, -disp[mb, 1]
            )  # an opening jaw swings the lower lip back a little
        r = rotation(math.radians(pose.pitch), math.radians(pose.yaw), math.radians(pose.roll))
        moved = (points - PIVOT) @ r.T + PIVOT
        return moved @ HEAD_TO_CAMERA.T + self.rest + np.array([pose.x, -pose.y, pose.z])

    def render(self, index: int) -> tuple[np.ndarray, Truth]:
        truth = self.truth(index)
        img = self.face(truth)
        self._draw_markers(img, truth)
        perf = self.performance
        body = truth.time - PROTOCOL_S
        if any(o.start <= body < o.end for o in perf.occlusions):
            self._draw_occluder(img, truth)
        light = perf.lighting(body)  # negative during the protocol: a performance may light that too
        if light != 1.0:
            img = cv2.convertScaleAbs(img, alpha=light)
        if perf.blur:
            img = cv2.GaussianBlur(img, (0, 0), perf.blur)
        sigma = math.hypot(perf.noise, self.noise)
        if sigma:
            noise = np.empty(img.shape, np.int16)
            cv2.randn(noise, 0, sigma)
            img = cv2.add(img, noise, dtype=cv2.CV_8U)
        return img, truth

    def __iter__(self) -> Iterator[tuple[np.ndarray, Truth]]:
        for i in range(self.frames):
            yield self.render(i)

    def face(self, truth: Truth) -> np.ndarray:
        """The frame's face without its markers (BGR): the background and the drawn face, before any
        occluder, lighting change, blur or noise."""
        img = self._background.copy()
        self._draw_face(img, truth)
        return img

    def project_points(self, points: np.ndarray, pose: Pose | None = None) -> np.ndarray:
        """Head-frame points (N x 3, cm) of the generic head, put on this actor's head shape, turned by
        the pose (none by default), in pixels (N x 2)."""
        return project(self.points_cam({}, pose or Pose(), HEADS[self.shape].apply(points)), self.k)

    # -- drawing: a plain face around the markers, then the markers (round, shaded)

    def _px(self, pts: np.ndarray) -> np.ndarray:
        return np.round(pts * 16).astype(np.int32)  # 4 fractional bits for cv2's shift=4

    def _on_head(self, truth: Truth, points: np.ndarray) -> np.ndarray:
        """Head-frame points, posed and projected, as cv2's fixed-point pixels."""
        return self._px(self.project_points(points, truth.pose))

    def _draw_face(self, img: np.ndarray, truth: Truth) -> None:
        faps, ens = truth.faps, self.fapu.unit("ENS")
        a = np.linspace(0, 2 * math.pi, 48, endpoint=False)

        def ellipse(cx, cy, rx, ry, z):
            return np.column_stack([cx + rx * np.cos(a), cy + ry * np.sin(a), np.full_like(a, z)])

        aa = cv2.LINE_AA
        cv2.fillPoly(img, [self._on_head(truth, ellipse(0, 1.2, 7.3, 10.5, 6.5))], (150, 175, 215), aa, 4)
        for side in (1, -1):
            eye, pupil = ellipse(side * 3.1, 2.5, 1.2, 0.55, 8.4), ellipse(side * 3.1, 2.5, 0.45, 0.45, 8.5)
            cv2.fillPoly(img, [self._on_head(truth, eye)], (235, 235, 235), aa, 4)
            cv2.fillPoly(img, [self._on_head(truth, pupil)], (60, 40, 30), aa, 4)
            brow = np.array([[side * 1.2, 3.6, 9.0], [side * 2.9, 3.95, 8.7], [side * 4.5, 3.6, 8.1]])
            brow[:, 1] += faps.get(31 if side > 0 else 32, 0) * ens * np.array([1, 0.5, 0])
            brow[:, 1] += faps.get(33 if side > 0 else 34, 0) * ens * np.array([0, 1, 0.3])
            cv2.polylines(img, [self._on_head(truth, brow)], False, (50, 60, 80), 3, aa, 4)
        nose = np.array(
            [[0, 2.0, 9.5], [0, -0.6, 11.0], [0.9, -1.4, 9.8], [-0.9, -1.4, 9.8], [0, -0.6, 11.0]]
        )
        cv2.polylines(img, [self._on_head(truth, nose)], False, (110, 130, 175), 2, aa, 4)
        mouth = [NAMES.index(n) for n in ("ML", "MT", "MR", "MB")]
        cv2.fillPoly(img, [self._px(truth.markers[mouth])], (70, 60, 160), aa, 4)  # the lip markers' quad

    def _draw_markers(self, img: np.ndarray, truth: Truth) -> None:
        cam = self.points_cam(truth.faps, truth.pose)
        f = self.k[0, 0]
        for (u, v), z, seen in zip(truth.markers, cam[:, 2], truth.visible, strict=True):
            if not seen:
                continue
            r = f * self.marker_cm / z
            if r < _SMALL_MARKER_PX:
                _draw_small_marker(img, u, v, r)
                continue
            c = (int(round(u * 16)), int(round(v * 16)))
            for frac, colour in _MARKER_SHADES:
                cv2.circle(img, c, int(round(r * frac * 16)), colour, -1, cv2.LINE_AA, 4)

    def _draw_occluder(self, img: np.ndarray, truth: Truth) -> None:
        hidden = truth.markers[~truth.visible]
        lo = hidden.min(axis=0) - 14
        hi = hidden.max(axis=0) + 14
        cv2.rectangle(img, (int(lo[0]), int(lo[1])), (int(hi[0]), int(hi[1])), (120, 135, 160), -1)

    # -- ground truth files

    def ground_truth(self) -> FapSequence:
        """The true FAPs of every frame after the protocol, as a FAP sequence (with the true FAPU)."""
        frames = []
        for i in range(self.frames):
            t = self.truth(i)
            if not t.initialising:
                frames.append(Frame.from_faps(t.faps, index=i, time=t.time))
        return FapSequence(
            frames, fps=self.fps, name=self.performance.name, conformation=Conformation(self.fapu)
        )

    def write(self, video: str, *, truth: str | None = None) -> int:
        """Write the performance as a video (.mkv: lossless FFV1; .mp4: mp4v) and, beside it, the truth:
        ``NAME.truth.jsonl`` (FAPs) and ``NAME.pose.json`` (pose and marker pixels per frame)."""
        fourcc = cv2.VideoWriter_fourcc(*("FFV1" if video.endswith(".mkv") else "mp4v"))
        out = cv2.VideoWriter(video, fourcc, self.fps, (self.width, self.height))
        if not out.isOpened():
            raise OSError(f"cannot write the video {video}")
        poses = []
        for img, t in self:
            out.write(img)
            poses.append({"index": t.index, "pose": vars(t.pose), "markers": t.markers.round(3).tolist()})
        out.release()
        stem = Path(truth) if truth else Path(video).with_suffix("")
        write_faps(self.ground_truth(), str(stem) + ".truth.jsonl")
        Path(str(stem) + ".pose.json").write_text(json.dumps(poses))
        return self.frames


#: The options a source spec may give the actor after its performance's name, with their types.
SPEC_OPTIONS: dict[str, Callable[[str], object]] = {
    "head": str,
    "focal": float,
    "distance": float,
    "marker": float,
    "noise": float,
    "size": lambda text: tuple(int(v) for v in text.lower().split("x")),
    "seed": int,
}


#: A marker's shades, from its rim inwards: (share of the radius, BGR).
_MARKER_SHADES = ((1.0, (0, 150, 0)), (0.7, (40, 215, 40)), (0.35, (130, 255, 130)))
#: Markers smaller than this radius (pixels) are drawn by their exact coverage of each pixel (8 x 8
#: samples a pixel), as a camera sees them: an antialiased circle of cv2 covers at least 3 x 3 pixels,
#: so a marker 2 px across would look like one 3 px across.
_SMALL_MARKER_PX = 2.0
_SAMPLES = 8


def _draw_small_marker(img: np.ndarray, u: float, v: float, r: float) -> None:
    h, w = img.shape[:2]
    x0, y0 = int(math.floor(u - r)) - 1, int(math.floor(v - r)) - 1
    x1, y1 = int(math.ceil(u + r)) + 2, int(math.ceil(v + r)) + 2
    if x0 < 0 or y0 < 0 or x1 > w or y1 > h:
        return
    sub = (np.arange(_SAMPLES) + 0.5) / _SAMPLES - 0.5  # pixel centres at integer coordinates
    xs = (np.arange(x0, x1)[:, None] + sub[None]).ravel()
    ys = (np.arange(y0, y1)[:, None] + sub[None]).ravel()
    d = np.hypot(xs[None, :] - u, ys[:, None] - v) / r  # (rows x samples) x (cols x samples)
    colour = np.zeros((*d.shape, 3))
    cover = np.zeros(d.shape)
    for frac, shade in _MARKER_SHADES:  # the rim first, inner shades painted over it
        inside = d <= frac
        colour[inside] = shade
        cover[inside] = 1.0
    n = _SAMPLES
    rows, cols = y1 - y0, x1 - x0
    colour = colour.reshape(rows, n, cols, n, 3).sum((1, 3)) / n**2
    cover = cover.reshape(rows, n, cols, n).mean((1, 3))
    patch = img[y0:y1, x0:x1].astype(float)
    img[y0:y1, x0:x1] = np.round(colour + (1 - cover[..., None]) * patch).astype(np.uint8)


def actor(spec: str = "synthetic", **kwargs) -> SyntheticActor:
    """``synthetic``, ``synthetic:NAME`` (a performance name) or ``synthetic:NAME,OPTION=VALUE,...`` to
    an actor. Options: ``head`` (a or b), ``focal`` (x the width), ``distance`` (cm), ``marker`` (marker
    radius, cm), ``noise`` (pixel sigma), ``size`` (WxH), ``seed``; keyword arguments override them."""
    _, _, rest = spec.partition(":")
    name, *options = rest.split(",") if rest else [""]
    name = name or "turn15"
    if name not in PERFORMANCES:
        raise FapError(f"no synthetic performance {name!r}; there are: {', '.join(PERFORMANCES)}")
    given: dict[str, object] = {}
    for option in options:
        key, _, value = option.partition("=")
        if key not in SPEC_OPTIONS:
            raise FapError(f"{spec}: no actor option {key!r}; there are: {', '.join(SPEC_OPTIONS)}")
        try:
            given[key] = SPEC_OPTIONS[key](value)
            if key == "size" and len(given[key]) != 2:
                raise ValueError(value)
        except ValueError:
            raise FapError(f"{spec}: {key}={value!r} is not a valid value") from None
    renamed = {"head": "shape", "marker": "marker_cm"}
    args = {renamed.get(k, k): v for k, v in given.items()}
    if "size" in args:
        args["width"], args["height"] = args.pop("size")
    return SyntheticActor(PERFORMANCES[name], **(args | kwargs))


def neutral_picture(size: tuple[int, int] = (640, 480)) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The generic head's neutral face as the actor draws it, facing the camera, without markers (BGR),
    and every feature point of the generic head projected into it (id -> pixel x, y): what the players'
    default portrait is made from (``tools/make_portrait.py``)."""
    # No spread: the actor's head is the template itself, so the drawn lips sit on the generic head's.
    a = SyntheticActor(PERFORMANCES["neutral"], width=size[0], height=size[1], depth_spread=0, face_spread=0)
    head = feature_points()
    ids = sorted(head)
    px = a.project_points(np.array([head[k] for k in ids]))
    return a.face(a.truth(0)), {k: px[i] for i, k in enumerate(ids)}


def main(argv: list[str] | None = None) -> int:
    """``python -m tracker.synthetic NAME OUT.mkv``: write a performance as a video, with its truth beside."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print(
            f"usage: python -m tracker.synthetic NAME OUT.mkv   (NAME: {', '.join(PERFORMANCES)})",
            file=sys.stderr,
        )
        return 2
    frames = actor(f"synthetic:{args[0]}").write(args[1])
    print(f"wrote {frames} frames to {args[1]} (truth: .truth.jsonl and .pose.json beside it)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
