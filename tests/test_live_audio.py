"""The voice in a live session (issue 12, live): Opus packets on the frames' clock over UDP (through a
proxy that drops 5 % of the datagrams) and TCP, received by fap-play, which records the sound beside
the stream and muxes it into an .mp4; both outputs decoded again and the clicks measured against the
jaw openings. Receivers that know only the old framing (the code of the commit before the voice,
taken from git) decode the faces of a session with a voice exactly as before."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import fap
from fap.audio import RATE, read_audio
from fap.net.opus import PACKET, OpusDecoder, OpusEncoder
from fap.net.playout import Playout

from .audio_sync import changes, clicks, decode, offsets_ms, onsets
from .live_session import HUM, LossyProxy, jaw_frame, send_session
from .test_cli import command, run
from .test_net import free_port, wait_bound

#: One sample of the measurement's resolution on top of the 1 ms the issue allows for files.
LIMIT_MS = 1.0 + 1000 / RATE
#: The last commit whose receiver knew only planes and conformations (main before the voice).
OLD_FRAMING = "0e264b294a33a78644f4cfa90f0ee7783f3661df"

FPS = 25.0
FIRST, COUNT = 50, 125  # frames 50..174: 2 s to 7 s on the frames' clock
EVENTS = [62, 87, 112, 137, 162]


def test_opus_packets_land_where_their_stamps_say_and_a_loss_is_concealed():
    import av

    # the wheel's FFmpeg has libopus both ways (the voice uses nothing else)
    assert "libopus" in av.codecs_available
    assert av.Codec("libopus", "w").name == av.Codec("libopus", "r").name == "libopus"
    tone = clicks([0.5], 1.0)[:, 0] + HUM * np.sin(2 * np.pi * 220 * np.arange(RATE) / RATE)
    enc = OpusEncoder()
    packets = enc.encode(96000, tone[:30000]) + enc.encode(96000 + 30000, tone[30000:])
    assert all(len(p) < 400 for _, p in packets) and len(packets) == RATE // PACKET
    assert [s for s, _ in packets] == [96000 - 120 + k * PACKET for k in range(len(packets))]
    dec = OpusDecoder()
    out = np.concatenate([dec.decode(p) for _, p in packets])
    got = onsets(out[:, None], RATE)  # out[0] is sample packets[0][0]
    assert len(got) == 1 and abs(got[0] * RATE + packets[0][0] - 96000 - RATE // 2) <= 1
    # one packet lost in the hum: Opus conceals it (sound goes on), no silence
    dec = OpusDecoder()
    pcm = [dec.decode(None if k == 10 else p) for k, (_, p) in enumerate(packets[:20])]
    rms = [float(np.sqrt(np.mean(x**2))) for x in pcm]
    assert rms[10] > 0.3 * HUM / np.sqrt(2) and all(r > 0.3 * HUM / np.sqrt(2) for r in rms[2:20])


def test_the_jitter_buffer_plays_late_packets_within_its_depth_and_conceals_the_rest():
    enc = OpusEncoder()
    hum = (HUM * np.sin(2 * np.pi * 220 * np.arange(RATE) / RATE)).astype(np.float32)
    packets = enc.encode(0, hum)
    v = Playout(depth=0.030)
    t0 = 100.0
    arrivals = sorted(
        (t0 + k * PACKET / RATE + (0.025 if k == 7 else 0.0) + (0.5 if k == 9 else 0.0), stamp, packet)
        for k, (stamp, packet) in enumerate(packets[:40])
        if k != 12  # never arrives
    )
    for arrival, stamp, packet in arrivals:
        v.push(stamp, packet, arrival)
        v.advance(arrival)
    v.finish()
    assert v.anchor == pytest.approx(t0 + 0.030 - packets[0][0] / RATE)
    # 7 was 25 ms late (inside the depth): played; 9 came after its slot: concealed, as 12 was
    assert v.stats.concealed == 2 and v.stats.played == 40 and v.stats.late == 1
    assert v.played.available - v.played.start == 40 * PACKET  # continuous: every slot has sound


def test_a_sound_card_gets_the_voice_on_the_clock_whatever_its_latency():
    """``pull`` as a sound card's callback calls it (blocks of 20 ms, each with the instant its first
    sample leaves the card): a click comes out at its instant on the clock; a card whose clock runs
    fast is put back on it."""
    sound = clicks([0.5], 1.0)[:, 0] + HUM * np.sin(2 * np.pi * 220 * np.arange(RATE) / RATE)
    packets = OpusEncoder().encode(0, sound)
    for latency, drift in [(0.011, 1.0), (0.045, 1.0), (0.011, 1.03)]:
        v = Playout()
        for k, (stamp, packet) in enumerate(packets):
            v.push(stamp, packet, 10.0 + k * PACKET / RATE)
        out, at = [], 10.0 + latency
        while at < 10.9:
            out.append(v.pull(PACKET, at))
            at += PACKET / RATE * drift
        pcm = np.concatenate(out)[:, None]
        # the card's n-th sample leaves at 10 + latency + n / (RATE / drift)
        heard = onsets(pcm, RATE)[0] * drift + 10.0 + latency
        assert abs(heard - (v.anchor + 0.5)) < 0.5 * PACKET / RATE, (latency, drift, heard - v.anchor)


def rms_windows(samples: np.ndarray, start: int, end: int) -> np.ndarray:
    x = samples[start:end, 0]
    n = len(x) // PACKET
    return np.sqrt((x[: n * PACKET].reshape(n, PACKET) ** 2).mean(axis=1))


def play_process(url: str, tmp_path: Path, *extra) -> subprocess.Popen:
    return subprocess.Popen(
        command("fap-play")
        + [
            url,
            "--record",
            str(tmp_path / "s.fap"),
            "-o",
            str(tmp_path / "out.mp4"),
            "--idle",
            "2",
            "--size",
            "160x120",
            *extra,
        ],
        stderr=subprocess.PIPE,
    )


def check_recording(tmp_path: Path, played_events: set[int], voice_end: int) -> tuple[np.ndarray, np.ndarray]:
    """The sidecar beside --record: continuous from the voice's first packet to the session's end,
    its clicks on the recorded frames' clock; and the .mp4: its clicks against its jaw openings."""
    seq = fap.read(tmp_path / "s.fap")
    sound = read_audio(tmp_path / "s.wav")
    start = round(seq.frame_time(seq.frames[0]) * RATE)
    end = round((FIRST + COUNT) / FPS * RATE)
    # the right length: to the end of the last packet sent (the last one lost: a packet short), which
    # is past the last frame's end
    assert voice_end - PACKET <= len(sound.samples) <= voice_end and voice_end >= end, (
        len(sound.samples),
        end,
    )
    # continuous: no 20 ms of the hum silent, from the session's first frame to its last
    windows = rms_windows(sound.samples, start + PACKET, end - 2 * PACKET)
    assert windows.min() > 0.1 * HUM / np.sqrt(2), windows.min()  # concealment fades, never silent
    # the sidecar's clicks at the frame numbers' instants
    heard = onsets(sound.samples, RATE)
    want = np.array([n / FPS for n in EVENTS if n / FPS * RATE > start + PACKET])
    sidecar = offsets_ms(want, heard)
    # the .mp4: its jaw openings (the frames played) against its own sound
    times, diffs, mp4_sound, rate = decode(tmp_path / "out.mp4")
    seen = changes(times, diffs)
    first_frame = seq.frames[0].index
    shown = np.array(sorted(n - first_frame for n in played_events)) / FPS
    # frames lost hold the picture before: an opening just before a gap closes after it
    numbers = [f.index for f in seq]
    closings = [
        (b - first_frame) / FPS
        for a, b in zip(numbers, numbers[1:], strict=False)
        if b > a + 1 and a in played_events
    ]
    expected = np.array(sorted([*shown, *closings]))
    # each opening in its frame's place on the video's clock (a face decoded too late to render is
    # shown as the picture before it, so an opening may be missing, never moved)
    assert len(seen) >= len(shown) - 1 and all(np.abs(expected - t).min() < 1e-3 for t in seen), (
        seen,
        expected,
    )
    seen = np.array([t for t in seen if np.abs(shown - t).min() < 1e-3])
    mp4_clicks = onsets(mp4_sound, rate)
    near = mp4_clicks[np.abs(mp4_clicks[:, None] - seen[None, :]).min(axis=1) < 0.2]
    mp4 = offsets_ms(seen, near)
    assert len(mp4) == len(seen)
    return sidecar, mp4


