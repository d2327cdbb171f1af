"""Bitstream conformance: a checker for FBA streams, reference streams with their expected values, and a
self-test that runs the whole suite against this toolkit's decoder and encoder."""
