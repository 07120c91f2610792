# Two entry points on a fresh machine (Python + pip only):
#   make demo   installs pycal in .venv and calibrates the shipped C35 study
#   make test   installs pycal with its test extras in .venv and runs the test suite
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
	$(BIN)/pytest -q

.PHONY: install demo test
