"""The shared kit every package may use: the one user-facing error type, the safe YAML loader,
the field checks built on it, and output paths that never overwrite."""
