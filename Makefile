# Two entry points on a fresh machine (Python + pip only):
#   make demo   installs pycal in .venv and calibrates the shipped C35 study
#   make test   installs pycal with its test extras in .venv, runs the test suite and builds the docs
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

test: $(STAMP)
	$(BIN)/ruff check pycal tests benchmarks
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	$(BIN)/pytest -q

docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

.PHONY: install demo test docs
