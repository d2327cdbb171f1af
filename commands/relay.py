"""fap-relay: a NATS server on this machine for many participants; prints the URL to give them."""

from __future__ import annotations

import signal
import sys
import time

from fap.net.nats_address import check_token
from fap.net.nats_server import RelayServer, split_listen

from .common import EXIT_BAD_INPUT, EXIT_OK, entry, parser


def main(argv: list[str]) -> int:
    p = parser(
        "fap-relay",
        "Start a relay (a local nats-server) that performers publish to (fap-encode SOURCE --to"
        " nats://HOST:PORT/ROOM/NAME) and participants watch (fap-play nats://HOST:PORT/ROOM)."
        " Ctrl-C stops it.",
    )
    p.add_argument(
        "--listen",
        default="127.0.0.1:4222",
        metavar="HOST:PORT",
        help="where to listen (default 127.0.0.1:4222, this machine only; 0.0.0.0:4222 for the network;"
        " port 0: any free one)",
    )
    p.add_argument("--token", help="a token every client must give (nats://TOKEN@HOST:PORT/...)")
    p.add_argument("--log", action="store_true", help="show the server's own log on stderr")
    args = p.parse_args(argv)
    host, port = split_listen(args.listen)
    token = check_token(args.token) if args.token is not None else None
    signal.signal(signal.SIGTERM, _stop)
    server = RelayServer(host, port, token, log=args.log)
    try:
        print(server.url, flush=True)  # the one line on stdout: what to give the others
        print(
            f"fap-relay: relay ready on {server.host}:{server.port}"
            + (" (token required)" if token else "")
            + f"; publish with fap-encode SOURCE --to {server.url}/ROOM/NAME, watch with fap-play"
            f" {server.url}/ROOM; Ctrl-C stops it",
            file=sys.stderr,
            flush=True,
        )
        while server.process.poll() is None:
            time.sleep(0.2)
        status = server.process.returncode
        print(f"fap-relay: error: the server stopped by itself (exit status {status})", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("fap-relay: stopping", file=sys.stderr)
        return EXIT_OK
    finally:
        server.stop()


def _stop(signum, frame) -> None:  # noqa: ARG001
    """SIGTERM (a service manager, a test) stops the relay as Ctrl-C does."""
    raise KeyboardInterrupt


script = entry("fap-relay", main)

if __name__ == "__main__":
    script()
