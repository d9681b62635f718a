# orientlab: two commands do all the set-up on a machine that has only Python 3.
#   make lab    create .venv if needed and open the workbook in JupyterLab
#   make test   create .venv if needed, lint, run every test and execute every notebook
#   make check  lint and the unit tests that need no sandbox, kernel or browser (while editing)
#   make release / make grade SUBMISSIONS=folder   the instructor tools (see docs/instructors.md)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
PIP    := $(BIN)/python -m pip --disable-pip-version-check -q
NBVAL  := $(BIN)/python -m pytest --nbval-lax --nbval-current-env -p no:cacheprovider -q
# Tests draw without a screen; `make lab` and `make practice` must not inherit this (the
# kernel would then draw nothing at all), so it is set for the test targets only.
TEST_ENV := MPLBACKEND=Agg

# Jupyter refuses to run as root without --allow-root (containers and CI run as root).
ROOT_FLAG := $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)

.PHONY: all venv upgrade lab practice test check lint unit notebooks browser bench bench-grading release grade clean

all: test

# requirements.txt is the lock: the exact version of every runtime and dev dependency that
# `make test` passed with (one row per Python where versions differ). Every install path takes
# it as constraints: here, the Gradescope bundle's setup.sh, environment.yml. uv installs it
# (several times faster than pip on a new venv) and compiles the bytecode as pip does (without it
# every kernel compiles sympy and matplotlib again: 3 s instead of 1 per start); plain pip when uv
# cannot be installed.
# INSTALLER=pip skips uv.
LOCK := requirements.txt
UV   := $(BIN)/uv
INSTALLER ?= uv
$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@if [ "$(INSTALLER)" = uv ] && $(PIP) install -c $(LOCK) uv; then \
	  echo "$(UV) pip install -c $(LOCK) -e '.[lab,dev]'"; \
	  $(UV) pip install --python $(BIN)/python -q --compile-bytecode -c $(LOCK) -e '.[lab,dev]'; \
	else \
	  echo "uv could not be installed: installing with pip instead"; \
	  $(PIP) install --upgrade pip && $(PIP) install -c $(LOCK) -e '.[lab,dev]'; \
	fi
	touch $(STAMP)

# A new lock from the newest releases that pyproject.toml's ranges allow, then the whole test
# suite on it; commit requirements.txt only if `make test` passed.
upgrade: $(STAMP)
	$(UV) pip compile pyproject.toml --extra lab --extra dev --universal --python-version 3.10 --upgrade \
	  --custom-compile-command "make upgrade" -q -o $(LOCK)
	$(MAKE) --no-print-directory test

venv: $(STAMP)

# JupyterLab settings of this workbook: widget state is saved with the notebook, so a notebook
# reopened later shows its sliders instead of "Error displaying widget: model not found".
LAB_OVERRIDES := $(VENV)/share/jupyter/lab/settings/overrides.json
$(LAB_OVERRIDES): $(STAMP) Makefile
	mkdir -p $(dir $@)
	echo '{"@jupyter-widgets/jupyterlab-manager:plugin": {"saveState": true}}' > $@

# LAB_ARGS for extra JupyterLab options, e.g. make lab LAB_ARGS="--ip=0.0.0.0 --port=8890";
# LAB_DIR for the folder it opens (the browser test opens a practice copy this way).
LAB_DIR ?= notebooks
lab: $(STAMP) $(LAB_OVERRIDES)
	$(BIN)/jupyter lab --notebook-dir=$(LAB_DIR) --ServerApp.open_browser=False $(ROOT_FLAG) $(LAB_ARGS)

# A working copy without the solutions, for studying on your own: made once, never overwritten.
practice: $(STAMP)
	test -d practice || $(BIN)/orientlab release --source notebooks --out practice
	$(MAKE) --no-print-directory lab LAB_DIR=practice

lint: $(STAMP)
	$(BIN)/ruff check orientlab tests bench

