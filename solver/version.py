"""The version of biaxdem, in one place (the package, run stores and specimen stores record it)."""

__version__ = "0.1.0"
