"""cffi build script for the C kernel (out-of-line API mode).

setup.py names this file in ``cffi_modules``; ``pip install .`` runs it.  The
public header ``csrc/halftone.h`` is both the cdef and the #include, so the
declarations Python sees are the ones the C compiles against.
"""
from pathlib import Path

from cffi import FFI

CSRC = Path(__file__).resolve().parents[2] / "csrc"

# Every C source by name: nothing is globbed.
SOURCES = ["classify.c", "subdivide.c", "scanline.c", "coverage.c", "scan.c", "closed.c", "project.c", "coplanar.c", "memory.c", "composite.c", "records.c", "shade.c", "sort.c"]


def _cdef_text(header: Path) -> str:
    """The header without its preprocessor lines, which cdef cannot read."""
    lines = header.read_text().splitlines()
    return "\n".join(line for line in lines if not line.lstrip().startswith("#"))


ffibuilder = FFI()
ffibuilder.cdef(_cdef_text(CSRC / "halftone.h"))
ffibuilder.set_source(
    "halftone._halftone_kernel",
    '#include "halftone.h"',
    # Relative paths: setuptools runs this from the project root.
    sources=[f"csrc/{name}" for name in SOURCES],
    include_dirs=["csrc"],
    # No contraction of a*b+c into FMA: the same bits on every machine.
    extra_compile_args=["-O3", "-std=c99", "-ffp-contract=off", "-pthread"],
    extra_link_args=["-pthread"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
