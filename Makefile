# Every target creates .venv and installs into it when needed, so each one works
# as the first command on a fresh machine.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
BENCH_INSTALLED := $(VENV)/.installed-bench

.PHONY: install test demo bench notebooks docs clean

$(INSTALLED): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[all]"
	touch $@

$(BENCH_INSTALLED): $(INSTALLED)
	$(BIN)/python -m pip install --quiet -e ".[all,bench]"
	touch $@

install: $(INSTALLED)

# ruff (from the dev extra) checks lint and format first, with pyproject.toml's configuration.
# The kernel tests run a second time with numba's bounds checking on (and their own
# cache, so that no unchecked compiled code is reused).
test: $(INSTALLED)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest
	NUMBA_BOUNDSCHECK=1 NUMBA_CACHE_DIR=$(VENV)/numba-boundscheck $(BIN)/python -m pytest -q tests/test_kernels.py

demo: $(INSTALLED)
	$(BIN)/uvms-pin run scenarios/paper_square.toml --out out/paper_square

bench: $(BENCH_INSTALLED)
	$(BIN)/python benchmarks/bench_dynamics.py
	$(BIN)/python benchmarks/bench_closed_loop.py
	$(BIN)/python benchmarks/bench_sweep.py
	$(BIN)/python benchmarks/bench_budgets.py

notebooks: $(INSTALLED)
	$(BIN)/jupyter lab notebooks/

docs: $(INSTALLED)
	$(BIN)/python docs/make_figures.py

clean:
	rm -rf $(VENV) out build dist *.egg-info
