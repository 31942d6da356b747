PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test lint bench tables clean

$(STAMP): pyproject.toml
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --no-compile -e '.[dev,dask]'
	# byte-compiled on every core at once rather than file by file by pip, dockctl's own
	# modules too: where PYTHONDONTWRITEBYTECODE is set, every process would compile them
	# (not the packages' own tests, nor the installers, which no dockctl process imports)
	$(BIN)/python -m compileall -q -j 0 -x '/tests?/|/site-packages/(pip|setuptools|pkg_resources)/' $(VENV)/lib dockctl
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
