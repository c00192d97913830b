# The two commands anyone needs on a fresh clone: `make demo` and `make test`.
# Each creates .venv and installs the project into it when needed.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SEED ?= 1

.PHONY: demo test lint bench packs docs readme clean

# PYTHONWARNINGS: setuptools prints an "Editable installation" notice even with --quiet.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/tamgen demo -o gallery --force
	@echo "tamgen is installed in $(VENV), not on your PATH: run $(BIN)/tamgen --help, or activate it with . $(BIN)/activate"

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q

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
