# Every target creates .venv and installs into it when needed, so each one works
# as the first command on a fresh machine.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
BENCH_INSTALLED := $(VENV)/.installed-bench

.PHONY: install native test demo bench readme-bench notebooks docs clean

# the native core (cpp/) is compiled by the install: a change to it re-installs, which recompiles what changed
$(INSTALLED): pyproject.toml CMakeLists.txt $(wildcard cpp/*.cpp cpp/*.hpp)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[all]"
	touch $@

$(BENCH_INSTALLED): $(INSTALLED)
	$(BIN)/python -m pip install --quiet -e ".[all,bench]"
	touch $@

install: $(INSTALLED)

# After a change to cpp/: recompile only the files that changed, in build/ (an install in pip's isolated
# build environment recompiles everything, its paths being new each time). The build requirements are
# pyproject.toml's, installed in the venv.
native: | $(INSTALLED)
	$(BIN)/python -c 'import subprocess, sys, tomllib; requires = tomllib.load(open("pyproject.toml", "rb"))["build-system"]["requires"]; subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", *requires])'
	$(BIN)/python -m pip install --quiet --no-build-isolation --no-deps -e .
	touch $(INSTALLED)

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

# bench_figures.py saves issue 17's figures for readme-bench, which writes them into README.md's performance table
bench: $(BENCH_INSTALLED)
	$(BIN)/python benchmarks/bench_figures.py --json out/bench/figures.json
	$(BIN)/python benchmarks/bench_dynamics.py
	$(BIN)/python benchmarks/bench_native.py
	$(BIN)/python benchmarks/bench_native_loop.py
	$(BIN)/python benchmarks/bench_actuation.py
	$(BIN)/python benchmarks/bench_closed_loop.py
	$(BIN)/python benchmarks/bench_sweep.py
	$(BIN)/python benchmarks/bench_bem.py
	$(BIN)/python benchmarks/bench_budgets.py

readme-bench: | $(INSTALLED)
	$(BIN)/python benchmarks/readme_table.py out/bench/figures.json

notebooks: $(INSTALLED)
	$(BIN)/jupyter lab notebooks/

docs: $(INSTALLED)
	$(BIN)/python docs/make_figures.py

clean:
	rm -rf $(VENV) out build dist *.egg-info
