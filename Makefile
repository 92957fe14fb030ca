# Wraps the standard tools; `make help` lists the targets.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
KERNEL := csrc/halftone.h csrc/internal.h csrc/classify.c csrc/subdivide.c csrc/scanline.c csrc/coverage.c csrc/scan.c \
          src/halftone/_build_kernel.py setup.py pyproject.toml

.PHONY: help install test bench scenes clean

help:  ## list the targets
	@grep -E '^[a-z]+:.*## ' $(MAKEFILE_LIST) | sed 's/:.*## /\t/'

install: $(VENV)/.installed  ## make the virtual environment and install halftone (compiles the C kernel)

# Editable, so that the tests see the working tree's Python at once; a change
# to the C (or the build) rebuilds the kernel.
$(VENV)/.installed: $(KERNEL)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $@

test: install  ## run the whole test suite
	$(BIN)/python -m pytest

# `make bench` also installs the bench extra (matplotlib for the plots, moderngl
# for an outside renderer); `make test` does without it.
$(VENV)/.installed-bench: $(KERNEL)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet ".[test,bench]"
	touch $(VENV)/.installed $@

bench: $(VENV)/.installed-bench  ## run the benchmarks (core: against a numpy z-buffer; methods; aa) into bench-out/
	$(BIN)/python -m halftone.bench

scenes: install  ## rewrite the example scenes in scenes/
	$(BIN)/python scripts/make_scenes.py

clean:  ## remove the build and the environment
	rm -rf build $(VENV) src/*.egg-info src/halftone/*.so src/halftone/_halftone_kernel.c bench-out
