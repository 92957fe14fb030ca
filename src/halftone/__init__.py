"""halftone: shaded pictures of planar polygons by Warnock's area subdivision (1969)."""


def __getattr__(name: str):
    # __version__ on demand: importlib.metadata costs some 40 ms of every
    # command's start, and a batch script starts one command per scene.
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("halftone")
        except PackageNotFoundError:  # running from a source tree that was never installed
            return "0+unknown"
    raise AttributeError(f"module 'halftone' has no attribute {name!r}")
