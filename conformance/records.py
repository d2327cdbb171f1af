"""A decoded plane as plain data: the form of every ``*.expected.json`` (the corpus' and ours)."""

from __future__ import annotations

from fap.fba.decoder import Plane


def plane_record(p: Plane) -> dict:
    f = p.frame
    return {
        "index": p.index,
        "intra": p.intra,
        "mask": p.mask,
        "skip": p.skip,
        "rate_code": list(p.rate_code) if p.rate_code else None,
        "time_code": list(p.time_code) if p.time_code else None,
        "fap": {str(k): int(v) for k, v in f.faps.items()} if f else None,
        "viseme": list(f.viseme.as_tuple()) if f and f.viseme else None,
        "expression": list(f.expression.as_tuple()) if f and f.expression else None,
        "bap": {str(k): v for k, v in p.bap.items()} if p.bap is not None else None,
    }


def first_difference(got: list[dict], want: list[dict]) -> str | None:
    """Where two lists of plane records first differ, in words; None when they are equal."""
    for g, w in zip(got, want, strict=False):
        if g != w:
            keys = [k for k in w if g.get(k) != w[k]]
            k = keys[0]
            if isinstance(w[k], dict) and isinstance(g.get(k), dict):
                sub = sorted(set(w[k]) | set(g[k]), key=str)
                n = next(n for n in sub if g[k].get(n) != w[k].get(n))
                return f"plane {w['index']} {k}[{n}]: got {g[k].get(n)}, expected {w[k].get(n)}"
            return f"plane {w['index']} {k}: got {g.get(k)}, expected {w[k]}"
    if len(got) != len(want):
        return f"{len(got)} planes decoded, expected {len(want)}"
    return None
