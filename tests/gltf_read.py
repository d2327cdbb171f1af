"""A small glTF 2.0 reader for the tests: the world-space vertices of every mesh node at a key frame of
the file's animation (node TRS, morph-target weights, the node hierarchy), read independently of the
writer so that what a viewer would show is checked."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

COMPONENTS = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def load(path: Path) -> tuple[dict, bytes]:
    data = Path(path).read_bytes()
    if data[:4] == b"glTF":
        n = struct.unpack_from("<I", data, 12)[0]
        doc = json.loads(data[20 : 20 + n])
        return doc, data[20 + n + 8 :]
    doc = json.loads(data)
    uri = doc["buffers"][0]["uri"]
    return doc, base64.b64decode(uri.split(",", 1)[1])


def accessor(doc: dict, blob: bytes, k: int) -> np.ndarray:
    acc = doc["accessors"][k]
    view = doc["bufferViews"][acc["bufferView"]]
    dtype = COMPONENTS[acc["componentType"]]
    width = WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    a = np.frombuffer(blob, dtype, acc["count"] * width, start)
    return a.reshape(acc["count"], width) if width > 1 else a


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def world_vertices(doc: dict, blob: bytes, key: int) -> dict[str, np.ndarray]:
    """Mesh node name -> its vertices in the scene's frame at key frame ``key`` of the first animation."""
    animated: dict[tuple[int, str], np.ndarray] = {}
    for anim in doc.get("animations", []):
        for ch in anim["channels"]:
            sampler = anim["samplers"][ch["sampler"]]
            times = accessor(doc, blob, sampler["input"])
            values = accessor(doc, blob, sampler["output"])
            per_key = len(values) // len(times)
            values = values.reshape(len(times), per_key, -1)[key]
            animated[(ch["target"]["node"], ch["target"]["path"])] = values.reshape(-1)

    def local(i: int) -> np.ndarray:
        node = doc["nodes"][i]
        if "matrix" in node:
            return np.array(node["matrix"], float).reshape(4, 4).T
        m = np.eye(4)
        t = animated.get((i, "translation"), node.get("translation", [0, 0, 0]))
        r = animated.get((i, "rotation"), node.get("rotation", [0, 0, 0, 1]))
        s = node.get("scale", [1, 1, 1])
        m[:3, :3] = _quat_matrix(np.asarray(r, float)) * np.asarray(s, float)
        m[:3, 3] = t
        return m

    out = {}

    def visit(i: int, parent: np.ndarray) -> None:
        node = doc["nodes"][i]
        m = parent @ local(i)
        if "mesh" in node:
            mesh = doc["meshes"][node["mesh"]]
            prim = mesh["primitives"][0]
            v = accessor(doc, blob, prim["attributes"]["POSITION"]).astype(float)
            weights = animated.get((i, "weights"), mesh.get("weights", []))
            for w, target in zip(weights, prim.get("targets", []), strict=True):
                v = v + w * accessor(doc, blob, target["POSITION"])
            out[node.get("name", str(i))] = v @ m[:3, :3].T + m[:3, 3]
        for c in node.get("children", []):
            visit(c, m)

    for i in doc["scenes"][doc.get("scene", 0)]["nodes"]:
        visit(i, np.eye(4))
    return out
