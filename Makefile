# tabby_widget: the two commands a user needs.
#   make lab   set everything up, open JupyterLab on the quickstart notebook
#   make test  set everything up, run lint, type checks and every test
# Everything else here is what those two depend on.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
BUNDLE := tabby_widget/static/widget.js
JS_SRC := $(filter-out %.test.ts,$(wildcard js/src/*.ts)) js/package.json js/package-lock.json \
          js/build.mjs js/tsconfig.json

.PHONY: lab test setup system lint check-js bench clean

# jupyter refuses to run as root unless told; containers and CI machines often are root
ROOT_FLAG := $(if $(filter 0,$(shell id -u)),--allow-root)

lab: setup
	$(BIN)/jupyter lab $(ROOT_FLAG) notebooks/01_quickstart.ipynb

test: setup lint check-js
	$(BIN)/python -m pytest -ra

setup: system $(STAMP) $(BUNDLE)

system:
	@bash scripts/setup-system.sh

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 >/dev/null
	touch $@

js/node_modules/.package-lock.json: js/package.json js/package-lock.json
	cd js && npm ci --no-audit --no-fund

$(BUNDLE): $(JS_SRC) js/node_modules/.package-lock.json
	cd js && npm run build

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

check-js: js/node_modules/.package-lock.json
	cd js && npm run check

bench: setup
	$(BIN)/python benchmarks/bench_build.py

clean:
	rm -rf $(VENV) js/node_modules tabby_widget/static
