"""Experiment specs shipped with the package: ``quick.toml`` and ``paper.toml``."""
