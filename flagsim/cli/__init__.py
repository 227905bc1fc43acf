"""Top layer: command-line entry points."""
