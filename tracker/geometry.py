"""Rotations, the camera, projection.

Head coordinates follow the FAP conventions: x toward the face's left, y up, z forward (out of the
face), in centimetres. Head rotations: pitch about +x (positive = chin down), yaw about +y (positive =
toward the face's left), roll about +z (positive = toward the face's right), composed as
``R = Ry(yaw) Rx(pitch) Rz(roll)``. The camera is OpenCV's (x right, y down, z into the scene); a face
looking at the camera has its +x on the image's right, so ``HEAD_TO_CAMERA = diag(1, -1, -1)``.
"""

from __future__ import annotations

import math

import numpy as np

HEAD_TO_CAMERA = np.diag([1.0, -1.0, -1.0])


def rotation(pitch: float, yaw: float, roll: float) -> np.ndarray:
    """Head rotation matrix from angles in radians."""
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    cr, sr = math.cos(roll), math.sin(roll)
    rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    return ry @ rx @ rz


def angles(r: np.ndarray) -> tuple[float, float, float]:
    """(pitch, yaw, roll) in radians of a head rotation matrix (the inverse of :func:`rotation`)."""
    pitch = math.asin(max(-1.0, min(1.0, -r[1, 2])))
    yaw = math.atan2(r[0, 2], r[2, 2])
    roll = math.atan2(r[1, 0], r[1, 1])
    return pitch, yaw, roll


def camera_matrix(width: int, height: int, focal: float | None = None) -> np.ndarray:
    """Intrinsics: the focal length in pixels (default 1.1 x the width, a webcam's ~50 degrees of view)
    and the principal point at the image centre."""
    f = 1.1 * width if focal is None else focal
    return np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1]], dtype=float)


def project(points_cam: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Pinhole projection of camera-frame points (N x 3) to pixels (N x 2)."""
    p = points_cam @ k.T
    return p[:, :2] / p[:, 2:3]
