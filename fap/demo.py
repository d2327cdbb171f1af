"""A short built-in performance (blink, eyebrow raise, smile, speech-like jaw, head turn) for demos.

``python -m fap.demo OUT.fap`` writes it; ``examples/hello.fap`` in the repository was made this way.
"""

from __future__ import annotations

import sys

import numpy as np

from .frame import FapSequence, Frame
from .io import write


def hello_sequence(fps: int = 25, seconds: float = 4.0) -> FapSequence:
    t = np.arange(int(fps * seconds)) / fps

    def bump(centre: float, width: float) -> np.ndarray:
        return np.exp(-0.5 * ((t - centre) / width) ** 2)

    smile = bump(2.4, 0.5)
    jaw = 0.5 * (1 + np.sin(2 * np.pi * 3.0 * t)) * ((t > 0.8) & (t < 2.0))
    blink = bump(0.5, 0.06) + bump(3.3, 0.06)
    brows = bump(1.2, 0.3)
    curves = {
        "open_jaw": 300 * jaw,
        "lower_t_midlip": -60 * jaw,
        "raise_b_midlip": -250 * jaw,
        "stretch_l_cornerlip": 180 * smile,
        "stretch_r_cornerlip": 180 * smile,
        "raise_l_cornerlip": 150 * smile,
        "raise_r_cornerlip": 150 * smile,
        "close_t_l_eyelid": 1024 * blink,
        "close_t_r_eyelid": 1024 * blink,
        "raise_l_i_eyebrow": 200 * brows,
        "raise_r_i_eyebrow": 200 * brows,
        "raise_l_m_eyebrow": 160 * brows,
        "raise_r_m_eyebrow": 160 * brows,
        "head_yaw": 8000 * np.sin(2 * np.pi * t / seconds),
        "head_pitch": 3000 * bump(2.4, 0.6),
    }
    frames = [
        Frame.from_faps({name: float(np.rint(v[i])) for name, v in curves.items()}, index=i, time=i / fps)
        for i in range(len(t))
    ]
    return FapSequence(frames, fps=fps, name="hello")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python -m fap.demo OUT.fap")
    write(hello_sequence(), sys.argv[1])
