# Two entry points on a fresh machine (Python + pip only):
#   make demo   installs pycal in .venv and calibrates the shipped C35 study
#   make test   installs pycal with its test extras in .venv, runs the test suite and builds the docs
#   make test-fast  the edit-test loop: ruff and the suite without the tests marked slow (about
#               85 seconds on 2 cores)
#   make docs   builds the documentation site into site/ (warnings are errors)
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/pycal calibrate decks/c35/study.yaml --workers 2

# two pytest-xdist workers, one test file each at a time (a file's module fixtures, such as
# its twins, are computed once); both share one run store (tests/conftest.py). The files go
# out in collection order, the heavy ones first (tests/conftest.py, HEAVY_FIRST): by default
# xdist orders them by their number of tests, and the README's tours (6 tests, 99 s) went last.
# The suite is CPU-bound (its tests run LAMMPS on both cores), so the order saved only 6 s of
# 486; only less work shortens it
PYTEST  := $(BIN)/pytest -q -n 2 --dist loadfile --no-loadscope-reorder

test: $(STAMP)
	$(BIN)/ruff check pycal tests benchmarks examples
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	$(PYTEST) --durations=15

test-fast: $(STAMP)
	$(BIN)/ruff check pycal tests benchmarks examples
	$(PYTEST) -m "not slow"

docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

.PHONY: install demo test test-fast docs