unit: $(STAMP)
	@command -v bwrap >/dev/null || echo "NOTE: bubblewrap is missing: tests/test_sandbox.py is SKIPPED and the \
	grading tests run without the sandbox; install it with: sudo apt-get update && sudo apt-get install -y bubblewrap"
	@command -v meson >/dev/null && command -v ninja >/dev/null || echo "NOTE: meson or ninja is missing: \
	tests/test_old_bubblewrap.py (grading under Gradescope's bubblewrap 0.6.1) is SKIPPED; install them with: \
	sudo apt-get update && sudo apt-get install -y meson ninja-build libcap-dev pkg-config"
	$(TEST_ENV) $(BIN)/python -m pytest --doctest-modules orientlab tests --ignore-glob="*test_browser*.py" \
	  -n $(TEST_WORKERS) --dist loadfile

# Every source notebook runs with every check correct; the release runs with every check
# "not attempted" (ORIENTLAB_EXPECT turns any other status into a failing cell).
notebooks: $(STAMP)
	$(TEST_ENV) ORIENTLAB_EXPECT=correct $(NBVAL) notebooks
	rm -rf build/release-test
	$(BIN)/orientlab release --source notebooks --out build/release-test
	$(TEST_ENV) ORIENTLAB_EXPECT=not-attempted $(NBVAL) build/release-test
	rm -rf build/release-test

# The workbook as a student sees it: JupyterLab started by `make lab`, driven in headless
# Chromium (Debian's chromium, no browser download). Skipped, saying how to install it, when
# /usr/bin/chromium is missing.
browser: $(STAMP)
	@if [ -x /usr/bin/chromium ]; then \
	  $(BIN)/python -m pytest -p no:cacheprovider -q tests/test_browser*.py; \
	else \
	  echo "SKIPPED the browser test: /usr/bin/chromium is missing."; \
	  echo "  install it with: sudo apt-get update && sudo apt-get install -y chromium fonts-liberation"; \
	fi

test: lint unit notebooks browser

# The quick part of make test, for while you edit: lint, the doctests and every unit test that needs
# no sandbox, no Jupyter kernel and no browser. Left out: the test files below (they grade notebooks
# in kernels, sandboxed, or drive a browser), the tests marked `kernel` (pyproject.toml) in files
# that also hold quick ones, and the one test of test_plot.py that runs a notebook under nbclient.
SLOW_TESTS := browser browser_figures gradescope grading hostile_class old_bubblewrap parent sandbox \
  stale verdict_sweep
check: lint
	$(TEST_ENV) $(BIN)/python -m pytest -p no:cacheprovider -q --doctest-modules orientlab tests \
	  $(foreach t,$(SLOW_TESTS),--ignore=tests/test_$(t).py) -m "not kernel" \
	  --deselect tests/test_plot.py::test_rpy_explorer_run_headless_leaves_a_picture_and_its_sliders_state \
	  -n $(TEST_WORKERS) --dist loadfile

# The unit tests run in one worker per core (pytest-xdist), each module whole in one worker so that
# its graded class is graded once; TEST_WORKERS=0 runs them in this process (e.g. to debug one).
TEST_WORKERS ?= auto

bench: $(STAMP)
	$(BIN)/python bench/bench_numeric.py
	$(BIN)/python bench/accuracy.py
	$(BIN)/python bench/bench_checker.py

# orientlab grade beside nbgrader autograde on the same class; nbgrader lives in its own venv
# (a bench-only dependency: the `bench` extra), never in .venv.
NBGRADER_VENV := build/nbgrader-venv
$(NBGRADER_VENV)/.installed-stamp: pyproject.toml
	test -x $(NBGRADER_VENV)/bin/python || $(PYTHON) -m venv $(NBGRADER_VENV)
	$(NBGRADER_VENV)/bin/python -m pip --disable-pip-version-check -q install -e '.[bench]'
	touch $@

bench-grading: $(STAMP) $(NBGRADER_VENV)/.installed-stamp
	$(BIN)/python bench/bench_grading.py --nbgrader $(NBGRADER_VENV)/bin/python

# Instructor tools: the student version of the notebooks, and grading a folder of submissions.
release: $(STAMP)
	$(BIN)/orientlab release --source notebooks --out release

SUBMISSIONS ?= submissions
JOBS ?= 2
grade: $(STAMP)
	$(BIN)/orientlab grade $(SUBMISSIONS) --jobs $(JOBS)

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
