"""What every command shares: one-line errors, exit codes 0 / 1 (bad input) / 2 (usage), clean
endings on Ctrl-C and on a closed pipe."""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from collections.abc import Callable
from importlib import metadata

from fap.errors import FapError, FapWarning
from fap.io import check_folder

EXIT_OK, EXIT_BAD_INPUT, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def run(prog: str, main: Callable[[list[str]], int], argv: list[str] | None = None) -> int:
    """Run ``main`` and turn what can go wrong into one line on stderr and an exit code."""

    def show(message, category, filename, lineno, file=None, line=None):  # noqa: ARG001
        print(f"{prog}: warning: {_said(prog, message)}", file=sys.stderr)

    warnings.showwarning = show
    try:
        return main(sys.argv[1:] if argv is None else argv)
    except FapError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (e.g. `| head`): not an error. Point stdout at devnull so that the
        # interpreter's final flush does not raise again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except OSError as err:
        print(
            f"{prog}: error: {err.strerror or err}" + (f": {err.filename}" if err.filename else ""),
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT


def entry(prog: str, main: Callable[[list[str]], int]) -> Callable[[], None]:
    """A console-script entry point for ``main``."""

    def script() -> None:
        sys.exit(run(prog, main))

    return script


#: Each command's parser, so that a warning can name the command's own flag.
_PARSERS: dict[str, argparse.ArgumentParser] = {}


def parser(prog: str, description: str) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=description)
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    _PARSERS[prog] = p
    return p


def _said(prog: str, warning: Warning | str) -> str:
    """A warning in the command's words: the flag that avoids a loss where the command has one
    (``--floats keeps them``), nothing where it has none (never a Python keyword)."""
    if not isinstance(warning, FapWarning) or not warning.option:
        return str(warning)
    flag = "--" + warning.option.replace("_", "-")
    p = _PARSERS.get(prog)
    if p is not None and flag in p._option_string_actions:
        return f"{warning.fact} ({flag} {warning.remedy})"
    return warning.fact


def _version() -> str:
    try:
        return metadata.version("mpeg4-fap")
    except metadata.PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown (not installed)"


# ------------------------------------------------------------------------------ argument types
# A value argparse refuses is a usage mistake: the usage line and exit code 2, like a wrong flag.


def int_in(low: int, high: int) -> Callable[[str], int]:
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer {low}..{high}, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer {low}..{high}, got {value}")
        return value

    return convert


def positive(kind: type = float) -> Callable[[str], float]:
    def convert(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
        return value

    return convert


def seconds(text: str) -> float:
    """A duration, 0 or more seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds (0 or more), got {text!r}") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"expected seconds (0 or more), got {text!r}")
    return value


def image_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"expected between 16x16 and 4096x4096, got {text!r}")
    return w, h


# ------------------------------------------------------------------------------------- outputs


def check_output(path: str | None, what: str = "output") -> None:
    """Before any work: an optional output (None) or stdout (``-``) needs nothing; a file must go into a
    folder that exists (:func:`fap.io.check_folder`)."""
    if path is not None and path != "-":
        check_folder(path, what)


class Progress:
    """What a long command is doing, on stderr: on a terminal one line rewritten in place (four times a
    second); otherwise (a log, a pipe) a line every 5 s. Nothing when quiet."""

    def __init__(self, prog: str, quiet: bool = False) -> None:
        self.prog, self.quiet = prog, quiet
        self.tty = sys.stderr.isatty()
        self.last = time.monotonic()
        self.shown = False

    def show(self, text: str) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        if now - self.last < (0.25 if self.tty else 5.0):
            return
        self.last = now
        if self.tty:
            print(f"\r\x1b[K{self.prog}: {text}", end="", file=sys.stderr, flush=True)
            self.shown = True
        else:
            print(f"{self.prog}: {text}", file=sys.stderr, flush=True)

    def clear(self) -> None:
        """Before the summary: the line in place goes."""
        if self.shown:
            print("\r\x1b[K", end="", file=sys.stderr, flush=True)
            self.shown = False


def host_port(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (``:PORT`` for 127.0.0.1; port 0 for a free one, said when it is chosen)."""
    host, colon, port = text.rpartition(":")
    if not colon or not port.isdigit() or not 0 <= int(port) < 65536:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT (e.g. 127.0.0.1:8080), got {text!r}")
    return host.strip("[]") or "127.0.0.1", int(port)
