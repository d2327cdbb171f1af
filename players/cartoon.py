"""The cartoon face (the seed's first face): layered polygons drawn back to front.

Components as in CharToon: each is a contour through control points; the control points tied to feature
points move exactly by FAP x FAPU (:mod:`players.deform`), the jaw carries the chin and the lower lip,
the inner lip contour follows the outer one. Order, back to front: face, cheeks, eye whites, irises and
pupils, eyelids (over the eyes), eyebrows, nose, lips, mouth opening. Anti-aliased, sub-pixel (cv2's
shift = 4).
"""

from __future__ import annotations

import cv2
import numpy as np

from fap.fapu import AU
from fap.frame import Frame

from .base import Player

SKIN, CHEEK, WHITE, IRIS, PUPIL = (
    (235, 200, 170),
    (240, 170, 160),
    (250, 250, 250),
    (70, 110, 150),
    (20, 20, 25),
)
LID_LINE, BROW, LIPS, MOUTH, NOSE, BACK = (
    (120, 80, 60),
    (80, 55, 40),
    (200, 80, 90),
    (70, 20, 30),
    (190, 140, 120),
    (40, 60, 80),
)
LAYERS = ("face", "cheeks", "eyes", "irises", "lids", "brows", "nose", "lips", "mouth")


def _catmull_rom(k: int, n: int, closed: bool) -> np.ndarray:
    """Weights (samples x k) of a uniform Catmull-Rom spline through k points, n samples per segment."""
    t = np.linspace(0, 1, n, endpoint=False)[:, None]
    basis = 0.5 * np.hstack(
        [-(t**3) + 2 * t**2 - t, 3 * t**3 - 5 * t**2 + 2, -3 * t**3 + 4 * t**2 + t, t**3 - t**2]
    )
    segments = k if closed else k - 1
    w = np.zeros((segments * n + (0 if closed else 1), k))
    for s in range(segments):
        idx = [s - 1, s, s + 1, s + 2]
        idx = [i % k for i in idx] if closed else [min(max(i, 0), k - 1) for i in idx]
        for col, i in enumerate(idx):
            w[s * n : (s + 1) * n, i] += basis[:, col]
    if not closed:
        w[-1, k - 1] = 1.0
    return w


class Contour:
    def __init__(self, ids: list[str], closed: bool, n: int = 6) -> None:
        self.ids, self.closed = ids, closed
        self.weights = _catmull_rom(len(ids), n, closed)


