"""The package version, in one place (the base layer: importable from every module)."""

__version__ = "0.1.0"
