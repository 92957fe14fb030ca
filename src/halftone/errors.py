"""Exceptions halftone raises, each carrying where the problem is."""
from __future__ import annotations


class HalftoneError(Exception):
    """Base class: a problem halftone can explain in one line."""


class SceneError(HalftoneError, ValueError):
    """A scene file is unreadable or invalid.

    ``source`` is the file (or ``<stdin>``), ``path`` the JSON path inside it
    (``polygons[3].vertices[1]``), ``message`` what is wrong there.
    """

    def __init__(self, source: str, path: str, message: str):
        self.source = source
        self.path = path
        self.message = message
        where = f"{source}: {path}: " if path else f"{source}: "
        super().__init__(where + message)


class KernelError(HalftoneError, RuntimeError):
    """The C kernel returned a failure status."""

    def __init__(self, function: str, status: int, reason: str):
        self.function = function
        self.status = status
        super().__init__(f"{function} failed: {reason} (status {status})")
