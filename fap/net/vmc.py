"""The VMC protocol (Virtual Motion Capture: OSC over UDP), as VSeeFace-like apps speak it.

Out (``--to vmc://127.0.0.1:39539``, the Marionette's port): per frame one OSC bundle with
``/VMC/Ext/OK 1``, ``/VMC/Ext/T`` (seconds), ``/VMC/Ext/Root/Pos`` (identity), ``/VMC/Ext/Bone/Pos Head``
(the head's rotation as a quaternion in Unity's coordinates: left-handed, x right, y up, z forward),
``/VMC/Ext/Blend/Val`` for the 52 ARKit names ("perfect sync" avatars) and the VRM 0.x presets, then
``/VMC/Ext/Blend/Apply``. In (``fap-play vmc://:39540``): ``Blend/Val`` values are buffered and become a
frame at each ``Blend/Apply`` (ARKit names, any case, through the semantic map), with the head pose of the
last ``Bone/Pos Head``.

Head pose to Unity: FAP 48 (pitch, down +) is a rotation about +x (a face looking along +z nods down),
FAP 49 (yaw, to the face's left +) about -y, FAP 50 (roll, to the face's right +) about -z; composed in
Unity's Euler order (z, then x, then y). Needs ``python-osc`` (``pip install "mpeg4-fap[bridges]"``).
"""

from __future__ import annotations

import math

import numpy as np

from ..arkit import ARKIT_NAMES, NUM_SHAPES, shape_index
from ..errors import FapError
from ..frame import Frame
from .bridges import DatagramReceiver, Pacer, arkit_from_frame, frame_from_arkit, udp_sender
from .urls import Endpoint


def _osc():
    try:
        from pythonosc import osc_bundle_builder, osc_message_builder, osc_packet
    except ImportError:
        raise FapError('the VMC bridge needs python-osc: pip install "mpeg4-fap[bridges]"') from None
    return osc_bundle_builder, osc_message_builder, osc_packet


def _i(name: str) -> int:
    return ARKIT_NAMES.index(name)


