# orientlab: two commands do all the set-up on a machine that has only Python 3.
#   make lab    create .venv if needed and open the workbook in JupyterLab
#   make test   create .venv if needed, lint, run every test and execute every notebook
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
PIP    := $(BIN)/python -m pip --disable-pip-version-check -q
export MPLBACKEND := Agg

# Jupyter refuses to run as root without --allow-root (containers and CI run as root).
ROOT_FLAG := $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)

.PHONY: all venv lab test lint unit notebooks bench release grade clean

all: test

$(STAMP): pyproject.toml requirements.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

lab: $(STAMP)
	$(BIN)/jupyter lab --notebook-dir=notebooks --ServerApp.open_browser=False $(ROOT_FLAG)

lint: $(STAMP)
	$(BIN)/ruff check orientlab tests bench

unit: $(STAMP)
	$(BIN)/python -m pytest --doctest-modules orientlab tests

notebooks: $(STAMP)
	ORIENTLAB_EXPECT=correct $(BIN)/python -m pytest --nbval-lax --nbval-current-env -p no:cacheprovider notebooks

test: lint unit notebooks

bench: $(STAMP)
	$(BIN)/python bench/bench_numeric.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
