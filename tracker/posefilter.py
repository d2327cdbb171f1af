"""A Kalman filter for the head's rotation: four nearly coplanar references at a distance leave the
pitch loose (it trades against a vertical shift), by degrees at 320x240, while a head turns smoothly.

Each frame's rotation is measured with its uncertainty (the pose fit's covariance times the pixels'
noise variance, which is estimated from the fit's residuals), and filtered with a constant angular
velocity model: where the markers pin the rotation (near cameras, large faces, the yaw) the filter
follows them; where they do not, it averages over frames. No delay for a steady turn.
"""

from __future__ import annotations

import cv2
import numpy as np

#: The head's angular acceleration the filter allows (radians / s^2, 1 sigma): a brisk nod or turn.
ACCELERATION = 6.0


class RotationFilter:
    def __init__(self, fps: float, neutral: np.ndarray) -> None:
        self.dt = 1.0 / fps
        self.neutral = neutral  # the neutral head-to-camera rotation
        self.state: np.ndarray | None = None  # 3 axes x (angle, rate); rotation vector of R R0^T
        self.cov = np.zeros((3, 2, 2))
        self.noise_var = 0.15**2  # the pixels' noise variance, estimated as it goes

    def relative(self, r: np.ndarray) -> np.ndarray:
        return cv2.Rodrigues(r @ self.neutral.T)[0].ravel()

    def absolute(self, v: np.ndarray) -> np.ndarray:
        return cv2.Rodrigues(np.asarray(v, float).reshape(3, 1))[0] @ self.neutral

    def update(self, r: np.ndarray, cov: np.ndarray, residual_var: float | None) -> np.ndarray:
        """The filtered rotation, given this frame's measured one and its (J^T J)^-1 (3 x 3, rotation
        part); ``residual_var``: this fit's residual variance per pixel coordinate, when it has any."""
        if residual_var is not None:
            self.noise_var = 0.95 * self.noise_var + 0.05 * max(residual_var, 0.03**2)
        z = self.relative(r)
        var = np.maximum(np.diag(cov) * self.noise_var, 1e-12)
        if self.state is None:
            self.state = np.column_stack([z, np.zeros(3)])
            self.cov[:] = np.diag([1.0, 1.0])[None] * var[:, None, None]
            return r
        dt = self.dt
        f = np.array([[1.0, dt], [0.0, 1.0]])
        g = np.array([0.5 * dt**2, dt])
        q = np.outer(g, g) * ACCELERATION**2
        x = self.state @ f.T  # predict, every axis at once
        p = f @ self.cov @ f.T + q
        s = p[:, 0, 0] + var  # innovation variance
        gain = p[:, :, 0] / s[:, None]  # 3 x 2
        x = x + gain * (z - x[:, 0])[:, None]
        p = p - gain[:, :, None] * p[:, 0, None, :]
        self.state, self.cov = x, p
        return self.absolute(x[:, 0])
