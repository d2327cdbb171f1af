"""A room's faces side by side: a fixed grid of panels (a video's size cannot change while it is
written), each with its performer's name under the face; an empty panel is dark."""

from __future__ import annotations

import math

import cv2
import numpy as np

LABEL = (235, 235, 235)
BAR = (40, 40, 40)
EMPTY = (18, 18, 18)
BAR_H = 24


class Mosaic:
    def __init__(self, panel: tuple[int, int], panels: int) -> None:
        self.panel = (panel[0], max(panel[1], BAR_H + 16))
        self.panels = panels
        self.columns = math.ceil(math.sqrt(panels))
        self.rows = math.ceil(panels / self.columns)

    @property
    def face(self) -> tuple[int, int]:
        """(width, height) of the face in a panel: above its name."""
        return self.panel[0], self.panel[1] - BAR_H

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the whole picture."""
        return self.panel[0] * self.columns, self.panel[1] * self.rows

    def compose(self, panels: dict[int, tuple[str, np.ndarray | None]]) -> np.ndarray:
        """An RGB image; ``panels`` maps a slot (0.. left to right, then down) to (label, face image or
        None while the face has not come)."""
        w, h = self.panel
        out = np.empty((h * self.rows, w * self.columns, 3), np.uint8)
        out[:] = EMPTY
        for slot, (label, image) in panels.items():
            r, c = divmod(slot, self.columns)
            cell = out[r * h : (r + 1) * h, c * w : (c + 1) * w]
            if image is not None:
                fh = h - BAR_H
                cell[:fh] = image if image.shape[:2] == (fh, w) else cv2.resize(image, (w, fh))
            cell[h - BAR_H :] = BAR
            cv2.putText(cell, label, (8, h - 7), cv2.FONT_HERSHEY_SIMPLEX, 0.55, LABEL, 1, cv2.LINE_AA)
        return out
