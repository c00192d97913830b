# The two commands anyone needs on a fresh clone: `make demo` and `make test`.
# Each creates .venv and installs the project into it when needed.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The kernels compiled ahead of time (setup.py): rebuilt in place when their source changes.
NATIVE := $(VENV)/.native
KERNEL_SOURCES := setup.py tamgen/jit.py tamgen/native_build.py tamgen/detmath.py \
	$(wildcard tamgen/*kernels.py render/*kernels.py render/*/*kernels.py)
SEED ?= 1

.PHONY: demo test lint bench packs docs readme clean

# PYTHONWARNINGS: setuptools prints an "Editable installation" notice even with --quiet.
# The kernels (about 18 s of LLVM on 2 cores, once) compile while pip installs the rest
# of the dependencies (about 12 s): the build's own requirements first (read from
# pyproject.toml's [build-system] requires line), then both at once; pip's editable
# build leaves the kernels to this step (TAMGEN_BUILD_KERNELS=0, setup.py).  The
# project's dependencies ask for the same numba and numpy, so pip leaves them in place
# under the running build.
BUILD_REQUIRES = $(shell sed -n 's/^requires = \[\(.*\)\]$$/\1/p' pyproject.toml | tr -d ',')
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(BUILD_REQUIRES)
	$(BIN)/python setup.py --quiet build_ext --inplace 2> $(VENV)/kernels.log & kernels=$$!; \
	PYTHONWARNINGS="ignore:Editable installation" TAMGEN_BUILD_KERNELS=0 \
	  $(BIN)/python -m pip install --quiet --no-build-isolation -e '.[dev]'; deps=$$?; \
	wait $$kernels || { cat $(VENV)/kernels.log >&2; exit 1; }; test $$deps -eq 0
	touch $(STAMP)

# An edited kernel is compiled again (the package would otherwise fall back to the JIT).
# After a fresh install this finds them built, or says once why they could not be
# (the install's own build wrote its notes to .venv/kernels.log).
$(NATIVE): $(STAMP) $(KERNEL_SOURCES)
	$(BIN)/python setup.py --quiet build_ext --inplace
	touch $(NATIVE)

demo: $(NATIVE)
	$(BIN)/tamgen demo -o gallery --force
	@echo "tamgen is installed in $(VENV), not on your PATH: run $(BIN)/tamgen --help, or activate it with . $(BIN)/activate"

# Tests run on every core (pytest-xdist), a test file per worker at a time, so that a
# file's shared fixtures are made once; the slowest files first (tests/conftest.py
# SLOW_FILES), not xdist's order by test count, so that the workers end together.
test: $(NATIVE)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n auto --dist loadfile --no-loadscope-reorder

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_generate.py
	$(BIN)/python benchmarks/bench_render.py
	$(BIN)/python benchmarks/bench_web.py
	$(BIN)/python benchmarks/bench_gltf.py
	$(BIN)/python benchmarks/bench_batch.py
	$(BIN)/python benchmarks/bench_ownership.py
	$(BIN)/python benchmarks/bench_svg.py
	$(BIN)/python benchmarks/bench_author.py

# Regenerate the bundled packs with the tool itself (they are committed).
packs: $(STAMP)
	$(BIN)/tamgen generate --preset pencil --seed $(SEED) -o tams/pencil --force --quiet
	$(BIN)/tamgen generate --preset ink --seed $(SEED) -o tams/ink --force --quiet
	$(BIN)/tamgen inspect tams/pencil
	$(BIN)/tamgen inspect tams/ink

# Regenerate the README's sections that show real output (tests/test_readme.py checks them).
readme: $(STAMP)
	$(BIN)/python docs/update_readme.py

# Refresh the overview picture the README shows.
docs: demo
	mkdir -p docs
	cp gallery/overview.png docs/overview.png

clean:
	rm -rf $(VENV) gallery build *.egg-info
	find tamgen render -name '_*_native.*' -delete
