"""The ``selfright`` command line: a thin shell over the library."""

from selfright.cli.app import app, main

__all__ = ["app", "main"]
