"""Benchmark of a live session's voice on loopback: audio-to-face skew at the receiver, audio latency
added, and what 5 % UDP loss does to both.

    python tools/bench_live_audio.py [--seconds 20]

Two processes: the sender (faces at 25 fps, the jaw opening at known frames, and the voice, a hum
with clicks at those frames' instants, paced on the same clock), and the receiver (jitter buffer,
faces held until their instant), which renders every face with the cartoon; real sockets on
127.0.0.1; for the lossy run, a UDP proxy between them drops 5 % of all datagrams (planes,
conformations, voice). Times are ``time.monotonic()``, the machine's one clock.

* skew: for each face, the instant the receiver hands it to the player (and the instant its picture
  is rendered) minus the instant the voice's sample of the same moment leaves the jitter buffer
  (``anchor + n / fps``: the voice's own clock; the sound card's output latency, which PortAudio
  reports and the receiver adds, is not on this machine);
* audio latency added: the instant a sample leaves the jitter buffer minus the instant it existed at
  the sender (the sample's own instant on the sender's clock, as a microphone would deliver it);
* the voice under loss: packets concealed (Opus's concealment), and the quietest 20 ms of the
  recorded sound against the hum's level (0 would be a gap).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fap.net.opus import PACKET, RATE  # noqa: E402
from tests.audio_sync import offsets_ms, onsets  # noqa: E402
from tests.live_session import HUM, LossyProxy, send_session  # noqa: E402

FPS = 25.0
FIRST = 50


RECEIVER = """
import json, sys, time
import numpy as np
from fap.net.receiver import Receiver
from fap.net.urls import parse_url
from players.cartoon import CartoonPlayer
receiver = Receiver(parse_url(sys.argv[1]), idle=1.5)
face = CartoonPlayer()
face.render(__import__("fap").Frame())
print("ready", flush=True)
handed, rendered = {}, {}
for frame in receiver:
    handed[frame.index] = time.monotonic()
    face.render(frame)
    rendered[frame.index] = time.monotonic()
v = receiver.voice
sound = v.played.sound().samples[:, 0]
np.save(sys.argv[2], sound)
s = v.stats
print(json.dumps({"handed": handed, "rendered": rendered, "anchor": v.anchor, "start": v.played.start,
                  "end": v.played.available, "packets": s.packets, "played": s.played,
                  "concealed": s.concealed, "late": s.late, "late_faces": receiver.stats.late_faces}))
"""


def session(scheme: str, seconds: float, loss: float, port: int) -> dict:
    """One session; the receiver (and its cartoon) in a process of its own: time.monotonic() is the
    machine's one clock, so its instants and the sender's compare."""
    count = round(seconds * FPS)
    events = list(range(FIRST + 12, FIRST + count - 5, 25))
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        pcm = Path(tmp) / "voice.npy"
        child = subprocess.Popen(
            [sys.executable, "-c", RECEIVER, f"{scheme}://:{port}", str(pcm)],
            stdout=subprocess.PIPE,
            cwd=root,
            text=True,
        )
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.2)
        proxy = LossyProxy(port, loss) if loss else None
        target = f"{scheme}://127.0.0.1:{proxy.port if proxy else port}"
        left = {}
        sent = send_session(
            [target], FPS, FIRST, count, events, intra_interval=1.0, on_frame=left.__setitem__
        )
        out, _ = child.communicate(timeout=60)
        if proxy:
            proxy.close()
        got = json.loads(out.strip().splitlines()[-1])
        sound = np.load(pcm)[:, None]
    anchor = got["anchor"]
    handed = {int(n): t for n, t in got["handed"].items()}
    rendered = {int(n): t for n, t in got["rendered"].items()}
    skew = np.array([handed[n] - (anchor + n / FPS) for n in handed]) * 1000
    skew_rendered = np.array([rendered[n] - (anchor + n / FPS) for n in rendered]) * 1000
    lo, hi = got["start"] + PACKET, got["end"] - PACKET
    x = sound[lo:hi, 0]
    windows = np.sqrt((x[: len(x) // PACKET * PACKET].reshape(-1, PACKET) ** 2).mean(axis=1))
    heard = onsets(sound, RATE)
    want = np.array([n / FPS for n in events if n / FPS * RATE > lo])
    sender_late = np.array([left[n] - (sent["start"] + n / FPS) for n in left]) * 1000
    return {
        "sender_late": sender_late,
        "frames": len(handed),
        "sent": count,
        "skew": skew,
        "skew_rendered": skew_rendered,
        "latency_ms": (anchor - sent["start"]) * 1000,
        "stats": got,
        "dropped": proxy.dropped if proxy else {},
        "quietest": float(windows.min()) / (HUM / np.sqrt(2)),
        "clicks_ms": offsets_ms(want, heard) if len(heard) else np.zeros(0),
        "late_faces": got["late_faces"],
    }


def report(name: str, r: dict) -> None:
    def pct(xs: np.ndarray) -> str:
        return (
            f"median {np.median(xs):+.2f} ms, 99th percentile {np.percentile(xs, 99):+.2f} ms,"
            f" |max| {np.abs(xs).max():.2f} ms"
        )

    s = r["stats"]
    print(f"{name}: {r['frames']}/{r['sent']} faces, {s['packets']} voice packets")
    print(f"  skew, face handed to the player - its sound:   {pct(r['skew'])}")
    print(f"  skew, face rendered (cartoon) - its sound:     {pct(r['skew_rendered'])}")
    print(f"  the sender's faces, after their instant:     {pct(r['sender_late'])}")
    print(f"  audio latency added (sender's sample -> out of the jitter buffer): {r['latency_ms']:.1f} ms")
    print(
        f"  voice: {s['played']} x 20 ms played, {s['concealed']} concealed, {s['late']} packets after their"
        " instant;"
        f" quietest 20 ms at {100 * r['quietest']:.0f} % of the hum's level;"
        f" faces decoded after their instant: {r['late_faces']}"
    )
    if len(r["clicks_ms"]):
        print(
            f"  recorded clicks against their frames' instants: |max| {np.abs(r['clicks_ms']).max():.3f} ms"
        )
    if r["dropped"]:
        print(
            f"  the proxy dropped: {', '.join(f'{k.decode()}: {v}' for k, v in sorted(r['dropped'].items()))}"
        )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=20.0, help="seconds per session (default 20)")
    p.add_argument("--only", nargs="+", choices=("udp", "loss", "tcp"), help="some of the sessions")
    args = p.parse_args()
    print(f"{args.seconds:g} s per session at {FPS:g} fps; jitter buffer depth 30 ms")
    runs = {
        "udp": lambda: report("UDP", session("udp", args.seconds, 0.0, 47411)),
        "loss": lambda: report("UDP, 5 % of datagrams dropped", session("udp", args.seconds, 0.05, 47412)),
        "tcp": lambda: report("TCP (datagrams)", session("tcp", args.seconds, 0.0, 47413)),
    }
    for name in args.only or list(runs):
        runs[name]()


if __name__ == "__main__":
    main()