@pytest.mark.parametrize("loss", [0.0, 0.05])
def test_a_live_session_over_udp_keeps_its_voice_in_sync(tmp_path, loss):
    port = free_port()
    receiver = play_process(f"udp://:{port}", tmp_path)
    wait_bound(port)
    proxy = LossyProxy(port, loss) if loss else None
    target = proxy.port if proxy else port
    sent = send_session([f"udp://127.0.0.1:{target}"], FPS, FIRST, COUNT, EVENTS)
    _, err = receiver.communicate(timeout=60)
    if proxy:
        proxy.close()
    assert receiver.returncode == 0, err
    # no sound card (here): one line, and it goes on; with one, it says where the voice plays
    assert b"the voice is not played (" in err or b"the voice plays on " in err
    seq = fap.read(tmp_path / "s.fap")
    played = {f.index for f in seq if f.get("open_jaw")}
    sidecar, mp4 = check_recording(tmp_path, played, sent["voice_end"])
    assert np.abs(sidecar).max() <= LIMIT_MS and np.abs(mp4).max() <= LIMIT_MS, (sidecar, mp4)
    summary = err.decode().strip().splitlines()[-1]
    if loss:
        lost_voice = proxy.dropped.get(b"A", 0)
        assert lost_voice >= 3 and proxy.dropped.get(b"P", 0) >= 1  # both kinds were hit
        concealed = int(summary.split(" of 20 ms concealed")[0].rsplit(" ", 1)[1])
        # every lost packet's 20 ms played, by Opus's concealment (but the first and the last: before
        # the voice began and after it ended, for the receiver)
        assert concealed >= lost_voice - 2
        assert len(sidecar) >= 3
    else:
        assert " 0 of 20 ms concealed" in summary and len(seq) == COUNT and played == set(EVENTS)


