"""The marker tracker: video in, FAPs in the performer's own FAPU out (issue 4; not yet written)."""
