"""Live sessions over the network: the FBA bitstream over UDP and TCP, and other tools' wire forms.

UDP framing: every datagram is ``b"FBA1"``, a 32-bit sequence number (big-endian), a kind byte, the
32-bit frame number of its first plane (so frame numbers survive a loss), then its payload: kind ``P``
holds one or more whole planes, each from its plane start code (so a datagram is
decodable on its own once an I-plane has arrived); kind ``F`` holds the performer's conformation (visage
text FDP), sent with every I-plane so late joiners get it. A gap in the sequence numbers means lost
datagrams: the receiver drops P-planes until the next I-plane.

A relay (NATS, ``nats://HOST:PORT/ROOM/NAME``) carries the UDP framing, one datagram a message, for
rooms of many performers and receivers: :mod:`fap.net.nats_address` lists its subjects.

TCP framing: an optional preamble ``FDP <n>\\n`` followed by n bytes of visage text FDP, then exactly the
bitstream a file holds (object start code, planes, end code).
"""

from .urls import Endpoint, parse_url

__all__ = ["Endpoint", "parse_url"]
