"""The Waters head written out as meshes: a glTF 2.0 animation, or one OBJ / PLY file per frame.

* ``-o anim.glb`` (or ``.gltf``): one scene, the head as it is drawn (the Waters face's parts),
  animated over the stream's time. A glTF file cannot say "these vertices, frame by frame", so the
  motion of each deforming part is compressed into morph targets: the frames' displacements from the
  neutral head are factored (SVD) and the fewest components kept that reproduce every vertex of every
  frame within :data:`TOLERANCE`; the animation then drives their weights, one key per frame. The
  eyeballs turn as nodes (rotation keys), the head's pose is the head node's rotation and translation.
  Everything Blender and three.js read: core glTF 2.0, no extensions.
* ``-o DIR/%05d.obj`` (or ``.ply``): every frame's posed head as one mesh, through trimesh, with its
  vertex colours.

Meshes are written in the frame of :attr:`players.mesh.FaceMesh.to_output` (metres for the project's own
head; a user's own units and place for theirs).
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import NamedTuple

import numpy as np

from fap.errors import FapError
from fap.frame import Frame
from fap.io import atomic_write
from fap.limits import shown

from .waters import WatersPlayer, vertex_normals

#: the largest error (in the face's working units, cm) a morph-target animation may leave at any vertex
TOLERANCE = 1e-3
MESH_SUFFIXES = (".obj", ".ply")
GLTF_SUFFIXES = (".glb", ".gltf")


def is_mesh_target(target: str | None) -> bool:
    return target is not None and Path(target).suffix.lower() in MESH_SUFFIXES + GLTF_SUFFIXES


def check_mesh_target(target: str) -> None:
    """A per-frame mesh output names its frames with a %d pattern (one file per frame)."""
    if Path(target).suffix.lower() in MESH_SUFFIXES:
        try:
            target % 0
        except TypeError:
            raise FapError(
                f"{target}: one mesh is written per frame: give a pattern such as DIR/%05d"
                f"{Path(target).suffix}"
            ) from None


def open_mesh_sink(target: str, fps: float, player: WatersPlayer):
    check_mesh_target(target)
    if Path(target).suffix.lower() in GLTF_SUFFIXES:
        return GltfAnimation(target, fps, player)
    return MeshFrames(target, player)


class Posed(NamedTuple):
    """One part of the head for a frame, every motion applied, in the output frame."""

    name: str
    points: np.ndarray
    faces: np.ndarray
    colours: np.ndarray


def posed(player: WatersPlayer, frame: Frame) -> list[Posed]:
    """A frame's parts with every motion applied, in the output frame."""
    out = []
    for part, (points, matrix) in zip(player.parts(), player.pose(frame), strict=True):
        m = player.mesh.to_output @ matrix
        out.append(Posed(part.name, points @ m[:3, :3].T + m[:3, 3], part.faces, part.colours))
    return out


class MeshFrames:
    """One mesh file per frame (the parts joined), named by the pattern and the frame's position."""

    def __init__(self, pattern: str, player: WatersPlayer) -> None:
        self.pattern, self.player, self.count = pattern, player, 0
        self.path = pattern
        self.report = ""

    def write(self, frame: Frame, t: float | None = None) -> None:
        import trimesh

        parts = posed(self.player, frame)
        offsets = np.cumsum([0] + [len(p.points) for p in parts[:-1]])
        mesh = trimesh.Trimesh(
            np.concatenate([p.points for p in parts]),
            np.concatenate([p.faces + o for p, o in zip(parts, offsets, strict=True)]),
            vertex_colors=np.concatenate([p.colours for p in parts]),
            process=False,  # keep every vertex where it is (a lip's twin vertices must stay apart)
        )
        path = Path(self.pattern % self.count)
        data = mesh.export(file_type=path.suffix[1:].lower())
        atomic_write(path, data.encode() if isinstance(data, str) else data)
        self.count += 1
        self.report = f"{self.count:,} mesh files"

    def close(self) -> None:
        pass


class GltfAnimation:
    """Frames collected, then written as one animated glTF scene when closed."""

    def __init__(self, path: str, fps: float, player: WatersPlayer) -> None:
        self.path, self.fps, self.player = path, fps, player
        self.times: list[float] = []
        self.shapes: dict[str, list[np.ndarray]] = {}
        self.turns: dict[str, list[np.ndarray]] = {}
        self.poses: list[np.ndarray] = []
        self.neutral = {p.name: p for p in player.parts()}
        self.report = ""

    def write(self, frame: Frame, t: float | None = None) -> None:
        self.times.append(len(self.times) / self.fps if t is None else t)
        frame = shown(frame)
        posed = self.player.pose(frame)
        self.poses.append(posed[0][1])  # the face's matrix: the head's pose
        for part, (points, _) in zip(self.player.parts(), posed, strict=True):
            if part.name.startswith("ball_"):  # an eyeball: its own turn, inside the head
                self.turns.setdefault(part.name, []).append(
                    self.player.eye_matrix(frame, part.name[-1])[:3, :3]
                )
            else:
                self.shapes.setdefault(part.name, []).append(points)

    def close(self) -> None:
        if not self.times:
            return
        data = glb_document(self)
        atomic_write(Path(self.path), data if self.path.lower().endswith(".glb") else _embedded(data))


