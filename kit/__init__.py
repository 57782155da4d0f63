"""The shared kit every package may use: the one user-facing error type, the safe YAML loader,
the schema adapter (pydantic errors as one line), and output paths that never overwrite."""
