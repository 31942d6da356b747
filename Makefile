PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install run test test-fast lint docs bench tables clean

# the example controller plugin (docs/controllers.md), installed beside dockctl
EXAMPLE := examples/dockctl-los-pid

$(STAMP): pyproject.toml $(EXAMPLE)/pyproject.toml
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	# uv resolves and installs the same versions from the same index as pip, in seconds rather
	# than half a minute; pip does it where uv cannot be had or cannot reach the index
	$(BIN)/python -m pip install --quiet uv && $(BIN)/uv pip install --quiet \
		--python $(BIN)/python $${PIP_INDEX_URL:+--index-url $$PIP_INDEX_URL} \
		$${PIP_FIND_LINKS:+--find-links $$PIP_FIND_LINKS} -e '.[dev,dask,docs,vision]' -e $(EXAMPLE) \
		|| $(BIN)/python -m pip install --quiet --no-compile -e '.[dev,dask,docs,vision]' -e $(EXAMPLE)
	# byte-compiled on every core at once rather than file by file by pip, dockctl's own
	# modules too: where PYTHONDONTWRITEBYTECODE is set, every process would compile them
	# (not the packages' own tests, nor the installers, which no dockctl process imports)
	$(BIN)/python -m compileall -q -j 0 -x '/tests?/|/site-packages/(pip|setuptools|pkg_resources)/' $(VENV)/lib dockctl
	$(BIN)/python -m dockctl.sim  # compile the core into numba's cache once
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/dockctl run scenarios/current_sweep.yaml

# the whole suite, its ten slowest tests named at its end
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile --durations=10

# the tests that are neither slow nor start processes, Dask or a browser: under 30 s
FAST := not slow and not process and not dask and not browser
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadfile --durations=5 -m "$(FAST)"

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# the manual as a site (mkdocs-material), warnings as errors; the reference pages are generated
# from the code at every build (docs/gen_reference.py)
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs build --strict --quiet

bench: $(STAMP)
	$(BIN)/python bench/bench_core.py

tables: $(STAMP)  # the guide's measured tables, recorded in docs/tables.md
	$(BIN)/python docs/tables.py --write

clean:
	rm -rf $(VENV) runs .pytest_cache
