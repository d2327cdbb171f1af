"""The Waters head written out as meshes: a glTF animation, one OBJ / PLY per frame, a user's own head."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh

from fap.frame import FapSequence, Frame
from fap.io import write
from players.export import TOLERANCE, posed
from players.loaders import load_head
from players.waters import WatersPlayer

from . import gltf_read
from .test_cli import run

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT.parent / "shared" / "corpus" / "fba"

#: a short performance that moves every part: jaw, smile, brows, a blink, eyeballs, a head turn
SCRIPT = [
    {},
    {3: 600.0},
    {3: 300.0, 12: 200.0, 13: 200.0, 31: 150.0, 32: 150.0},
    {19: 1024.0, 20: 1024.0, 21: -200.0, 22: -200.0},
    {23: 40000.0, 24: 40000.0, 25: -20000.0, 26: -20000.0},
    {48: 20000.0, 49: -30000.0, 50: 10000.0, 3: 400.0},
    {},
]


def performance(path: Path) -> list[Frame]:
    frames = [Frame.from_faps(f, index=n) for n, f in enumerate(SCRIPT)]
    write(FapSequence(frames, fps=10.0), path)
    return frames


def joined(parts) -> np.ndarray:
    return np.concatenate([p.points for p in parts])


def test_a_gltf_animation_shows_every_frame_as_the_player_has_it(tmp_path):
    frames = performance(tmp_path / "s.fap")
    r = run("fap-play", tmp_path / "s.fap", "--model", "waters", "-o", tmp_path / "a.glb")
    assert r.returncode == 0, r.stderr
    assert b"morph targets within" in r.stderr
    doc, blob = gltf_read.load(tmp_path / "a.glb")
    player = WatersPlayer()
    times = gltf_read.accessor(doc, blob, doc["animations"][0]["samplers"][0]["input"])
    assert np.allclose(times, np.arange(len(frames)) / 10.0)
    for key, frame in enumerate(frames):
        shown = gltf_read.world_vertices(doc, blob, key)
        for part in posed(player, frame):
            # metres in the file; the morph targets' own tolerance plus float32 rounding
            assert np.abs(shown[part.name] - part.points).max() < TOLERANCE * 0.01 + 1e-6, (key, part.name)
    # the same document as text, its buffer inline
    r = run("fap-play", tmp_path / "s.fap", "--model", "waters", "-o", tmp_path / "a.gltf", "-q")
    assert r.returncode == 0, r.stderr
    doc2, blob2 = gltf_read.load(tmp_path / "a.gltf")
    assert doc2["accessors"] == doc["accessors"] and blob2 == blob[: len(blob2)]


def test_the_gltf_file_loads_with_trimesh_and_passes_khronos_validator(tmp_path):
    performance(tmp_path / "s.fap")
    assert (
        run("fap-play", tmp_path / "s.fap", "--model", "waters", "-o", tmp_path / "a.glb", "-q").returncode
        == 0
    )
    scene = trimesh.load(tmp_path / "a.glb")
    names = set(scene.geometry)
    assert {"face", "mouth", "eye_l", "eye_r", "lid_l_upper", "lid_r_lower"} <= names
    assert len(scene.geometry["face"].vertices) == len(WatersPlayer().mesh.points)
    validator = Path(os.environ.get("FAP_NODE_MODULES", ROOT / ".venv" / "node" / "node_modules"))
    if shutil.which("node") is None or not (validator / "gltf-validator").is_dir():
        pytest.skip(
            f"the Khronos glTF validator is not installed (node, and npm's gltf-validator in {validator})"
        )
    out = subprocess.run(
        ["node", str(ROOT / "tests" / "gltf_validate.js"), str(tmp_path / "a.glb")],
        capture_output=True,
        env={**os.environ, "NODE_PATH": str(validator)},
        timeout=60,
        check=True,
    )
    report = json.loads(out.stdout)
    assert (report["numErrors"], report["numWarnings"]) == (0, 0), report["messages"]


@pytest.mark.skipif(not (CORPUS / "headmotion_long.fba").is_file(), reason="../shared/corpus/ is absent")
def test_a_real_stream_compresses_into_few_morph_targets(tmp_path):
    """A stream visage|SDK wrote: the whole head within tolerance, in a few dozen targets at most."""
    out = tmp_path / "h.glb"
    r = run("fap-play", CORPUS / "angry_0.fba", "--model", "waters", "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    doc, _ = gltf_read.load(out)
    face = next(m for m in doc["meshes"] if m["name"] == "face")
    assert 0 < len(face["primitives"][0]["targets"]) <= 64


def test_one_mesh_per_frame_in_obj_and_ply(tmp_path):
    frames = performance(tmp_path / "s.fap")
    player = WatersPlayer()
    for suffix in ("obj", "ply"):
        pattern = tmp_path / suffix / f"%03d.{suffix}"
        pattern.parent.mkdir()
        r = run("fap-play", tmp_path / "s.fap", "--model", "waters", "-o", pattern, "-q")
        assert r.returncode == 0, r.stderr
        files = sorted(pattern.parent.iterdir())
        assert [f.name for f in files] == [f"{n:03d}.{suffix}" for n in range(len(frames))]
        for n in (0, 1, 5):
            mesh = trimesh.load(files[n], process=False, maintain_order=True)  # every vertex, in order
            assert np.abs(mesh.vertices - joined(posed(player, frames[n]))).max() < 1e-6
        assert len(mesh.visual.vertex_colors) == len(mesh.vertices)


def test_the_neutral_frame_is_the_neutral_head_exactly():
    player = WatersPlayer()
    parts = {p.name: p for p in player.parts(Frame())}
    assert np.array_equal(parts["face"].points, player.mesh.points)
    assert all(np.array_equal(p.matrix, np.eye(4)) for p in parts.values())


def user_head(tmp_path: Path) -> tuple[Path, Path, np.ndarray]:
    """A head of the user's own: an ellipsoid in millimetres, somewhere else, with its points by index."""
    sphere = trimesh.creation.icosphere(subdivisions=4)
    v = sphere.vertices * [75.0, 110.0, 90.0] + [300.0, 1500.0, -20.0]
    head = trimesh.Trimesh(v, sphere.faces, process=False)
    path = tmp_path / "head.ply"
    head.export(path)

    def nearest(x, y, z):
        return int(np.argmin(((v - [300 + x, 1500 + y, -20 + z]) ** 2).sum(1)))

    front = 90.0
    points = {
        "2.1": nearest(0, -105, 30),
        "9.3": nearest(0, -10, front),
        "3.5": [300 + 31, 1500 + 25, -20 + 70],
        "3.6": [300 - 31, 1500 + 25, -20 + 70],
        "8.3": nearest(22, -45, 80),
        "8.4": nearest(-22, -45, 80),
    }
    (tmp_path / "points.json").write_text(json.dumps(points))
    return path, tmp_path / "points.json", v


