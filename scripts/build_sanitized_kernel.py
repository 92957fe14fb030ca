"""Build halftone's cffi extension into a folder, with the CFLAGS and LDFLAGS of the
environment (`make sanitize` passes -fsanitize=address,undefined there).

    python scripts/build_sanitized_kernel.py build/sanitize

The folder gets halftone/_halftone_kernel*.so beside a copy of the package's
Python files, so that PYTHONPATH=build/sanitize imports this build instead of
the installed one.  Run from the project root (the build script's C sources
are relative to it).
"""
import importlib.util
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(out: str) -> int:
    out_dir = Path(out).resolve()
    package = out_dir / "halftone"
    if package.exists():
        shutil.rmtree(package)
    package.mkdir(parents=True)
    for source in (ROOT / "src" / "halftone").glob("*.py"):
        shutil.copy2(source, package / source.name)
    spec = importlib.util.spec_from_file_location("_build_kernel", ROOT / "src" / "halftone" / "_build_kernel.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    ffi = build.ffibuilder
    # cffi compiles inside tmpdir: make the build script's relative C paths absolute.
    module, source, extension, kwds = ffi._assigned_source
    kwds = dict(kwds, sources=[str(ROOT / p) for p in kwds["sources"]],
                include_dirs=[str(ROOT / p) for p in kwds.get("include_dirs", [])])
    ffi._assigned_source = (module, source, extension, kwds)
    library = ffi.compile(tmpdir=str(out_dir / "tmp"), verbose=False)
    built = Path(library)
    target = package / built.name
    shutil.copy2(built, target)
    print(f"built {target.relative_to(ROOT) if target.is_relative_to(ROOT) else target}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: build_sanitized_kernel.py OUT_DIR")
    sys.exit(main(sys.argv[1]))
