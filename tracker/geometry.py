"""The camera and projection; head rotations are :mod:`fap.pose`'s.

Head coordinates follow the FAP conventions: x toward the face's left, y up, z forward (out of the
face), in centimetres. The camera is OpenCV's (x right, y down, z into the scene); a face
looking at the camera has its +x on the image's right, so ``HEAD_TO_CAMERA = diag(1, -1, -1)``.
"""

from __future__ import annotations

import numpy as np

from fap.pose import angles, rotation

__all__ = ["HEAD_TO_CAMERA", "angles", "camera_matrix", "project", "rotation"]

HEAD_TO_CAMERA = np.diag([1.0, -1.0, -1.0])


def camera_matrix(width: int, height: int, focal: float | None = None) -> np.ndarray:
    """Intrinsics: the focal length in pixels (default 1.1 x the width, a webcam's ~50 degrees of view)
    and the principal point at the image centre."""
    f = 1.1 * width if focal is None else focal
    return np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1]], dtype=float)


def project(points_cam: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Pinhole projection of camera-frame points (N x 3) to pixels (N x 2)."""
    p = points_cam @ k.T
    return p[:, :2] / p[:, 2:3]
