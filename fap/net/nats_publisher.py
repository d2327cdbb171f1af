"""Publishing a performer on a relay: the sender that ``fap-encode --to nats://HOST:PORT/ROOM/NAME`` opens.

It has the UDP sender's two calls (``send(chunk, intra, frame)``, ``close()``) and its framing: each
message one datagram (:mod:`fap.net.wire`), the conformation before every I-plane. Besides the frames it
beats a heartbeat, answers a joining room's hello at once, and answers key requests with what a late
joiner needs to be at the present frame (the FDP, the last I-plane and the planes since). The server
fans the messages out: a slow receiver costs the performer nothing.
"""

from __future__ import annotations

import asyncio
import contextlib
import time

from ..errors import FapError
from .nats_address import HEARTBEAT, RelayAddress, pack_key, presence
from .nats_client import Connection
from .sender import END
from .wire import CONFORMATION, PLANES, datagram

#: Seconds to wait for another performer of the same name to answer before taking the name.
NAME_CHECK = 0.5


class RelayPublisher:
    def __init__(self, address: RelayAddress, fdp_text: str | None = None, fps: float = 30.0) -> None:
        if address.name is None:
            raise FapError(f"{address}: name the performer: nats://HOST:PORT/ROOM/NAME")
        self.address = address
        self.fdp = fdp_text.encode("utf-8") if fdp_text else None
        self.fps = fps
        self.seq = 0
        self.sent = 0
        #: Send times (time.monotonic()) by frame number, kept when ``timing`` is set (benchmarks).
        self.timing: dict[int, float] | None = None
        self._history: list[bytes] = []  # since the last I-plane; touched on the loop's thread only
        self.conn = Connection(address, f"fap-encode {address.room}/{address.name}")
        try:
            self.conn.run(self._start(), timeout=NAME_CHECK + 5.0)
        except BaseException:
            self.conn.close()
            raise

    async def _start(self) -> None:
        nc, a = self.conn.nc, self.address
        try:
            await nc.request(a.subject("key"), b"", timeout=NAME_CHECK)
        except Exception:  # noqa: BLE001 (no responders, or no answer: the name is free)
            pass
        else:
            raise FapError(f"{a}: another performer is live under the name {a.name!r} in room {a.room!r}")
        self._queue: asyncio.Queue = asyncio.Queue()
        await nc.subscribe(a.subject("key"), cb=self._on_key)
        await nc.subscribe(a.hello, cb=self._on_hello)
        await self._beat()
        await nc.flush()
        self._tasks = [asyncio.ensure_future(self._publishing()), asyncio.ensure_future(self._beating())]

    # ------------------------------------------------------------------ the loop's side (one thread)

    async def _beat(self, state: str = "live") -> None:
        await self.conn.nc.publish(self.address.subject("presence"), presence(state, self.fps))

    async def _beating(self) -> None:
        while True:
            await asyncio.sleep(HEARTBEAT)
            with contextlib.suppress(Exception):  # a relay away for a moment: the next beat goes
                await self._beat()

    async def _on_hello(self, msg) -> None:
        with contextlib.suppress(Exception):
            await self._beat()

    async def _on_key(self, msg) -> None:
        if msg.reply:
            with contextlib.suppress(Exception):
                await msg.respond(pack_key(self._history))

    async def _publishing(self) -> None:
        """One task publishes, so the messages leave in the order they were sent."""
        subject = self.address.subject("frames")
        while True:
            packets, intra = await self._queue.get()
            if packets is None:
                self._queue.task_done()
                return
            if intra:
                self._history = []
            self._history.extend(packets)
            for p in packets:
                with contextlib.suppress(Exception):
                    await self.conn.nc.publish(subject, p)
            self._queue.task_done()

    async def _finish(self, packets: list[bytes]) -> None:
        # no heartbeat after the end code: a receiver that saw the end must not meet the performer again
        self._tasks[1].cancel()
        self._queue.put_nowait((packets, False))
        self._queue.put_nowait((None, False))
        await asyncio.wait_for(self._queue.join(), 2.0)
        await self._beat("bye")

    # ------------------------------------------------------------------------------ the caller's side

    def _packet(self, kind: bytes, payload: bytes, frame: int = 0) -> bytes:
        packet = datagram(self.seq, kind, payload, frame)
        self.seq += 1
        return packet

    def set_conformation(self, fdp_text: str | None) -> None:
        """The FDP to send before every I-plane (known once the tracker has measured the face)."""
        self.fdp = fdp_text.encode("utf-8") if fdp_text else None

    def send(self, chunk: bytes, intra: bool, frame: int = 0) -> None:
        """One plane (and, before an I-plane, the FDP); returns at once."""
        packets = [self._packet(CONFORMATION, self.fdp)] if intra and self.fdp else []
        packets.append(self._packet(PLANES, chunk, frame))
        if self.timing is not None:
            self.timing[frame] = time.monotonic()
        self.conn.call(self._queue.put_nowait, (packets, intra))
        self.sent += len(packets)

    def close(self) -> None:
        """The end code, a goodbye, then the connection closes (bounded, whatever the relay does)."""
        if not self.conn.is_open:
            return
        with contextlib.suppress(Exception):
            self.conn.run(self._finish([self._packet(PLANES, END)]), timeout=3.0)
        self.conn.close()

    def __str__(self) -> str:
        return str(self.address)
