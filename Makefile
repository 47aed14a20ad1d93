# Uncertainty, Least Squares & Robust Costs -- build and test entry points.
#
#   make book    bootstrap .venv if needed, execute every chapter (in parallel), build _build/html
#   make test    bootstrap .venv if needed, build the book, run the whole suite
#   make check   the contributors' fast tier: lint, then the tests that need no sandbox, browser or book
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

.PHONY: venv book test check lint figures lock clean clean-cache stubs bench release autograder

venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@# uv installs the lock in about 15 s where pip takes 80 s.  It is itself pinned in the
	@# lock and installed by pip first; every file is checked against the lock's hashes, so
	@# taking each pin from whichever index has it (unsafe-best-match) cannot change what
	@# is installed.  Where uv cannot run, pip installs the same lock.
	awk '/^uv==/{p=1} p{print; if ($$0 !~ /\\$$/) exit}' requirements.lock > $(VENV)/uv.lock
	{ $(BIN)/python -m pip install --quiet --no-compile --require-hashes --no-deps -r $(VENV)/uv.lock \
	  && $(BIN)/uv pip install --quiet --python $(BIN)/python --index-strategy unsafe-best-match \
	       --require-hashes --no-deps -r requirements.lock; } \
	  || $(BIN)/python -m pip install --quiet --no-compile --require-hashes --no-deps -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m pip check
	@# Byte-compile everything once, here (25 s): nothing else may write byte-code.  The
	@# grader's sandbox imports NumPy and SciPy read-only (uncompiled, SciPy's stats took
	@# 35 s of a worker's start), and with PYTHONDONTWRITEBYTECODE set, as on the CI
	@# machine, every process compiled Sphinx, docutils, Jupyter and pytest afresh
	@# (a no-change book build: 17.8 s, 11.7 s compiled).
	@# (Packages' own test folders are a quarter of the bytes, and nothing here imports them.)
	$(BIN)/python -m compileall -q -j 0 -x '/tests/' $$($(BIN)/python -c "import sysconfig; print(sysconfig.get_paths()['purelib'])") > /dev/null
	@touch $(STAMP)

# Figures are rendered by the chapters that show them, once per build (see
# course/book/figures.py); `make figures` runs the same builders without the book.
book: venv
	$(BIN)/python -m course.book.build

figures: venv
	$(BIN)/python -m course.book.figures --out _build/figures

# The suite runs on every core (pytest-xdist); tests that grade in sandboxes share one
# worker (tests/conftest.py says why).  TEST_JOBS=0 runs it in this one process;
# TESTS=tests/labs runs only those (bench/suite_bench.py --quick does).
TEST_JOBS ?= $(shell nproc 2>/dev/null || echo 2)
TESTS ?=

test: venv book
	$(BIN)/python -m pytest -n $(TEST_JOBS) --dist loadgroup $(TESTS)

# The contributors' fast tier: what needs neither the sandbox corpora, nor a browser, nor a
# book build (tests/conftest.py says what --fast leaves out).  make test stays the whole
# suite, and stays CI's.
check: venv
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n $(TEST_JOBS) --dist loadgroup --fast $(TESTS)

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