def test_a_live_session_over_tcp_keeps_its_voice_in_sync(tmp_path):
    port = free_port(socket.SOCK_STREAM)
    receiver = play_process(f"tcp://:{port}", tmp_path)
    wait_bound(port, socket.SOCK_STREAM)
    sent = send_session([f"tcp://127.0.0.1:{port}"], FPS, FIRST, COUNT, EVENTS)
    _, err = receiver.communicate(timeout=60)
    assert receiver.returncode == 0, err
    seq = fap.read(tmp_path / "s.fap")
    # as datagrams, the frames keep the sender's numbers over TCP too
    assert [f.index for f in seq] == list(range(FIRST, FIRST + COUNT))
    sidecar, mp4 = check_recording(tmp_path, set(EVENTS), sent["voice_end"])
    assert np.abs(sidecar).max() <= LIMIT_MS and np.abs(mp4).max() <= LIMIT_MS, (sidecar, mp4)
    assert b" 0 of 20 ms concealed" in err


def test_receivers_that_connect_to_a_listening_sender_get_the_voice(tmp_path):
    """``--to tcp://:PORT``: the offer goes as each receiver connects; one that takes it up joins at
    the next I-plane with the voice, the frames with the sender's numbers, the clicks on them."""
    from fap.net.receiver import Receiver
    from fap.net.urls import parse_url

    port = free_port(socket.SOCK_STREAM)
    results = []

    def receive():
        time.sleep(0.5)  # the sender listens first
        r = Receiver(parse_url(f"tcp://127.0.0.1:{port}"), idle=2.0)
        frames = list(r)
        results.append((r, frames))

    threads = [threading.Thread(target=receive) for _ in range(2)]
    for t in threads:
        t.start()
    send_session([f"tcp://:{port}"], FPS, FIRST, COUNT, EVENTS)
    for t in threads:
        t.join(20)
    assert len(results) == 2
    for r, frames in results:
        numbers = [f.index for f in frames]
        assert numbers == list(range(numbers[0], FIRST + COUNT)) and numbers[0] < FIRST + 2 * FPS
        v = r.voice
        assert v is not None and v.stats.concealed == 0 and v.stats.packets > 100
        heard = onsets(v.played.sound().samples, RATE)
        want = np.array([n / FPS for n in EVENTS if n > numbers[0] + 2])
        assert len(heard) >= len(want) and np.abs(offsets_ms(want, heard)).max() <= LIMIT_MS


# ------------------------------------------------------------------------------- older receivers


