"""halftone: shaded pictures of planar polygons by Warnock's area subdivision (1969)."""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("halftone")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
