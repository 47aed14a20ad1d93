# Uncertainty, Least Squares & Robust Costs -- build and test entry points.
#
#   make book    bootstrap .venv if needed, execute every chapter (in parallel), build _build/html
#   make test    bootstrap .venv if needed, build the book, run the whole suite
#   make lint    ruff over the repository (configuration in pyproject.toml)
#   make venv    only the bootstrap: .venv from the pinned, hashed requirements.lock
#   make figures render every figure into _build/figures without building the book
#   make lock    re-resolve requirements.in into requirements.lock (needs network)
#   make release the student bundle, _build/release/student.zip (leak-checked)
#   make autograder LAB=<lab>  the Gradescope autograder zip for one lab
#   make bench   time the grader against nbgrader autograde (prints, asserts nothing)

PYTHON  ?= python3.11
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.stamp
SHELL   := /bin/bash

.PHONY: venv book test lint figures lock clean clean-cache stubs bench release autograder

venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@# --no-compile: byte-code is written on first import, for the modules actually used
	$(BIN)/python -m pip install --quiet --no-compile --require-hashes --no-deps -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	@# ...except NumPy and SciPy: the grader's sandbox imports them read-only, without
	@# writing byte-code, so uncompiled they are compiled on every worker start (SciPy's
	@# stats alone took 35 s, past the start-up deadline, in a fresh venv)
	$(BIN)/python -m compileall -q -j 0 $$($(BIN)/python -c "import numpy, scipy, os; print(os.path.dirname(numpy.__file__), os.path.dirname(scipy.__file__))") > /dev/null
	@touch $(STAMP)

# Figures are rendered by the chapters that show them, once per build (see
# course/book/figures.py); `make figures` runs the same builders without the book.
book: venv
	$(BIN)/python -m course.book.build

figures: venv
	$(BIN)/python -m course.book.figures --out _build/figures

test: venv book
	$(BIN)/python -m pytest

lint: venv
	$(BIN)/ruff check .

# The student bundle: the course edition of the book (no reference code on any page),
# the lab stubs with their public checks, a README; leak-checked, then zipped.
release: venv
	$(BIN)/python -m course.release student

# The Gradescope autograder for one lab: make autograder LAB=nis_lab
autograder: venv
	@test -n "$(LAB)" || { echo "usage: make autograder LAB=<lab>"; exit 2; }
	$(BIN)/python -m course.release autograder --lab $(LAB)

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
