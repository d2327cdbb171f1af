"""Portraits for the morph player: an image, its conformation points and its morph lines, in one small
JSON file beside the image.

    {"image": "portrait.png",                       # relative to the JSON file
     "points": {"8.1": [x, y], ...},                # feature points, in pixels (x right, y down)
     "lines": [["8.3", "8.1"], ...],                # morph lines: pairs of feature points
     "reach": 1.0}                                  # area of influence: reach x (0.6 length + 0.35 MW0)

``default_portrait()`` is the project's own: the synthetic actor's neutral face, without markers.
``propose(image)`` makes a file for a new portrait: the 14 markers when the image shows them (the
performer's neutral frame), else the face found by OpenCV's face detector with the default layout
fitted into it, written for the user to check and edit.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from fap.conformation import Conformation
from fap.errors import FapError
from fap.fapu import FAPU

from .face import complete_points, default_points

#: Morph lines between feature points: lips, lid edges, brows, nose, jaw and face outline (the outline
#: lines carry head motion; the nose lines hold the middle of the face).
LINES = [
    ["8.3", "8.5"], ["8.5", "8.1"], ["8.1", "8.6"], ["8.6", "8.4"],
    ["8.3", "8.7"], ["8.7", "8.2"], ["8.2", "8.8"], ["8.8", "8.4"],
    ["3.7", "3.1"], ["3.1", "3.11"], ["3.12", "3.2"], ["3.2", "3.8"],
    ["3.7", "3.3"], ["3.3", "3.11"], ["3.12", "3.4"], ["3.4", "3.8"],
    ["4.1", "4.3"], ["4.3", "4.5"], ["4.2", "4.4"], ["4.4", "4.6"],
    ["9.1", "9.3"], ["9.3", "9.2"], ["9.15", "9.3"],
    ["2.11", "2.1"], ["2.1", "2.12"], ["2.13", "2.11"], ["2.12", "2.14"],
    ["5.3", "5.1"], ["5.4", "5.2"], ["11.2", "11.1"], ["11.1", "11.3"],
]  # fmt: skip


@dataclass
class Portrait:
    image: np.ndarray  # RGB
    points: dict[str, np.ndarray]  # pixels
    lines: list[list[str]]
    reach: float = 1.0

    def conformation(self) -> Conformation:
        """The portrait's conformation in model units = pixels with y up (so its FAPU are in pixels),
        completed from the default face where the file gives no point; FAPU measured on that."""
        points = complete_points({k: np.array([v[0], -v[1], 0.0]) for k, v in self.points.items()})
        return Conformation.from_points(points, fapu=FAPU.from_points(points), name="portrait")


def load_portrait(path: str | Path) -> Portrait:
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
        image_path = path.parent / doc["image"]
        points = {k: np.array(v, float) for k, v in doc["points"].items()}
        lines = [list(pair) for pair in doc.get("lines", LINES)]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise FapError(f"{path}: not a portrait file ({err})") from None
    bgr = cv2.imread(str(image_path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise FapError(f"{path}: cannot read its image {image_path}")
    missing = sorted({p for pair in lines for p in pair} - set(points))
    if missing:
        raise FapError(f"{path}: its lines use points it does not give: {', '.join(missing)}")
    return Portrait(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), points, lines, float(doc.get("reach", 1.0)))


def save_portrait(portrait: Portrait, path: str | Path, image_name: str | None = None) -> None:
    path = Path(path)
    image_name = image_name or path.with_suffix(".png").name
    cv2.imwrite(str(path.parent / image_name), cv2.cvtColor(portrait.image, cv2.COLOR_RGB2BGR))
    doc = {
        "image": image_name,
        "points": {k: [round(float(v[0]), 2), round(float(v[1]), 2)] for k, v in portrait.points.items()},
        "lines": portrait.lines,
        "reach": portrait.reach,
    }
    path.write_text(json.dumps(doc, indent=1) + "\n")


def default_portrait() -> Portrait:
    """The project's own portrait (``players/data/portrait.json``), made by :func:`make_default`."""
    return load_portrait(resources.files("players").joinpath("data/portrait.json"))


def make_default(size: tuple[int, int] = (640, 480)) -> Portrait:
    """The synthetic actor's neutral face without markers, its feature points projected."""
    from tracker.synthetic import PERFORMANCES, Pose, SyntheticActor

    actor = SyntheticActor(
        PERFORMANCES["neutral"], width=size[0], height=size[1], depth_spread=0, face_spread=0
    )
    truth = actor.truth(0)
    truth.visible[:] = False  # no markers on the portrait
    img = actor._background.copy()
    actor._draw_face(img, truth)
    ids = sorted(default_points())
    head = np.array([default_points()[k] for k in ids])
    from tracker.geometry import project

    px = project(actor.points_cam({}, Pose(), head), actor.k)
    points = {k: px[i] for i, k in enumerate(ids) if k not in ("7.1", "11.4", "10.1", "10.2")}
    return Portrait(cv2.cvtColor(img, cv2.COLOR_BGR2RGB), points, LINES)


def propose(image_bgr: np.ndarray) -> tuple[Portrait, str]:
    """Points for a new portrait: from its 14 markers if it shows them, else from a face detector.
    Returns the portrait and how the points were found."""
    from tracker.tracker import Tracker, TrackingError

    rgb = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2RGB)
    base = default_points()
    try:
        t = Tracker()
        t.track(image_bgr, 0)
        markers = {m.feature_point: t.pos[i] for i, m in enumerate(t.layout.markers) if m.feature_point}
        # The markers stand for their feature points; the rest of the face is fitted to them.
        src = np.array([[base[k][0], -base[k][1]] for k in markers])
        dst = np.array(list(markers.values()))
        how = "from the 14 markers"
    except TrackingError:
        gray = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
        cascade = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_default.xml")
        faces = cascade.detectMultiScale(gray, 1.1, 5, minSize=(60, 60))
        if len(faces) == 0:
            raise FapError(  # noqa: B904 - the markers' absence is not the error's cause
                "no face found (neither the 14 markers nor a frontal face): mark the points by hand"
            )
        x, y, w, h = max(faces, key=lambda f: f[2] * f[3])
        # The detector's box runs about from the brows' top to the chin, across the cheeks.
        src = np.array([[base["5.4"][0], -base["4.3"][1] - 1.5], [base["5.3"][0], -base["2.1"][1]]])
        dst = np.array([[x + 0.1 * w, y + 0.05 * h], [x + 0.9 * w, y + h]], float)
        how = "from the face detector: check and edit them"
    m, _ = (
        cv2.estimateAffinePartial2D(src.astype(np.float32), dst.astype(np.float32))
        if len(src) > 2
        else (None, None)
    )
    if m is None:
        scale = (dst[1] - dst[0]) / np.where(np.abs(src[1] - src[0]) > 1e-9, src[1] - src[0], 1)
        m = np.array(
            [[scale[0], 0, dst[0, 0] - scale[0] * src[0, 0]], [0, scale[1], dst[0, 1] - scale[1] * src[0, 1]]]
        )
    points = {}
    for k, v in base.items():
        if k in ("7.1", "11.4", "10.1", "10.2"):
            continue
        points[k] = m[:, :2] @ np.array([v[0], -v[1]]) + m[:, 2]
    if how.startswith("from the 14"):
        points.update(markers)
    return Portrait(rgb, points, LINES), how
