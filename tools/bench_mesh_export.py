"""Benchmark of the Waters head written out as meshes, on every FBA stream of ../shared/corpus/: frames,
seconds, file size, morph targets per part and the worst vertex error of the glTF animation; OBJ per
frame on the first stream. The Khronos validator's verdict too, where node and npm's gltf-validator are
installed (.venv/node/node_modules, as .ci/run installs it).

    python tools/bench_mesh_export.py
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
import tempfile
import time
from pathlib import Path

from fap.io import read
from players.export import GltfAnimation, MeshFrames
from players.waters import WatersPlayer

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT.parent / "shared" / "corpus" / "fba"
VALIDATOR = ROOT / ".venv" / "node" / "node_modules"


def main() -> int:
    streams = sorted(CORPUS.glob("*.fba"))
    if not streams:
        print(f"no streams in {CORPUS}")
        return 1
    out = Path(tempfile.mkdtemp())
    print(
        f"{'stream':<20} {'frames':>6} {'s':>6} {'frames/s':>8} {'KiB':>7}"
        "  targets (face/mouth/lids) worst µm  validator"
    )
    for path in streams:
        seq = read(path)
        if not len(seq):
            print(f"{path.stem:<20} {0:>6}  (no face frames)")
            continue
        anim = GltfAnimation(str(out / f"{path.stem}.glb"), seq.fps, WatersPlayer())
        t = time.perf_counter()
        for frame in seq:
            anim.write(frame)
        anim.close()
        seconds = time.perf_counter() - t
        size = Path(anim.path).stat().st_size / 1024
        data = Path(anim.path).read_bytes()
        doc = json.loads(data[20 : 20 + struct.unpack_from("<I", data, 12)[0]])
        counts = {m["name"]: len(m["primitives"][0].get("targets", [])) for m in doc["meshes"]}
        lids = sum(v for k, v in counts.items() if k.startswith("lid_"))
        verdict = validate(Path(anim.path))
        print(
            f"{path.stem:<20} {len(seq):>6} {seconds:>6.1f} {len(seq) / seconds:>8.0f} {size:>7.0f}"
            f"  {counts['face']}/{counts['mouth']}/{lids} {anim.report.split()[3]:>12}  {verdict}"
        )
    seq = read(CORPUS / "headmotion_long.fba")
    obj = out / "obj"
    obj.mkdir()
    sink = MeshFrames(str(obj / "%05d.obj"), WatersPlayer())
    t = time.perf_counter()
    for frame in seq:
        sink.write(frame)
    seconds = time.perf_counter() - t
    size = sum(f.stat().st_size for f in obj.iterdir()) / len(seq) / 1024
    print(f"OBJ per frame, headmotion_long: {len(seq) / seconds:.0f} frames/s, {size:.0f} KiB a frame")
    shutil.rmtree(out)
    return 0


def validate(path: Path) -> str:
    if shutil.which("node") is None or not (VALIDATOR / "gltf-validator").is_dir():
        return "not installed"
    r = subprocess.run(
        ["node", str(ROOT / "tests" / "gltf_validate.js"), str(path)],
        capture_output=True,
        env={**os.environ, "NODE_PATH": str(VALIDATOR)},
        timeout=120,
    )
    if r.returncode:
        return f"failed: {r.stderr.decode().strip()}"
    issues = json.loads(r.stdout)
    return f"{issues['numErrors']} errors, {issues['numWarnings']} warnings"


if __name__ == "__main__":
    raise SystemExit(main())
