"""Players that turn FAP frames into images: cartoon, morph (Beier-Neely) and Waters 3-D.

``make("cartoon", conformation)`` builds one by name; ``available()`` says which can run here.
"""

from __future__ import annotations

import importlib
import importlib.util

from fap.errors import FapError

#: name -> (module, class, the optional package it needs, what it is)
PLAYERS = {
    "cartoon": ("players.cartoon", "CartoonPlayer", None, "2-D layered cartoon face"),
    "morph": ("players.morph", "MorphPlayer", None, "portrait warped by Beier-Neely morph lines"),
    "waters": ("players.waters", "WatersPlayer", "pyvista", "3-D mesh with Waters' muscles (pyvista)"),
}


def available() -> dict[str, tuple[bool, str]]:
    """name -> (can run here, a line saying what it is or what to install)."""
    out = {}
    for name, (_, _, needs, what) in PLAYERS.items():
        ok = needs is None or importlib.util.find_spec(needs) is not None
        out[name] = (ok, what if ok else f"needs {needs}: pip install {needs}")
    return out


def make(name: str, conformation=None, size: tuple[int, int] = (640, 480), **options):
    if name not in PLAYERS:
        raise FapError(f"no player {name!r}; there are: {', '.join(PLAYERS)}")
    module, cls, needs, _ = PLAYERS[name]
    if needs is not None and importlib.util.find_spec(needs) is None:
        raise FapError(f"the {name} player needs {needs}, which is not installed: pip install {needs}")
    return getattr(importlib.import_module(module), cls)(conformation, size, **options)
