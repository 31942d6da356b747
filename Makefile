PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint bench tables clean

$(STAMP): pyproject.toml
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	# --no-compile: Python compiles what is imported when it is first imported, instead of
	# every file of every package at install (20 s of a 35 s install)
	$(BIN)/python -m pip install --quiet --no-compile -e '.[dev,dask]'
	$(BIN)/python -m dockctl.sim  # compile the core into numba's cache once
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/dockctl run scenarios/current_sweep.yaml

test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(STAMP)
	$(BIN)/python bench/bench_core.py

tables: $(STAMP)  # the README's measured tables, recorded in docs/tables.md
	$(BIN)/python docs/tables.py --write

clean:
	rm -rf $(VENV) runs .pytest_cache
