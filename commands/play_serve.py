"""fap-play SOURCE --serve HOST:PORT: the faces in browsers (players.web) instead of a video or window.

A file plays at its own frame rate and loops until Ctrl-C (or ``--frames N``); a live source
(udp://, tcp://) is passed on frame by frame as it arrives.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fap.errors import FapError
from fap.io import read
from fap.net.receiver import Receiver
from fap.net.urls import is_url, parse_url
from fap.words import count

from .common import EXIT_INTERRUPTED, EXIT_OK, Progress


def serve(args) -> int:
    for flag, value in (
        ("-o", args.output),
        ("--sheet", args.sheet),
        ("--fps", args.fps),
        ("--audio", args.audio),
    ):
        if value is not None:
            raise FapError(f"--serve shows the faces in browsers: {flag} does not go with it")
    from players.web.server import FaceServer

    host, port = args.serve
    live = is_url(args.input)
    seq = None
    if not live:
        seq = read(args.input, format=args.input_format, rescale_v20=True if args.rescale_v20 else None)
        if not len(seq):
            raise FapError(f"{args.input}: no frames to play")
    conformation = None if args.no_fdp or seq is None else seq.conformation
    server = FaceServer(host, port, conformation, args.size)
    progress = Progress("fap-play", args.quiet)
    start = time.perf_counter()
    interrupted = False
    receiver = None
    try:
        if not args.quiet:
            what = f"{args.input}, looped" if not live else args.input
            print(
                f"fap-play: serving {server.url} (the cartoon; {server.url}?face=waters the 3-D head) from"
                f" {what}; Ctrl-C ends",
                file=sys.stderr,
                flush=True,
            )
        if live:
            receiver = Receiver(parse_url(args.input), idle=args.idle, max_frames=args.frames)
            name = args.input
            for frame in receiver:
                if server.published == 0 and receiver.conformation is not None and not args.no_fdp:
                    server.conform(receiver.conformation)
                server.publish(frame, name)
                progress.show(f"{count(server.published, 'frame')}, {len(server.viewers)} viewers")
        else:
            _play_file(server, seq, args, progress)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if receiver is not None:
            receiver.close()
        server.close()
    progress.clear()
    if not args.quiet:
        print(
            f"fap-play: {'interrupted: ' if interrupted else ''}{count(server.published, 'frame')} served"
            f" to {count(server.connections, 'viewer')} in {time.perf_counter() - start:.1f} s"
            f" ({server.skipped} skipped: the next came before they were computed)"
            + (f" ({receiver.summary()})" if receiver is not None else ""),
            file=sys.stderr,
        )
    return EXIT_INTERRUPTED if interrupted else EXIT_OK


def _play_file(server, seq, args, progress: Progress) -> None:
    """The file's frames at their own times, again and again: the wall clock decides which is due."""
    frames = list(seq)
    first = seq.frame_time(frames[0])
    period = seq.frame_time(frames[-1]) - first + 1.0 / seq.fps  # one pass, the last frame's time included
    name = seq.name or Path(args.input).stem
    t0 = time.time()
    loop = 0
    while True:
        for frame in frames:
            due = t0 + loop * period + seq.frame_time(frame) - first
            delay = due - time.time()
            if delay > 0:
                time.sleep(delay)
            server.publish(frame, name, sent_ms=due * 1000, time_s=seq.frame_time(frame))
            progress.show(f"{count(server.published, 'frame')}, {len(server.viewers)} viewers")
            if args.frames and server.published >= args.frames:
                return
        loop += 1
