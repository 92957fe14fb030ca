# Wraps the standard tools; `make help` lists the targets.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
KERNEL := csrc/halftone.h csrc/internal.h csrc/classify.c csrc/subdivide.c csrc/scanline.c csrc/coverage.c csrc/scan.c csrc/closed.c csrc/project.c csrc/coplanar.c csrc/memory.c csrc/composite.c csrc/shade.c \
          src/halftone/_build_kernel.py setup.py pyproject.toml

# The C kernel under AddressSanitizer and UndefinedBehaviorSanitizer (and
# float-to-int overflow, which -fsanitize=undefined leaves out in GCC).
CC ?= cc
SANITIZERS := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
SANITIZE_DIR := build/sanitize
KERNEL_C := $(addprefix csrc/,$(shell sed -n 's/^SOURCES = \[\(.*\)\]/\1/p' src/halftone/_build_kernel.py | tr -d '",'))
FUZZ := build/fuzz/fuzz_kernel
FUZZ_SECONDS ?= 180
FUZZ_SEED ?= 1
SANITIZER_ENV := LD_PRELOAD="$$($(CC) -print-file-name=libasan.so)" \
    ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

.PHONY: help install test bench scenes clean sanitize fuzz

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
# for an outside renderer), editable as install is; `make test` does without it.
$(VENV)/.installed-bench: $(KERNEL)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e ".[test,bench]"
	touch $(VENV)/.installed $@

bench: $(VENV)/.installed-bench  ## run the benchmarks (core: against a numpy z-buffer; methods; aa) into bench-out/
	$(BIN)/python -m halftone.bench

sanitize: install  ## the test suite against the C kernel built with ASan and UBSan
	$(BIN)/python -c "import setuptools" 2>/dev/null || $(BIN)/python -m pip install --quiet setuptools
	CFLAGS="$(SANITIZERS) -fno-omit-frame-pointer -g" LDFLAGS="$(SANITIZERS)" \
	    $(BIN)/python scripts/build_sanitized_kernel.py $(SANITIZE_DIR)
	$(SANITIZER_ENV) PYTHONPATH=$(SANITIZE_DIR) $(BIN)/python -c \
	    "import halftone._halftone_kernel as k; assert '$(SANITIZE_DIR)/' in k.__file__, k.__file__"
	$(SANITIZER_ENV) PYTHONPATH=$(SANITIZE_DIR) $(BIN)/python -m pytest -p no:cacheprovider

fuzz: $(FUZZ)  ## fuzz the C kernel under ASan and UBSan for FUZZ_SECONDS (180) of CPU time
	timeout $$(( $(FUZZ_SECONDS) * 2 + 60 )) $(FUZZ) -max_total_time=$(FUZZ_SECONDS) -runs=1000000000 -seed=$(FUZZ_SEED)

$(FUZZ): csrc/fuzz_kernel.c $(KERNEL_C) csrc/halftone.h csrc/internal.h
	mkdir -p $(@D)
	$(CC) -std=c99 -O1 -g -fno-omit-frame-pointer $(SANITIZERS) -pthread -Icsrc csrc/fuzz_kernel.c $(KERNEL_C) -lm -o $@

scenes: install  ## rewrite the example scenes in scenes/
	$(BIN)/python scripts/make_scenes.py

clean:  ## remove the build and the environment
	rm -rf build $(VENV) src/*.egg-info src/halftone/*.so src/halftone/_halftone_kernel.c bench-out
