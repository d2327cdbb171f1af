"""Live Link Face's UDP stream (Epic's iPhone app, port 11111), in and out.

One datagram per frame, big-endian (checked against two public parsers: blurryroots' ``FaceFrame``, which
cites Unreal's ``AppleARKitLiveLinkSource.cpp``, and ``pylivelinkface``'s ``decode``; they agree byte for
byte):

    uint8 version (6) | int32 length + device id (UTF-8, a 36-character UUID) | int32 length + subject name
    | int32 frame number | float32 sub-frame | int32 fps numerator | int32 denominator
    | uint8 count (61) | count x float32: ARKit's 52 weights in enum order, then the nine rotations

(The project's spec read the first five bytes as "a uint32 version, then ``$`` and 36 characters": the
same bytes, ``$`` being the device id's length, 36, in the int32's last byte.)
"""

from __future__ import annotations

import struct
import uuid

import numpy as np

from ..arkit import LIVELINK_ROTATIONS, NUM_SHAPES
from ..errors import FapError
from ..frame import Frame
from .bridges import DatagramReceiver, Pacer, arkit_from_frame, frame_from_arkit, udp_sender
from .urls import Endpoint

VERSION = 6
VALUES = NUM_SHAPES + len(LIVELINK_ROTATIONS)  # 61
_HEAD = (LIVELINK_ROTATIONS.index("HeadPitch"), LIVELINK_ROTATIONS.index("HeadYaw"))


def encode_packet(
    values: np.ndarray,
    *,
    frame: int,
    fps: int,
    subframe: float = 0.0,
    denominator: int = 1,
    device: str = "",
    subject: str = "mpeg4-fap",
) -> bytes:
    """One datagram: ``values`` are the 61 (or fewer) floats, shapes in enum order then rotations."""
    dev, name = device.encode(), subject.encode()
    v = np.asarray(values, ">f4").reshape(-1)
    return (
        struct.pack(">Bi", VERSION, len(dev))
        + dev
        + struct.pack(">i", len(name))
        + name
        + struct.pack(">ifiiB", frame, subframe, fps, denominator, len(v))
        + v.tobytes()
    )


def decode_packet(data: bytes) -> dict:
    """The fields of one datagram; FapError if it is not one."""
    try:
        pos = 1
        (n,) = struct.unpack_from(">i", data, pos)
        if not 0 <= n <= 256:
            raise ValueError
        device = data[pos + 4 : pos + 4 + n].decode()
        pos += 4 + n
        (n,) = struct.unpack_from(">i", data, pos)
        if not 0 <= n <= 256:
            raise ValueError
        subject = data[pos + 4 : pos + 4 + n].decode()
        pos += 4 + n
        frame, subframe, fps, denominator, count = struct.unpack_from(">ifiiB", data, pos)
        pos += 17
        if len(data) != pos + 4 * count:
            raise ValueError
        values = np.frombuffer(data, ">f4", count, pos).astype(float)
    except (ValueError, struct.error, UnicodeDecodeError):
        raise FapError(f"not a Live Link Face datagram ({len(data)} bytes)") from None
    return {
        "version": data[0],
        "device": device,
        "subject": subject,
        "frame": frame,
        "subframe": subframe,
        "fps": fps / denominator if denominator else float(fps),
        "values": values,
    }


def split_values(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """61 (or fewer) values -> (52 weights, 9 rotations), zeros where the packet stopped short."""
    full = np.zeros(VALUES)
    full[: min(len(values), VALUES)] = values[:VALUES]
    return full[:NUM_SHAPES], full[NUM_SHAPES:]


class LiveLinkReceiver(DatagramReceiver):
    """``fap-play livelink://:11111``: frames from the app's datagrams (FAPs by the semantic map, the
    head pose from HeadPitch / HeadYaw / HeadRoll). Frame numbers count from the first datagram's."""

    what = "Live Link Face datagrams"

    def __init__(self, endpoint: Endpoint, **kw) -> None:
        super().__init__(endpoint, **kw)
        self._first: int | None = None
        self.subject = ""

    def _parse(self, data: bytes) -> list[Frame]:
        try:
            p = decode_packet(data)
        except FapError:
            self.stats.dropped += 1
            return []
        if p["fps"] > 0:
            self.fps = p["fps"]
        self.subject = p["subject"]
        if self._first is None:
            self._first = p["frame"]
        weights, rot = split_values(p["values"])
        pose = (float(rot[_HEAD[0]]), float(rot[_HEAD[1]]), float(rot[LIVELINK_ROTATIONS.index("HeadRoll")]))
        return [frame_from_arkit(weights, pose, p["frame"] - self._first, self.fps)]


class LiveLinkSender:
    """``--to livelink://HOST:11111``: a datagram per frame at the frame rate, weights solved from FAPs."""

    def __init__(self, endpoint: Endpoint, fps: float) -> None:
        self.endpoint = endpoint
        self.fps = fps
        self.sock = udp_sender(endpoint)
        self.pacer = Pacer(fps)
        self.device = str(uuid.uuid4()).upper()
        self.sent = 0

    def send_frame(self, frame: Frame) -> None:
        weights, (pitch, yaw, roll) = arkit_from_frame(frame)
        rot = np.zeros(len(LIVELINK_ROTATIONS))
        rot[LIVELINK_ROTATIONS.index("HeadPitch")] = pitch
        rot[LIVELINK_ROTATIONS.index("HeadYaw")] = yaw
        rot[LIVELINK_ROTATIONS.index("HeadRoll")] = roll
        packet = encode_packet(
            np.concatenate([weights, rot]), frame=frame.index, fps=round(self.fps), device=self.device
        )
        self.pacer.wait(frame.index)
        try:
            self.sock.send(packet)
            self.sent += 1
        except OSError:
            pass  # nobody listening yet (ICMP refused): UDP goes on

    def __str__(self) -> str:
        return f"Live Link Face datagrams to {self.endpoint}"

    def close(self) -> None:
        self.sock.close()
