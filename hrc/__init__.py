"""Command line and the wiring of one run."""
