"""The toolbox's version (one place: the package, the FMU's description, the CLI)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