def vrm_presets(w: np.ndarray) -> dict[str, float]:
    """VRM 0.x preset expressions from the 52 ARKit weights (for avatars without perfect sync)."""

    def mean(*names: str) -> float:
        return float(np.mean([w[_i(n)] for n in names]))

    blink_l, blink_r = float(w[_i("eyeBlinkLeft")]), float(w[_i("eyeBlinkRight")])
    return {
        "A": float(w[_i("jawOpen")]),
        "I": mean("mouthStretchLeft", "mouthStretchRight"),
        "U": float(w[_i("mouthPucker")]),
        "E": mean("mouthLowerDownLeft", "mouthLowerDownRight"),
        "O": float(w[_i("mouthFunnel")]),
        "Blink": min(blink_l, blink_r),
        "Blink_L": blink_l,
        "Blink_R": blink_r,
        "Joy": mean("mouthSmileLeft", "mouthSmileRight"),
        "Angry": mean("browDownLeft", "browDownRight"),
        "Sorrow": mean("mouthFrownLeft", "mouthFrownRight"),
        "Fun": mean("cheekSquintLeft", "cheekSquintRight"),
    }


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def _axis(axis: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[axis] = math.sin(angle / 2)
    q[3] = math.cos(angle / 2)
    return q


def unity_quaternion(pitch: float, yaw: float, roll: float) -> tuple[float, float, float, float]:
    """FAPs 48-50's angles (radians) -> Unity's (x, y, z, w): ``Quaternion.Euler(pitch, -yaw, -roll)``."""
    q = _qmul(_qmul(_axis(1, -yaw), _axis(0, pitch)), _axis(2, -roll))
    return tuple(float(v) for v in q)  # type: ignore[return-value]


def pose_from_unity(q) -> tuple[float, float, float]:
    """Unity's (x, y, z, w) head rotation -> (pitch, yaw, roll) in radians, FAPs 48-50's senses."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    # Euler ZXY (Unity's): ex = asin(2(wx - yz)), ey = atan2(2(xz + wy), 1 - 2(x^2 + y^2)),
    # ez = atan2(2(xy + wz), 1 - 2(x^2 + z^2)).
    ex = math.asin(max(-1.0, min(1.0, 2 * (w * x - y * z))))
    ey = math.atan2(2 * (x * z + w * y), 1 - 2 * (x * x + y * y))
    ez = math.atan2(2 * (x * y + w * z), 1 - 2 * (x * x + z * z))
    return ex, -ey, -ez


def vmc_bundle(weights: np.ndarray, pose: tuple[float, float, float], seconds: float) -> bytes:
    """One frame's OSC bundle (see the module's description)."""
    bundle_builder, message_builder, _ = _osc()
    bundle = bundle_builder.OscBundleBuilder(bundle_builder.IMMEDIATELY)

    def add(address: str, *args) -> None:
        msg = message_builder.OscMessageBuilder(address=address)
        for a in args:
            msg.add_arg(a)
        bundle.add_content(msg.build())

    add("/VMC/Ext/OK", 1)
    add("/VMC/Ext/T", float(seconds))
    add("/VMC/Ext/Root/Pos", "root", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    add("/VMC/Ext/Bone/Pos", "Head", 0.0, 0.0, 0.0, *unity_quaternion(*pose))
    for name, value in zip(ARKIT_NAMES, weights, strict=True):
        add("/VMC/Ext/Blend/Val", name, float(value))
    for name, value in vrm_presets(weights).items():
        add("/VMC/Ext/Blend/Val", name, value)
    add("/VMC/Ext/Blend/Apply")
    return bundle.build().dgram


class VmcSender:
    """``--to vmc://HOST:39539``: a bundle per frame at the frame rate (:class:`~fap.net.bridges.Pacer`)."""

    def __init__(self, endpoint: Endpoint, fps: float) -> None:
        _osc()  # says at once if python-osc is missing
        self.endpoint = endpoint
        self.fps = fps
        self.sock = udp_sender(endpoint)
        self.pacer = Pacer(fps)
        self.sent = 0

    def send_frame(self, frame: Frame) -> None:
        weights, pose = arkit_from_frame(frame)
        self.pacer.wait(frame.index)
        try:
            self.sock.send(vmc_bundle(weights, pose, frame.index / self.fps))
            self.sent += 1
        except OSError:
            pass  # nobody listening yet: UDP goes on

    def __str__(self) -> str:
        return f"VMC bundles to {self.endpoint}"

    def close(self) -> None:
        self.sock.close()


class VmcReceiver(DatagramReceiver):
    """``fap-play vmc://:39540``: a frame at every ``/VMC/Ext/Blend/Apply``."""

    what = "VMC (OSC) messages"

    def __init__(self, endpoint: Endpoint, **kw) -> None:
        self._packet = _osc()[2]
        super().__init__(endpoint, **kw)
        self.fps = 30.0  # VMC sends no rate; frames are numbered as they come, timed at 30 fps
        self._weights = np.zeros(NUM_SHAPES)
        self._pose: tuple[float, float, float] | None = None
        self._index = 0
        self.ignored_names: set[str] = set()

    def _parse(self, data: bytes) -> list[Frame]:
        try:
            messages = [m.message for m in self._packet.OscPacket(data).messages]
        except Exception:  # python-osc raises its own parse errors
            self.stats.dropped += 1
            return []
        frames = []
        for msg in messages:
            args = msg.params
            if msg.address == "/VMC/Ext/Blend/Val" and len(args) >= 2 and isinstance(args[0], str):
                index = shape_index(args[0])
                if index is None:
                    self.ignored_names.add(args[0])  # a VRM preset or the avatar's own clip
                else:
                    self._weights[index] = float(args[1])
            elif msg.address == "/VMC/Ext/Bone/Pos" and len(args) >= 8 and args[0] == "Head":
                self._pose = pose_from_unity(args[4:8])
            elif msg.address == "/VMC/Ext/Blend/Apply":
                frames.append(frame_from_arkit(self._weights.copy(), self._pose, self._index, self.fps))
                self._index += 1
        return frames
