"""Marker depths from the protocol's neutral head motion: rigid structure from motion.

While the face is neutral every marker is a fixed point on a rigid head, so the frames of the nod and
the turn are views of one rigid point set. Starting from the generic template, alternate: the head pose
of every frame from all 14 markers (``cv2.solvePnP``), then every marker's 3-D position from all frames
(linear triangulation, least squares). The result is expressed in the head frame of the still neutral
pose (x left, y up, z forward), at the template's scale (cm).
"""

from __future__ import annotations

from dataclasses import dataclass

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


# ------------------------------------------------------------------ bundle adjustment, focal length


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices of N x 3 vectors (N x 3 x 3)."""
    out = np.zeros((len(v), 3, 3))
    out[:, 0, 1], out[:, 0, 2] = -v[:, 2], v[:, 1]
    out[:, 1, 0], out[:, 1, 2] = v[:, 2], -v[:, 0]
    out[:, 2, 0], out[:, 2, 1] = -v[:, 1], v[:, 0]
    return out


def _residuals(rs, ts, points, f, centre, tracks, weight):
    cam = np.einsum("fij,mj->fmi", rs, points) + ts[:, None, :]  # F x M x 3
    uv = f * cam[..., :2] / cam[..., 2:3] + centre
    return cam, (uv - tracks) * weight[..., None]


def bundle_adjust(
    tracks: np.ndarray,
    found: np.ndarray,
    points: np.ndarray,
    poses: list[tuple[np.ndarray, np.ndarray]],
    k: np.ndarray,
    *,
    focal_free: bool = True,
    iterations: int = 40,
) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]], float, float]:
    """Levenberg-Marquardt over every frame's pose, every marker's 3-D place and (``focal_free``) the
    focal length, minimising the reprojection error of the ``found`` (F x M flags) pixels of ``tracks``
    (F x M x 2). Returns the points, the poses, the focal length and the RMS reprojection error (px).

    The focal length is observable because the head's depth relief changes the perspective as it nods
    and turns; the alternation of :func:`estimate_structure` cannot move it, a joint solve can. The
    gauge (the whole scene's rotation, translation and scale) is held by the damping; the caller puts
    the result into the head frame."""
    n_frames, n_points = tracks.shape[:2]
    rs = np.array([p[0] for p in poses], float)
    ts = np.array([p[1] for p in poses], float)
    pts = np.array(points, float)
    f = float(k[0, 0])
    centre = k[:2, 2]
    weight = found.astype(float)
    n_pose = 6 * n_frames
    cam, res = _residuals(rs, ts, pts, f, centre, tracks, weight)
    cost = float((res**2).sum())
    damping = 1e-3
    for _ in range(iterations):
        x, y, z = cam[..., 0], cam[..., 1], cam[..., 2]
        # d(u, v) / d(camera point): F x M x 2 x 3, weighted (a lost marker's residual is zero).
        dp = np.zeros((n_frames, n_points, 2, 3))
        dp[..., 0, 0] = f / z
        dp[..., 0, 2] = -f * x / z**2
        dp[..., 1, 1] = f / z
        dp[..., 1, 2] = -f * y / z**2
        dp *= weight[..., None, None]
        rotated = cam - ts[:, None, :]  # R X
        d_rot = -dp @ _skew(rotated.reshape(-1, 3)).reshape(n_frames, n_points, 3, 3)  # left update
        d_pts = dp @ rs[:, None]  # d / dX = dp R
        # The normal equations by blocks (each residual sees one frame's pose, one point and the focal
        # length), solved by the Schur complement on the structure (points, focal): milliseconds.
        j_pose = np.concatenate([d_rot, dp], axis=3)  # F x M x 2 x 6
        n_struct = 3 * n_points + (1 if focal_free else 0)
        j_struct = np.zeros((n_frames, n_points, 2, n_struct))
        idx = np.arange(n_points)
        for c in range(3):
            j_struct[:, idx, :, 3 * idx + c] = np.moveaxis(d_pts[..., c], 1, 0)
        if focal_free:  # parameter: log f
            j_struct[..., 0, -1] = f * x / z * weight
            j_struct[..., 1, -1] = f * y / z * weight
        jp = j_pose.reshape(n_frames, -1, 6)  # matrix products, not einsum: ten times as fast
        js = j_struct.reshape(n_frames, -1, n_struct)
        jpt = jp.transpose(0, 2, 1)
        u = jpt @ jp  # F x 6 x 6
        wb = jpt @ js  # F x 6 x S
        flat = js.reshape(-1, n_struct)
        v = flat.T @ flat  # S x S
        rf = res.reshape(n_frames, -1, 1)
        g_pose = (jpt @ rf)[..., 0]
        g_struct = flat.T @ res.reshape(-1)
        improved = False
        for _ in range(8):
            try:
                ud = u + damping * (
                    np.maximum(np.diagonal(u, axis1=1, axis2=2), 1e-9)[:, :, None] * np.eye(6)
                )
                vd = v + damping * np.diag(np.maximum(np.diag(v), 1e-9))
                u_inv = np.linalg.inv(ud)
                uw = u_inv @ wb  # F x 6 x S
                schur = vd - wb.reshape(-1, n_struct).T @ uw.reshape(-1, n_struct)
                rhs = -g_struct + uw.reshape(-1, n_struct).T @ g_pose.reshape(-1)
                d_struct = np.linalg.solve(schur, rhs)
                d_pose = -(u_inv @ g_pose[..., None])[..., 0] - uw @ d_struct
            except np.linalg.LinAlgError:
                damping *= 10
                continue
            step = np.concatenate([d_pose.ravel(), d_struct])
            w = step[:n_pose].reshape(n_frames, 6)
            new_rs = np.array([cv2.Rodrigues(v)[0] for v in w[:, :3]]) @ rs
            new_ts = ts + w[:, 3:]
            new_pts = pts + step[n_pose : n_pose + 3 * n_points].reshape(n_points, 3)
            new_f = f * float(np.exp(step[-1])) if focal_free else f
            new_cam, new_res = _residuals(new_rs, new_ts, new_pts, new_f, centre, tracks, weight)
            new_cost = float((new_res**2).sum())
            if new_cost < cost and (new_cam[..., 2] > 0).all():
                rs, ts, pts, f, cam, res = new_rs, new_ts, new_pts, new_f, new_cam, new_res
                done = cost - new_cost < 1e-7 * cost
                cost = new_cost
                damping = max(damping / 3, 1e-7)
                improved = True
                break
            damping *= 10
        if not improved or done:
            break
    rms = float(np.sqrt(cost / max(1, weight.sum() * 2)))
    return pts, list(zip(rs, ts, strict=True)), f, rms


@dataclass
class Structure:
    """What the protocol's neutral motion gave: the markers in the head frame of the still pose (cm),
    each used frame's pose, the camera, and how well they explain the tracks."""

    points: np.ndarray
    poses: list[tuple[np.ndarray, np.ndarray]]
    k: np.ndarray
    rms: float  # reprojection error, pixels
    focal_estimated: bool


#: The focal lengths an estimate may take, as multiples of the image width: outside, the motion did
#: not determine it (a webcam is 0.5-1.0; a zoomed or cropped video longer).
FOCAL_RANGE = (0.3, 4.0)


def reconstruct(
    tracks: np.ndarray,
    found: np.ndarray,
    k: np.ndarray,
    template: np.ndarray,
    still: int,
    *,
    focal_free: bool,
) -> Structure:
    """The markers' 3-D places (and, ``focal_free``, the focal length) from F x M neutral tracks whose
    first ``still`` frames are the still part; ``found`` (F x M) marks the pixels that were seen. The
    alternation of :func:`estimate_structure`, on the frames where every marker was seen, starts a
    joint bundle adjustment over every frame with at least 6 markers."""
    complete = found.all(1)
    start, _ = estimate_structure(tracks[complete], k, template, int(complete[:still].sum()), iterations=4)
    use = found.sum(1) >= 6
    tracks, found = tracks[use], found[use]
    poses = [solve_pose(start[f], pix[f], k) for pix, f in zip(tracks, found, strict=True)]
    points, poses, focal, rms = bundle_adjust(tracks, found, start, poses, k, focal_free=focal_free)
    low, high = (v * 2 * k[0, 2] for v in FOCAL_RANGE)
    estimated = focal_free and low <= focal <= high
    if focal_free and not estimated:  # not determined: keep the guess, fit the rest to it
        points, poses, focal, rms = bundle_adjust(tracks, found, start, poses, k, focal_free=False)
    k = k.copy()
    k[0, 0] = k[1, 1] = focal
    # The joint solve may drift along the scale gauge: back to the starting (template) scale.
    spread = np.sqrt(((start - start.mean(0)) ** 2).sum(1).mean())
    points = (points - points.mean(0)) * spread / np.sqrt(((points - points.mean(0)) ** 2).sum(1).mean())
    n_still = int(use[:still].sum())
    r_still = _mean_rotation([r for r, _ in poses[: max(1, n_still)]])
    head = _align_translation(points @ (HEAD_TO_CAMERA @ r_still).T, template)
    poses = [solve_pose(head[f], pix[f], k) for pix, f in zip(tracks, found, strict=True)]
    return Structure(head, poses, k, rms, estimated)


def _project(points: np.ndarray, r: np.ndarray, t: np.ndarray, k: np.ndarray) -> np.ndarray:
    cam = points @ r.T + t
    return cam[:, :2] / cam[:, 2:3] * k[0, 0] + k[:2, 2]


def pose_residuals(points, pixels, lines, r: np.ndarray, t: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The pose's residuals (pixels): the rigid points' x and y, each line marker's distance across
    the image of its line (see :func:`refine_pose`)."""
    starts, axes, seen_at = lines
    rigid = (_project(points, r, t, k) - pixels).ravel()
    a = _project(starts, r, t, k)
    d = _project(starts + axes, r, t, k) - a
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1, keepdims=True)
    return np.concatenate([rigid, ((seen_at - a) * normal).sum(1)])


def _project_jac(points: np.ndarray, r: np.ndarray, t: np.ndarray, f: float, centre: np.ndarray):
    """Pixels (N x 2) of head points under (R, t), and their derivatives (N x 2 x 6) by a small
    camera-frame rotation w (R -> exp(w) R) and by t."""
    rotated = points @ r.T
    cam = rotated + t
    x, y, z = cam[:, 0], cam[:, 1], cam[:, 2]
    uv = f * cam[:, :2] / cam[:, 2:3] + centre
    dp = np.zeros((len(points), 2, 3))
    dp[:, 0, 0] = dp[:, 1, 1] = f / z
    dp[:, 0, 2] = -f * x / z**2
    dp[:, 1, 2] = -f * y / z**2
    jac = np.concatenate([-dp @ _skew(rotated), dp], axis=2)
    return uv, jac


def refine_pose(
    points: np.ndarray,
    pixels: np.ndarray,
    k: np.ndarray,
    guess: tuple[np.ndarray, np.ndarray],
    lines: tuple[np.ndarray, np.ndarray, np.ndarray],
    *,
    fixed_rotation: bool = False,
    iterations: int = 3,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The head pose (R, t) from rigid points (``points`` M x 3, seen at ``pixels``) and from markers
    that move along one head axis only (``lines``: their neutral places N x 3, that axis N x 3, where
    they are seen N x 2): each of those must lie on the image of its line, which says nothing along
    the line and everything across it. The upper and lower lip's middles, which sit 1-2 cm in front of
    the rigid references, pin the yaw that four nearly coplanar references leave loose.

    Gauss-Newton from ``guess`` over a small rotation ``w`` (camera frame, R = exp(w) R_guess) and t;
    ``fixed_rotation``: t only. Also returns (J^T J)^-1 of the parameters (w, t) (t only when fixed):
    times the pixels' noise variance, their covariance."""
    starts, axes, seen_at = lines
    r, t = np.array(guess[0], float), np.array(guess[1], float)
    f, centre = float(k[0, 0]), k[:2, 2]
    cols = slice(3, 6) if fixed_rotation else slice(0, 6)
    normal_eq = np.eye(6)
    m_rigid, m_lines = len(points), len(starts)
    every = np.concatenate([points, starts, starts + axes])  # one projection for all three
    for _ in range(iterations):
        uv_all, j_all = _project_jac(every, r, t, f, centre)
        uv, a, b = np.split(uv_all, [m_rigid, m_rigid + m_lines])
        jr, ja, jb = np.split(j_all, [m_rigid, m_rigid + m_lines])
        d = b - a
        length = np.linalg.norm(d, axis=1, keepdims=True)
        n = np.column_stack([-d[:, 1], d[:, 0]]) / length
        m = d / length
        off = seen_at - a
        across = (off * n).sum(1)
        along = (off * m).sum(1)
        # d(across) = -n . da + off . dn, and dn = -m (m . J^T dd) / |d| ... along the line only:
        # off . dn = -(along / |d|) * (n . dd), with dd = db - da.
        dd = jb - ja
        j_line = -np.einsum("ni,nij->nj", n, ja) - (along / length[:, 0])[:, None] * np.einsum(
            "ni,nij->nj", n, dd
        )
        res = np.concatenate([(uv - pixels).ravel(), across])
        jac = np.concatenate([jr.reshape(-1, 6), j_line])[:, cols]
        normal_eq = jac.T @ jac
        delta = np.linalg.solve(normal_eq + 1e-12 * np.eye(len(normal_eq)), -jac.T @ res)
        if fixed_rotation:
            t = t + delta
        else:
            r = cv2.Rodrigues(delta[:3])[0] @ r
            t = t + delta[3:]
        if np.abs(delta).max() < 1e-7:
            break
    try:
        return r, t, np.linalg.inv(normal_eq)
    except np.linalg.LinAlgError:
        return r, t, np.linalg.pinv(normal_eq)
