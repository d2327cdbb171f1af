"""docs/room.png: a relay's room with two performers in fap-play's mosaic (the README's picture).

    python tools/make_room_picture.py docs/room.png

A local relay (RelayServer), `fap-play nats://.../lab` writing PNG pictures, and two performers published
with the library: the synthetic actor speaking (alice) and smiling (bob), tracked by fap-encode first.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import fap  # noqa: E402
from fap.fba.streaming import FbaStream  # noqa: E402
from fap.formats.fdp_files import write_visage_fdp  # noqa: E402
from fap.net.nats_address import parse_relay_url  # noqa: E402
from fap.net.nats_publisher import RelayPublisher  # noqa: E402
from fap.net.nats_server import RelayServer  # noqa: E402


def tool(name: str) -> str:
    return str(Path(sys.executable).parent / name)


def main(out: str) -> None:
    folder = Path(tempfile.mkdtemp(prefix="room-picture-"))
    try:
        performances = {"alice": "speech", "bob": "joy"}
        for name, what in performances.items():
            subprocess.run(
                [tool("fap-encode"), f"synthetic:{what}", "-o", str(folder / f"{name}.fap"), "-q"], check=True
            )
        with RelayServer(port=0) as server:
            player = subprocess.Popen(
                [tool("fap-play"), f"{server.url}/lab", "--size", "320x264", "--panels", "2"]
                + ["-o", f"{folder}/room/", "--idle", "1", "--fps", "15", "-q"],
            )
            time.sleep(1.5)  # connected and subscribed
            seqs = {name: fap.read(folder / f"{name}.fap") for name in performances}
            pubs, streams = {}, {}
            for name, seq in seqs.items():
                fdp = write_visage_fdp(seq.conformation, name=name) if seq.conformation else None
                pubs[name] = RelayPublisher(parse_relay_url(f"{server.url}/lab/{name}"), fdp, 30.0)
                streams[name] = FbaStream(30.0, flush_each_frame=True)
            for i in range(min(len(s) for s in seqs.values())):
                for name, seq in seqs.items():
                    chunk, intra = streams[name].encode(seq.frames[i])
                    pubs[name].send(chunk, intra, seq.frames[i].index)
                time.sleep(1 / 30)
            for p in pubs.values():
                p.close()
            player.wait(timeout=60)
        pictures = sorted((folder / "room").glob("*.png"))
        # one from the middle of the performances, both faces live
        best = pictures[len(pictures) // 2]
        cv2.imwrite(out, cv2.imread(str(best)))
        print(f"{out}: {best.name} of {len(pictures)} pictures")
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/room.png")