def test_a_users_head_moves_and_comes_back_in_its_own_units(tmp_path):
    path, points, v = user_head(tmp_path)
    mesh = load_head(path, points)
    assert mesh.feature["2.1"] == json.loads(points.read_text())["2.1"]
    seq = tmp_path / "s.fap"
    write(FapSequence([Frame.from_faps({}, index=0), Frame.from_faps({3: 800.0}, index=1)], fps=10.0), seq)
    out = tmp_path / "u" / "%02d.ply"
    out.parent.mkdir()
    r = run("fap-play", seq, "--model", "waters", "--mesh", path, "--mesh-points", points, "-o", out, "-q")
    assert r.returncode == 0, r.stderr
    neutral = trimesh.load(out.parent / "00.ply", process=False).vertices
    opened = trimesh.load(out.parent / "01.ply", process=False).vertices
    assert np.abs(neutral - v).max() < 1e-6 * np.abs(v).max()  # written back where it came from
    chin = mesh.feature["2.1"]
    assert opened[chin, 1] < v[chin, 1] - 5.0  # the jaw drops the chin by millimetres, in y
    assert np.abs(opened[mesh.feature["9.3"]] - v[mesh.feature["9.3"]]).max() < 1e-6 * 1500  # nose stays


def test_mesh_options_fail_with_one_line(tmp_path):
    path, points, _ = user_head(tmp_path)
    seq = tmp_path / "s.fap"
    performance(seq)
    cases = [
        (["-o", tmp_path / "a.glb"], b"from the Waters face: add --model waters"),
        (["--model", "waters", "-o", tmp_path / "a.obj"], b"give a pattern such as"),
        (["--model", "waters", "--mesh-points", points, "-o", tmp_path / "a.glb"], b"give --mesh too"),
        (
            ["--model", "waters", "--mesh", tmp_path / "none.obj", "-o", tmp_path / "a.glb"],
            b"no such mesh file",
        ),
    ]
    for n, (content, said) in enumerate(
        [
            ('{"2.1": 1, "9.3": 2, "3.5": 3}', b"at least four not in one plane"),
            ('{"99.1": 1}', b"not feature points of the face: 99.1"),
            ('{"2.1": [1, 2]}', b"point 2.1: expected [x, y, z] or a vertex index"),
            ('{"2.1": 10000000}', b"vertex 10000000 is not in the mesh"),
            ("[1, 2", b"not JSON"),
        ]
    ):
        bad = tmp_path / f"bad{n}.json"
        bad.write_text(content)
        cases.append(
            (["--model", "waters", "--mesh", path, "--mesh-points", bad, "-o", tmp_path / "a.glb"], said)
        )
    (tmp_path / "junk.obj").write_text("this is not a mesh\n")
    cases.append(
        (["--model", "waters", "--mesh", tmp_path / "junk.obj", "-o", tmp_path / "a.glb"], b"junk.obj")
    )
    for extra, said in cases:
        r = run("fap-play", seq, *extra)
        assert r.returncode != 0 and said in r.stderr, (extra, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "a.glb").exists()