# ------------------------------------------------------------------------------------- glTF writing


def morph_basis(frames: np.ndarray, neutral: np.ndarray, tol: float = TOLERANCE):
    """(targets K x V x 3, weights F x K, worst error): the fewest components of the frames'
    displacements from ``neutral`` (F x V x 3) that reproduce every vertex within ``tol``."""
    d = (frames - neutral).reshape(len(frames), -1)
    if not np.abs(d).max(initial=0.0) > tol:
        return np.zeros((0, *neutral.shape)), np.zeros((len(frames), 0)), float(np.abs(d).max(initial=0.0))
    u, s, vt = np.linalg.svd(d, full_matrices=False)
    lo, hi = 1, len(s)
    while lo < hi:  # the smallest rank whose worst vertex error is within tol
        k = (lo + hi) // 2
        if np.abs(d - (u[:, :k] * s[:k]) @ vt[:k]).max() <= tol:
            hi = k
        else:
            lo = k + 1
    k = lo
    # Weights within 0..1 (what Blender's shape keys take): each component scaled by its largest
    # weight, and one that swings both ways split into a target and its opposite.
    w = u[:, :k] * s[:k]
    scale = np.abs(w).max(0)
    scale[scale == 0] = 1.0
    w, targets = w / scale, vt[:k] * scale[:, None]
    negative = (w <= 0).all(0)
    w[:, negative] *= -1
    targets[negative] *= -1
    both = (w < 0).any(0)
    w = np.hstack([np.clip(w, 0, None), np.clip(-w[:, both], 0, None)])
    targets = np.vstack([targets, -targets[both]])
    error = float(np.abs(d - w @ targets).max())
    return targets.reshape(len(targets), *neutral.shape), w, error


