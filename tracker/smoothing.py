"""Filters against tracking noise, per channel (FAP values or marker coordinates).

* :class:`Gaussian`: the seed's low-pass Gaussian. Streaming, it delays its output by ``3 sigma``
  frames (its half window): 3 frames (100 ms at 30 fps) for the default sigma of 1 frame.
* :class:`OneEuro`: causal and adaptive (Casiez et al. 2012): strong smoothing when the signal is
  still, little lag when it moves. No delay; for live sessions.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


class Gaussian:
    def __init__(self, sigma: float = 1.0) -> None:
        self.half = max(1, int(math.ceil(3 * sigma))) if sigma > 0 else 0
        x = np.arange(-self.half, self.half + 1)
        w = np.exp(-0.5 * (x / sigma) ** 2) if sigma > 0 else np.ones(1)
        self.weights = w / w.sum()
        self._window: deque = deque(maxlen=2 * self.half + 1)
        self._pending = 0  # frames in the window not yet given out

    @property
    def delay(self) -> int:
        return self.half

    def push(self, item, values: np.ndarray) -> list:
        """Add one frame; returns the (item, smoothed values) that became ready (delayed by ``delay``)."""
        self._window.append((item, np.asarray(values, float)))
        self._pending += 1
        if self._pending <= self.half:
            return []
        self._pending -= 1
        return [self._at(len(self._window) - 1 - self.half)]

    def flush(self) -> list:
        """The frames still held back, smoothed with what exists (the window is cut at the end)."""
        n = len(self._window)
        out = [self._at(i) for i in range(n - self._pending, n)]
        self._window.clear()
        self._pending = 0
        return out

    def _at(self, centre: int) -> tuple:
        items = list(self._window)
        lo, hi = max(0, centre - self.half), min(len(items), centre + self.half + 1)
        w = self.weights[lo - centre + self.half : hi - centre + self.half]
        stack = np.stack([v for _, v in items[lo:hi]])
        return items[centre][0], (w[:, None] * stack).sum(0) / w.sum()


class OneEuro:
    def __init__(
        self, fps: float, min_cutoff: float = 1.0, beta: float = 0.02, d_cutoff: float = 1.0
    ) -> None:
        self.rate = fps
        self.min_cutoff, self.beta, self.d_cutoff = min_cutoff, beta, d_cutoff
        self._x: np.ndarray | None = None
        self._dx: np.ndarray | None = None

    @property
    def delay(self) -> int:
        return 0

    def _alpha(self, cutoff) -> np.ndarray:
        tau = 1.0 / (2 * math.pi * cutoff)
        return 1.0 / (1.0 + tau * self.rate)

    def push(self, item, values: np.ndarray) -> list:
        x = np.asarray(values, float)
        if self._x is None:
            self._x, self._dx = x, np.zeros_like(x)
            return [(item, x)]
        dx = (x - self._x) * self.rate
        a_d = self._alpha(self.d_cutoff)
        self._dx = a_d * dx + (1 - a_d) * self._dx
        a = self._alpha(self.min_cutoff + self.beta * np.abs(self._dx))
        self._x = a * x + (1 - a) * self._x
        return [(item, self._x)]

    def flush(self) -> list:
        return []


class NoFilter:
    delay = 0

    def push(self, item, values):
        return [(item, np.asarray(values, float))]

    def flush(self):
        return []
