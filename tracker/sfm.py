"""Marker depths from the protocol's neutral head motion: rigid structure from motion.

While the face is neutral every marker is a fixed point on a rigid head, so the frames of the nod and
the turn are views of one rigid point set. Starting from the generic template, alternate: the head pose
of every frame from all 14 markers (``cv2.solvePnP``), then every marker's 3-D position from all frames
(linear triangulation, least squares). The result is expressed in the head frame of the still neutral
pose (x left, y up, z forward), at the template's scale (cm).
"""

from __future__ import annotations

import cv2
import numpy as np

from .geometry import HEAD_TO_CAMERA


def solve_pose(
    points: np.ndarray, pixels: np.ndarray, k: np.ndarray, guess=None
) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) with camera = R @ point + t."""
    obj = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 1, 3)
    img = np.ascontiguousarray(pixels, dtype=np.float64).reshape(-1, 1, 2)
    if guess is None:
        ok, rvec, tvec = cv2.solvePnP(
            obj, img, k, None, flags=cv2.SOLVEPNP_EPNP if len(points) >= 6 else cv2.SOLVEPNP_IPPE
        )
        ok, rvec, tvec = cv2.solvePnP(obj, img, k, None, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE)
    else:
        rvec, tvec = cv2.Rodrigues(guess[0])[0], guess[1].reshape(3, 1).copy()
        ok, rvec, tvec = cv2.solvePnP(obj, img, k, None, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE)
    return cv2.Rodrigues(rvec)[0], tvec.reshape(3)


def triangulate(poses, tracks: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Least-squares 3-D points (M x 3) from F poses and F x M x 2 pixel tracks."""
    kinv = np.linalg.inv(k)
    m = tracks.shape[1]
    a = np.zeros((m, 3, 3))
    b = np.zeros((m, 3))
    for (r, t), pix in zip(poses, tracks, strict=True):
        rays = np.column_stack([pix, np.ones(m)]) @ kinv.T  # camera-frame directions
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        # A point X lies on the ray when (I - d d^T)(R X + t) = 0: normal equations, summed over frames.
        proj = np.eye(3)[None] - rays[:, :, None] * rays[:, None, :]  # m x 3 x 3
        pr = proj @ r  # m x 3 x 3
        a += np.transpose(pr, (0, 2, 1)) @ pr
        b -= np.einsum("mji,mj->mi", pr, proj @ t)
    return np.linalg.solve(a, b[:, :, None])[:, :, 0]


def _align(points: np.ndarray, onto: np.ndarray) -> np.ndarray:
    """Rigid (no scale) Procrustes of ``points`` onto ``onto``: keeps the gauge of the iteration fixed."""
    pc, oc = points.mean(0), onto.mean(0)
    u, _, vt = np.linalg.svd((onto - oc).T @ (points - pc))
    d = np.sign(np.linalg.det(u @ vt))
    r = u @ np.diag([1, 1, d]) @ vt
    return (points - pc) @ r.T + oc


def estimate_structure(
    tracks: np.ndarray, k: np.ndarray, template: np.ndarray, still: int, iterations: int = 12
) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """Marker positions (head frame of the still pose, cm) from F x 14 x 2 neutral tracks; the first
    ``still`` frames are the still part. Also returns each frame's (R, t) for those points."""
    points = template.copy()
    poses = None
    for _ in range(iterations):
        if poses is None:
            first = solve_pose(points, tracks[0], k)
            poses = [first]
            for pix in tracks[1:]:
                poses.append(solve_pose(points, pix, k, poses[-1]))
        else:
            poses = [solve_pose(points, pix, k, pose) for pix, pose in zip(tracks, poses, strict=True)]
        points = _align(triangulate(poses, tracks, k), points)
    # Into the head frame of the still pose: its rotation is the identity there.
    r_still = _mean_rotation([p[0] for p in poses[:still]])
    head = points @ (HEAD_TO_CAMERA @ r_still).T
    head = _align_translation(head, template)
    poses = [
        solve_pose(head, pix, k, None if i == 0 else poses_i)
        for i, (pix, poses_i) in enumerate(zip(tracks, poses, strict=True))
    ]
    return head, poses


def _mean_rotation(rs: list[np.ndarray]) -> np.ndarray:
    u, _, vt = np.linalg.svd(sum(rs))
    return u @ np.diag([1, 1, np.sign(np.linalg.det(u @ vt))]) @ vt


def _align_translation(points: np.ndarray, template: np.ndarray) -> np.ndarray:
    return points - points.mean(0) + template.mean(0)
