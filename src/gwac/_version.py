"""The package version (kept apart so that ``gwac --version`` imports nothing heavy)."""

__version__ = "0.13.0"