def _normals(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals; a vertex no triangle uses (the mesh has a few) gets the face's forward axis, since
    glTF wants unit normals everywhere."""
    n = vertex_normals(points, faces)
    n[~(np.abs(n) > 0).any(1)] = (0.0, 0.0, 1.0)
    return n


def _srgb_to_linear(rgb: np.ndarray) -> np.ndarray:
    c = rgb / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _quaternion(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of rotation matrices (N x 3 x 3), signs kept continuous."""
    w = np.sqrt(np.clip(1 + r[:, 0, 0] + r[:, 1, 1] + r[:, 2, 2], 0, None)) / 2
    x = np.sqrt(np.clip(1 + r[:, 0, 0] - r[:, 1, 1] - r[:, 2, 2], 0, None)) / 2
    y = np.sqrt(np.clip(1 - r[:, 0, 0] + r[:, 1, 1] - r[:, 2, 2], 0, None)) / 2
    z = np.sqrt(np.clip(1 - r[:, 0, 0] - r[:, 1, 1] + r[:, 2, 2], 0, None)) / 2
    x = np.copysign(x, r[:, 2, 1] - r[:, 1, 2])
    y = np.copysign(y, r[:, 0, 2] - r[:, 2, 0])
    z = np.copysign(z, r[:, 1, 0] - r[:, 0, 1])
    q = np.stack([x, y, z, w], 1)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    flip = np.concatenate([[False], (q[1:] * q[:-1]).sum(1) < 0])
    return q * np.where(np.logical_xor.accumulate(flip), -1.0, 1.0)[:, None]


class _Builder:
    """The glTF document and its one binary buffer, accessor by accessor."""

    def __init__(self) -> None:
        self.doc: dict = {
            "asset": {"version": "2.0", "generator": "mpeg4-fap fap-play"},
            "scene": 0,
            "scenes": [{"nodes": []}],
            "nodes": [],
            "meshes": [],
            "materials": [
                {"name": "skin", "pbrMetallicRoughness": {"metallicFactor": 0.0, "roughnessFactor": 0.7}}
            ],
            "accessors": [],
            "bufferViews": [],
            "buffers": [],
            "animations": [],
        }
        self.blob = bytearray()

    def accessor(self, array: np.ndarray, kind: str, target: int | None = None, bounds: bool = False) -> int:
        dtype = np.uint32 if kind == "index" else np.float32
        a = np.ascontiguousarray(array, dtype)
        while len(self.blob) % 4:
            self.blob.append(0)
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": a.nbytes}
        if target is not None:
            view["target"] = target
        self.blob += a.tobytes()
        self.doc["bufferViews"].append(view)
        types = {1: "SCALAR", 3: "VEC3", 4: "VEC4"}
        width = 1 if a.ndim == 1 else a.shape[1]
        acc = {
            "bufferView": len(self.doc["bufferViews"]) - 1,
            "componentType": 5125 if kind == "index" else 5126,
            "count": len(a),
            "type": types[width],
        }
        if bounds:
            flat = a.reshape(len(a), -1)
            acc["min"] = flat.min(0).tolist()
            acc["max"] = flat.max(0).tolist()
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def node(self, node: dict, parent: int | None) -> int:
        self.doc["nodes"].append(node)
        index = len(self.doc["nodes"]) - 1
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(index)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(index)
        return index


def glb_document(anim: GltfAnimation) -> bytes:
    """The animation as a binary glTF (.glb) file."""
    b = _Builder()
    player, times = anim.player, np.array(anim.times, np.float32)
    to_output = player.mesh.to_output
    root = b.node({"name": "fap-head", "matrix": to_output.T.ravel().tolist()}, None)
    head = b.node({"name": "head"}, root)
    t_acc = b.accessor(times, "float", bounds=True)
    samplers: list[dict] = []
    channels: list[dict] = []

    def animate(node: int, path: str, values: np.ndarray) -> None:
        samplers.append({"input": t_acc, "output": b.accessor(values, "float"), "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})

    poses = np.array(anim.poses)
    if not np.allclose(poses, np.eye(4)):
        animate(head, "rotation", _quaternion(poses[:, :3, :3]))
        animate(head, "translation", poses[:, :3, 3])
    errors = []
    for name, part in anim.neutral.items():
        if name.startswith("ball_"):
            centre = player.mesh.eyes[name[-1]]["centre"]
            node = b.node({"name": name, "translation": centre.tolist()}, head)
            mesh = _mesh(b, name, part.points - centre, part.faces, part.colours)
            b.doc["nodes"][node]["mesh"] = mesh
            turns = np.array(anim.turns[name])
            if not np.allclose(turns, np.eye(3)):
                animate(node, "rotation", _quaternion(turns))
            continue
        frames = np.array(anim.shapes[name])
        targets, weights, error = morph_basis(frames, part.points)
        errors.append(error)
        normals = None
        if len(targets):  # normal offsets fitted to the same weights: shading follows the motion
            n0 = _normals(part.points, part.faces)
            dn = np.array([_normals(f, part.faces) for f in frames]) - n0
            normals = np.linalg.lstsq(weights, dn.reshape(len(frames), -1), rcond=None)[0]
            normals = normals.reshape(len(targets), -1, 3)
        mesh = _mesh(b, name, part.points, part.faces, part.colours, targets, normals)
        node = b.node({"name": name, "mesh": mesh}, head)
        if len(targets):
            animate(node, "weights", weights.ravel())
    if channels:
        b.doc["animations"].append({"name": "fap", "samplers": samplers, "channels": channels})
    else:
        del b.doc["animations"]
    anim.report = f"morph targets within {max(errors, default=0.0) * 1e4:.1f} µm of every frame"
    b.doc["buffers"].append({"byteLength": len(b.blob)})
    return _glb(b.doc, bytes(b.blob))


def _mesh(b: _Builder, name, points, faces, colours, targets=None, normals=None) -> int:
    attributes = {
        "POSITION": b.accessor(points, "float", 34962, bounds=True),
        "NORMAL": b.accessor(_normals(points, faces), "float", 34962),
        "COLOR_0": b.accessor(_srgb_to_linear(colours.astype(float)), "float", 34962),
    }
    primitive: dict = {
        "attributes": attributes,
        "indices": b.accessor(faces.ravel(), "index", 34963),
        "material": 0,
    }
    mesh: dict = {"name": name, "primitives": [primitive]}
    if targets is not None and len(targets):
        primitive["targets"] = [
            {"POSITION": b.accessor(t, "float", 34962, bounds=True), "NORMAL": b.accessor(n, "float", 34962)}
            for t, n in zip(targets, normals, strict=True)
        ]
        mesh["weights"] = [0.0] * len(targets)
        mesh["extras"] = {"targetNames": [f"{name}_{k}" for k in range(len(targets))]}
    b.doc["meshes"].append(mesh)
    return len(b.doc["meshes"]) - 1


def _glb(doc: dict, blob: bytes) -> bytes:
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text  # "JSON"
    chunks += struct.pack("<II", len(blob), 0x004E4942) + blob  # "BIN"
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


def _embedded(glb: bytes) -> bytes:
    """A .gltf: the same document as text, its buffer inline as a data URI."""
    n = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20 : 20 + n])
    blob = glb[20 + n + 8 :][: doc["buffers"][0]["byteLength"]]
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    return json.dumps(doc, indent=1).encode()
