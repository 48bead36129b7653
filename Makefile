# tabby_widget: the two commands a user needs.
#   make lab   set everything up, open JupyterLab on the quickstart notebook
#   make test  set everything up, run lint, type checks and every test
# For development (each sets up first, too):
#   make lint   ruff (lint + format check) and mypy (the package's type hints)
#   make docs   the API reference from the docstrings -> build/docs/index.html
#   make fuzz   the long fuzz run (hypothesis profiles and the hostile-file corpus)
#   make bench  every benchmark in benchmarks/, full size
# Everything else here is what those depend on.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
BUNDLE := tabby_widget/static/widget.js
JS_SRC := $(filter-out %.test.ts,$(wildcard js/src/*.ts)) js/package.json js/package-lock.json \
          js/build.mjs js/tsconfig.json
BENCH  := $(sort $(wildcard benchmarks/bench_*.py))

.PHONY: lab test setup system lint check-js docs fuzz bench clean

# jupyter refuses to run as root unless told; containers and CI machines often are root
ROOT_FLAG := $(if $(filter 0,$(shell id -u)),--allow-root)

lab: setup
	$(BIN)/jupyter lab $(ROOT_FLAG) notebooks/01_quickstart.ipynb

test: setup lint check-js
	$(BIN)/python -m pytest -ra

setup: system $(STAMP) $(BUNDLE)

system:
	@bash scripts/setup-system.sh

# Reinstalls whenever pyproject.toml changes, so a new dependency (or a changed version
# or licence field, which the installed metadata carries) reaches the venv.
# The kernel runs with numpy's huge-page advice off: with transparent huge pages in
# "madvise" mode (the Debian and Ubuntu default) every array of 4 MB or more is faulted
# in as huge pages, which cost ~1 s of kernel time in the 2.4 s region precompute of a
# 1M-face part on the test machine (numpy issue 31590; benchmarks/bench_large.py).
$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 \
		--env NUMPY_MADVISE_HUGEPAGE 0 >/dev/null
	touch $@

js/node_modules/.package-lock.json: js/package.json js/package-lock.json
	cd js && npm ci --no-audit --no-fund

$(BUNDLE): $(JS_SRC) js/node_modules/.package-lock.json
	cd js && npm run build

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy tabby_widget

check-js: js/node_modules/.package-lock.json
	cd js && npm run check

docs: $(STAMP)
	$(BIN)/python -m mkdocs build --strict
	@echo "open build/docs/index.html"

fuzz: setup
	TABBY_FUZZ=long $(BIN)/python -m pytest -ra tests/test_fuzz_design.py tests/test_hostile_files.py

bench: setup
	@set -e; for script in $(BENCH); do echo "== $$script"; TABBY_PROGRESS=0 $(BIN)/python $$script; done

clean:
	rm -rf $(VENV) js/node_modules tabby_widget/static build/docs
