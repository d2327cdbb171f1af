"""Extract the face landmarker's canonical face mesh (468 vertices in cm, their UVs, 898 triangles) from
``geometry_pipeline_metadata_landmarks.binarypb`` inside ``tracker/data/face_landmarker.task`` into
``players/data/canonical_face.npz``, for the Waters face built on it (``players/canonical.py``).

The file is a protobuf (MediaPipe's GeometryPipelineMetadata): field 1 is the canonical mesh (a Mesh3d:
field 3 the vertex buffer, five floats x y z u v per vertex; field 4 the triangle indices), field 2 the
Procrustes landmark basis (not used here). Read with a minimal protobuf decoder, no protobuf package.

    python tools/make_canonical_face.py
"""

from __future__ import annotations

import struct
import zipfile
from pathlib import Path

import numpy as np

from tracker.landmarker import MODEL_PATH

OUT = Path(__file__).resolve().parent.parent / "players" / "data" / "canonical_face.npz"


def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i


def fields(data: bytes) -> list[tuple[int, int | bytes]]:
    """(field number, value) of a protobuf message: varints as ints, the rest as their bytes."""
    out, i = [], 0
    while i < len(data):
        key, i = _varint(data, i)
        number, kind = key >> 3, key & 7
        if kind == 0:
            value, i = _varint(data, i)
        elif kind == 2:
            size, i = _varint(data, i)
            value, i = data[i : i + size], i + size
        elif kind == 5:
            value, i = data[i : i + 4], i + 4
        elif kind == 1:
            value, i = data[i : i + 8], i + 8
        else:
            raise ValueError(f"protobuf wire type {kind} at byte {i}")
        out.append((number, value))
    return out


def canonical_mesh(model: Path = MODEL_PATH) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    data = zipfile.ZipFile(model).read("geometry_pipeline_metadata_landmarks.binarypb")
    mesh = fields(next(v for n, v in fields(data) if n == 1))
    floats = np.array([struct.unpack("<f", v)[0] for n, v in mesh if n == 3], np.float32).reshape(-1, 5)
    triangles = np.array([v for n, v in mesh if n == 4], np.int32).reshape(-1, 3)
    return floats[:, :3], floats[:, 3:], triangles


def main() -> int:
    vertices, uvs, triangles = canonical_mesh()
    np.savez_compressed(OUT, vertices=vertices, uvs=uvs, triangles=triangles)
    print(f"{OUT}: {len(vertices)} vertices, {len(triangles)} triangles")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
