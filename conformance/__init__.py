"""Bitstream conformance: reference streams and a checker (issue 3; not yet written)."""
