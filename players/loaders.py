"""A user's own face meshes for the Waters player: CANDIDE-3 (``.wfm``) and Waters' classic data.

Neither ships with the project (no licence to ship them). The layouts read here:

* CANDIDE-3 ``.wfm``: text; ``#`` comment lines; a ``# VERTEX LIST:`` section (a count, then one
  ``x y z`` per line) and a ``# FACE LIST:`` section (a count, then ``i j k``, 0-based); other sections
  (animation and shape units) are skipped.
* Waters' data: ``faceline.dat`` (a count, then ``x y z`` per line), ``index.dat`` (a count, then one
  triangle ``i j k`` per line, 1-based) and, optionally, ``muscle.dat`` (a count, then per muscle a name
  line followed by head ``x y z``, tail ``x y z``, and ``fs fe zone``: the origin, the insertion, the
  fall-off start and end and the zone angle in degrees).

A loaded mesh gets its feature points by construction-free matching: the default face is fitted to the
mesh's extent and each feature point goes to the nearest vertex. It has no mouth opening and no eyes of
its own unless the mesh has them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fap.errors import FapError

from .face import default_points
from .mesh import SKIN, FaceMesh
from .muscles import Linear


def _numbers(line: str) -> list[float]:
    return [float(t) for t in line.replace(",", " ").split()]


def load_candide(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    lines = Path(path).read_text().splitlines()
    sections: dict[str, list[str]] = {}
    current = None
    for line in lines:
        s = line.strip()
        if s.startswith("#"):
            current = s.lstrip("#").strip().upper().rstrip(":")
            sections[current] = []
        elif s and current is not None:
            sections[current].append(s)
    try:
        vertices = sections["VERTEX LIST"]
        faces = sections["FACE LIST"]
        nv, nf = int(vertices[0]), int(faces[0])
        points = np.array([_numbers(v)[:3] for v in vertices[1 : 1 + nv]], float)
        tris = np.array([[int(x) for x in _numbers(f)[:3]] for f in faces[1 : 1 + nf]], int)
    except (KeyError, IndexError, ValueError) as err:
        raise FapError(f"{path}: not a CANDIDE-3 .wfm file ({err})") from None
    _check(points, tris, path)
    return points, tris


def load_waters(faceline: str | Path, index: str | Path, muscles: str | Path | None = None):
    """(points, triangles, muscles) from Waters' classic data files."""
    try:
        v = [_numbers(x) for x in Path(faceline).read_text().split("\n") if x.strip()]
        points = np.array([r[:3] for r in v[1 : 1 + int(v[0][0])]], float)
        f = [_numbers(x) for x in Path(index).read_text().split("\n") if x.strip()]
        tris = np.array([[int(a) - 1 for a in r[:3]] for r in f[1 : 1 + int(f[0][0])]], int)
    except (IndexError, ValueError) as err:
        raise FapError(f"{faceline} / {index}: not Waters' face data ({err})") from None
    _check(points, tris, index)
    out = []
    if muscles is not None:
        lines = [x.strip() for x in Path(muscles).read_text().splitlines() if x.strip()]
        try:
            count, k = int(lines[0]), 1
            for _ in range(count):
                name = lines[k]
                k += 1
                nums: list[float] = []
                while len(nums) < 9:
                    nums += _numbers(lines[k])
                    k += 1
                head, tail = np.array(nums[0:3]), np.array(nums[3:6])
                length = float(np.linalg.norm(tail - head))
                fs, fe, zone = nums[6:9]
                out.append(Linear(name, head, tail, fs / length, fe / length, np.radians(zone)))
        except (IndexError, ValueError) as err:
            raise FapError(f"{muscles}: not Waters' muscle data ({err})") from None
    return points, tris, out


def _check(points: np.ndarray, tris: np.ndarray, source) -> None:
    if points.ndim != 2 or points.shape[1] != 3 or not len(points):
        raise FapError(f"{source}: no vertices")
    if len(tris) == 0 or tris.min() < 0 or tris.max() >= len(points):
        raise FapError(f"{source}: a triangle refers to a vertex that does not exist")


def mesh_from(points: np.ndarray, tris: np.ndarray) -> FaceMesh:
    """A FaceMesh for a user's mesh: fitted into the default face's frame; feature points: nearest vertex."""
    fp = default_points()
    ref = np.array([v for k, v in fp.items() if k not in ("7.1", "11.4", "10.1", "10.2")])
    lo, hi = points.min(0), points.max(0)
    rlo, rhi = ref.min(0), ref.max(0)
    scale = float(np.mean((rhi[:2] - rlo[:2]) / np.maximum(hi[:2] - lo[:2], 1e-9)))
    pts = (points - (lo + hi) / 2) * scale + (rlo + rhi) / 2
    feature = {}
    for pid, v in fp.items():
        if pid in ("7.1", "11.4", "10.1", "10.2"):
            continue
        feature[pid] = int(np.argmin(((pts[:, :2] - v[:2]) ** 2).sum(1)))
    colours = np.tile(SKIN, (len(pts), 1)).astype(np.uint8)
    return FaceMesh(pts, tris, colours, feature, np.zeros(0, int), np.zeros(0, int), generated=False)
