"""Players that turn FAP frames into images: cartoon, morph, Waters 3-D (issue 5; not yet written)."""
