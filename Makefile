# Uncertainty, Least Squares & Robust Costs -- build and test entry points.
#
#   make book    bootstrap .venv if needed, execute every chapter, build _build/html
#   make test    bootstrap .venv if needed, build the book, run the whole suite
#   make venv    only the bootstrap: .venv from the pinned, hashed requirements.lock
#   make figures regenerate every figure into _build/figures
#   make lock    re-resolve requirements.in into requirements.lock (needs network)
#   make bench   time the grader against nbgrader autograde (prints, asserts nothing)

PYTHON  ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.stamp
SHELL   := /bin/bash

.PHONY: venv book test figures lock clean clean-cache stubs bench

venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes --no-deps -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	@touch $(STAMP)

book: venv
	$(BIN)/python -m course.book.build

figures: venv
	$(BIN)/python -m course.book.figures --out _build/figures

test: venv book
	$(BIN)/python -m pytest

stubs: venv
	$(BIN)/python -m course.labs.stubs

lock:
	$(BIN)/python -m pip install --quiet pip-tools
	$(BIN)/pip-compile --generate-hashes --allow-unsafe --strip-extras --no-header -o requirements.lock requirements.in

clean-cache:
	rm -rf _build/.jupyter_cache _build/.code-hash

clean:
	rm -rf _build

bench: venv
	$(BIN)/python bench/run.py