class CartoonPlayer(Player):
    name = "cartoon"
    turn_reach = np.radians(35)  # a drawing turned further folds its own outline

    def __init__(self, conformation=None, size=(640, 480)) -> None:
        super().__init__(conformation, size)
        c = Contour
        self.contours = {
            "face": c(
                ["2.1", "2.12", "2.14", "10.2", "11.2", "11.1", "11.3", "10.1", "2.13", "2.11"], True, 8
            ),
            "lips": c(["8.3", "8.5", "8.9", "8.1", "8.10", "8.6", "8.4", "8.8", "8.2", "8.7"], True, 6),
            "mouth": c(["2.4", "2.6", "2.2", "2.7", "2.5", "2.9", "2.3", "2.8"], True, 6),
            "brow_l": c(["4.1", "4.3", "4.5"], False, 8),
            "brow_r": c(["4.2", "4.4", "4.6"], False, 8),
            "eye_l": c(["3.7", "3.13", "3.1", "3.11", "3.3", "3.9"], True, 6),
            "eye_r": c(["3.12", "3.14", "3.2", "3.8", "3.4", "3.10"], True, 6),
            "lid_l": c(["3.7", "3.13", "3.1", "3.11"], False, 6),
            "lid_r": c(["3.12", "3.14", "3.2", "3.8"], False, 6),
            "low_l": c(["3.7", "3.9", "3.3", "3.11"], False, 6),
            "low_r": c(["3.12", "3.10", "3.4", "3.8"], False, 6),
            "nose": c(["9.1", "9.3", "9.2"], False, 6),
        }
        for contour in self.contours.values():
            contour.rows = np.array([self.index[k] for k in contour.ids])
        w, h = size
        self.background = np.empty((h, w, 3), np.uint8)
        self.background[:] = BACK
        self.order: list[str] = []  # the layers drawn, in order (tests check it)
        self._cheek_depth = float(
            (self.neutral[self.index["3.7"], 2] + self.neutral[self.index["3.12"], 2]) / 2
        )
        i = self.index
        # The outer eyelid points follow the lid centre (CharToon's dependent control points).
        self._lid_follow = [
            (i["3.13"], i["3.1"], 0.75),
            (i["3.14"], i["3.2"], 0.75),
            (i["3.9"], i["3.3"], 0.75),
            (i["3.10"], i["3.4"], 0.75),
        ]

    def control_points(self, frame: Frame, pose: bool = True) -> np.ndarray:
        pts = self.points(frame, pose=False)
        neutral = self.neutral
        for dep, lead, share in self._lid_follow:
            pts[dep] = neutral[dep] + share * (pts[lead] - neutral[lead])
        return self.posed(pts, frame) if pose else pts

    def _curve(self, px: np.ndarray, name: str) -> np.ndarray:
        c = self.contours[name]
        return c.weights @ px[c.rows]

    def silhouette(self, frame: Frame, unposed: np.ndarray) -> np.ndarray:
        """The outline of the turned head (pixels): the outline's curve posed (as the cheeks' profile:
        :meth:`Player.posed`), and its convex hull, since a turn can still cross the curve over itself
        where its points lie at different depths. Frontal, it is the outline itself."""
        curve = self.contours["face"].weights @ unposed[self.contours["face"].rows]
        px = self.to_pixels(self.posed(curve, frame))
        return cv2.convexHull(px.astype(np.float32))[:, 0].astype(float)

    def draw(self, frame: Frame) -> np.ndarray:
        img = self.background.copy()
        unposed = self.control_points(frame, pose=False)
        pts = self.posed(unposed, frame)
        px = self.to_pixels(pts)
        s = self.scale
        self.order = []

        def fill(poly, colour, layer):
            cv2.fillPoly(img, [np.round(poly * 16).astype(np.int32)], colour, cv2.LINE_AA, 4)
            if not self.order or self.order[-1] != layer:
                self.order.append(layer)

        def line(poly, colour, width, layer, closed=False):
            cv2.polylines(
                img,
                [np.round(poly * 16).astype(np.int32)],
                closed,
                colour,
                max(1, int(width)),
                cv2.LINE_AA,
                4,
            )
            if not self.order or self.order[-1] != layer:
                self.order.append(layer)

        pitch, yaw, _ = self.head_rotation(frame)
        turned = bool(pitch or yaw)
        # Turned, the outline's points (chin, jaw, ears, hair line) lie at different depths and their
        # projection crosses itself: the head's silhouette is drawn instead.
        outline = self.silhouette(frame, unposed) if turned else self._curve(px, "face")
        fill(outline, SKIN, "face")
        for cheek in ("5.1", "5.2"):
            c = px[self.index[cheek]]
            cv2.ellipse(
                img,
                (int(c[0] * 16), int(c[1] * 16)),
                (int(1.2 * s * 16), int(0.8 * s * 16)),
                0,
                0,
                360,
                CHEEK,
                -1,
                cv2.LINE_AA,
                4,
            )
        self.order.append("cheeks")
        neutral_px = self.to_pixels(self.posed(self.neutral.copy(), frame))
        for side in ("l", "r"):
            fill(self._curve(neutral_px, f"eye_{side}"), WHITE, "eyes")
        iris_r = 0.5 * self.fapu.IRISD0 * s
        for pupil_id, yaw_i, pitch_i, dilate_i in (("3.5", 22, 24, 28), ("3.6", 23, 25, 29)):
            c = px[self.index[pupil_id]].copy()
            v, m = frame.values, frame.mask
            eye_r = 1.2 * s  # eyeball radius
            if m[yaw_i]:
                c[0] += eye_r * np.sin(v[yaw_i] * AU)
            if m[pitch_i]:
                c[1] += eye_r * np.sin(v[pitch_i] * AU)
            pupil = iris_r / 3 + (v[dilate_i] * self.fapu.unit("IRISD") * s / 2 if m[dilate_i] else 0)
            cv2.circle(img, (int(c[0] * 16), int(c[1] * 16)), int(iris_r * 16), IRIS, -1, cv2.LINE_AA, 4)
            cv2.circle(
                img, (int(c[0] * 16), int(c[1] * 16)), int(max(pupil, 0.5) * 16), PUPIL, -1, cv2.LINE_AA, 4
            )
        self.order.append("irises")
        up = np.array([0, -1.2 * s])
        for side in ("l", "r"):
            lid = self._curve(px, f"lid_{side}")  # the upper lid's edge, where 3.1 / 3.2 now are
            fill(np.vstack([lid, lid[::-1] + up * 1.5]), SKIN, "lids")
            low = self._curve(px, f"low_{side}")
            fill(np.vstack([low, low[::-1] - up * 1.2]), SKIN, "lids")
            line(lid, LID_LINE, 0.12 * s, "lids")
        for side in ("l", "r"):
            line(self._curve(px, f"brow_{side}"), BROW, 0.35 * s, "brows")
        line(self._curve(px, "nose"), NOSE, 0.12 * s, "nose")
        fill(self._curve(px, "lips"), LIPS, "lips")
        mouth = self._curve(px, "mouth")
        fill(mouth, MOUTH, "mouth")
        line(mouth, MOUTH, 0.08 * s, "mouth", closed=True)
        if turned:  # what turned past the silhouette (a far cheek's blush, a far eye) is hidden by it
            img = self._inside(img, outline)
        return img

    def _inside(self, img: np.ndarray, outline: np.ndarray) -> np.ndarray:
        """``img`` within the outline (anti-aliased edge), the background beyond it."""
        x0, y0 = np.floor(outline.min(0)).astype(int).clip(0) - 2
        x1, y1 = np.ceil(outline.max(0)).astype(int) + 2
        x0, y0 = max(x0, 0), max(y0, 0)
        x1, y1 = min(x1, img.shape[1]), min(y1, img.shape[0])
        cover = np.zeros(img.shape[:2], np.uint8)
        cv2.fillPoly(cover, [np.round(outline * 16).astype(np.int32)], 255, cv2.LINE_AA, 4)
        out = self.background.copy()
        a = cover[y0:y1, x0:x1, None].astype(np.float32) / 255
        box = img[y0:y1, x0:x1].astype(np.float32)
        out[y0:y1, x0:x1] = (box * a + out[y0:y1, x0:x1] * (1 - a) + 0.5).astype(np.uint8)
        return out