@pytest.fixture(scope="module")
def old_package(tmp_path_factory):
    """The toolkit's ``fap`` package as it was before the voice, from git."""
    root = Path(__file__).resolve().parent.parent
    if shutil.which("git") is None:
        pytest.skip("git is not installed: the old receiver comes from the repository's history")
    found = subprocess.run(
        ["git", "-C", str(root), "rev-parse", "--verify", "--quiet", f"{OLD_FRAMING[:7]}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if found.returncode != 0:
        pytest.skip(f"commit {OLD_FRAMING[:7]} (the old framing) is not in this clone's history")
    folder = tmp_path_factory.mktemp("old")
    archive = subprocess.run(
        ["git", "-C", str(root), "archive", found.stdout.strip(), "fap"], capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    return folder


OLD_RECEIVER = """
import json, sys
from fap.net.receiver import Receiver
from fap.net.urls import parse_url
import fap.net.wire as wire
assert not hasattr(wire, "AUDIO"), "not the old code"
r = Receiver(parse_url(sys.argv[1]), idle=2.0)
out = [[f.index, f.values.tolist()] for f in r]
print(json.dumps({"frames": out, "dropped": r.stats.dropped, "lost": r.stats.lost}))
"""


@pytest.mark.parametrize("scheme", ["udp", "tcp"])
def test_a_receiver_of_the_old_framing_decodes_the_faces_as_before(tmp_path, old_package, scheme):
    kind = socket.SOCK_DGRAM if scheme == "udp" else socket.SOCK_STREAM
    port = free_port(kind)
    env = {**os.environ, "PYTHONPATH": str(old_package)}
    old = subprocess.Popen(
        [sys.executable, "-c", OLD_RECEIVER, f"{scheme}://:{port}"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        cwd=tmp_path,
    )
    wait_bound(port, kind)
    time.sleep(0.3)  # its imports
    sent = send_session([f"{scheme}://127.0.0.1:{port}"], FPS, FIRST, COUNT, EVENTS, intra_interval=1.0)
    out, err = old.communicate(timeout=60)
    assert old.returncode == 0, err
    got = json.loads(out)
    if scheme == "udp":
        voice_datagrams = sent["senders"][0].audio_seq
        assert voice_datagrams > 200
        # every voice datagram (and sound description) dropped as not understood, no plane lost
        assert got["dropped"] >= voice_datagrams and got["lost"] == 0
    want = {n: jaw_frame(n, EVENTS).values.tolist() for n in range(FIRST, FIRST + COUNT)}
    frames = got["frames"]
    if scheme == "udp":
        assert [i for i, _ in frames] == list(range(FIRST, FIRST + COUNT))
        assert all(values == want[i] for i, values in frames)
    else:  # the stream numbers frames by counting from where the receiver joined (an I-plane)
        joined = FIRST + (COUNT - len(frames))
        assert len(frames) >= COUNT - 2 * FPS  # it joined at an I-plane after the offer's wait
        assert all(values == want[joined + k] for k, (_, values) in enumerate(frames))


def test_a_new_receiver_of_a_session_without_voice_holds_no_face(tmp_path):
    """No voice: every face leaves the receiver the moment it is decoded, as before."""
    from fap.net.receiver import Receiver
    from fap.net.urls import parse_url

    port = free_port()
    receiver = Receiver(parse_url(f"udp://:{port}"), idle=1.0)
    arrived, sent = {}, {}
    t = threading.Thread(target=lambda: arrived.update({f.index: time.monotonic() for f in receiver}))
    t.start()
    time.sleep(0.2)
    send_session(
        [f"udp://127.0.0.1:{port}"], FPS, FIRST, 40, EVENTS, with_voice=False, on_frame=sent.__setitem__
    )
    t.join(10)
    assert receiver.voice is None and len(arrived) == 40
    # decoded on arrival: a face held for a voice would leave at least 50 ms after it was sent (20 ms
    # of packet, 2.5 of look-ahead, the 30 ms buffer); the median, so that a stall of this loaded
    # machine does not decide
    assert np.median([arrived[n] - sent[n] for n in arrived]) < 0.025
    assert receiver.stats.late_faces == 0 and not receiver._held


# ------------------------------------------------------------------------------------- commands


def test_encode_sends_a_takes_own_sound_with_realtime(tmp_path):
    from tracker.synthetic import actor

    from .audio_sync import make_take

    take = tmp_path / "take.mp4"
    # the tracker's start (3 s of protocol, then a catch-up) comes before the voice: events after it
    make_take(take, 30.0, 8.0, [180, 200, 225], actor=actor("synthetic:speech"))
    port = free_port()
    receiver = subprocess.Popen(
        command("fap-play")
        + [
            f"udp://:{port}",
            "--record",
            str(tmp_path / "got.fap"),
            "-o",
            str(tmp_path / "f/"),
            "--idle",
            "2",
        ],
        stderr=subprocess.PIPE,
    )
    wait_bound(port)
    r = run("fap-encode", take, "--realtime", "--to", f"udp://127.0.0.1:{port}", "-q")
    assert r.returncode == 0, r.stderr
    _, err = receiver.communicate(timeout=60)
    assert receiver.returncode == 0, err
    sound = read_audio(tmp_path / "got.wav")
    heard = onsets(sound.samples, RATE)
    assert len(heard) == 3, heard
    assert np.abs(offsets_ms(np.array([180, 200, 225]) / 30.0, heard)).max() <= LIMIT_MS


def test_encode_without_a_microphone_says_so_in_one_line():
    from fap.devices import Microphone
    from fap.errors import FapError

    try:
        Microphone(lambda instant, samples: None).close()
    except FapError:
        pass
    else:
        pytest.skip("this machine has a microphone")
    port = free_port()
    r = run("fap-encode", "synthetic:neutral", "--realtime", "--audio", "--to", f"udp://127.0.0.1:{port}")
    assert r.returncode == 1
    lines = r.stderr.decode().strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fap-encode: error: no microphone"), lines
    r = run("fap-encode", "synthetic:neutral", "--audio", "--to", f"udp://127.0.0.1:{port}")
    assert r.returncode == 1 and b"--audio captures a microphone beside a live source" in r.stderr
    r = run("fap-encode", "synthetic:neutral", "--realtime", "--audio", "-o", "-")
    assert r.returncode == 2 and b"--audio sends the microphone live" in r.stderr
