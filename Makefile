# Two entry points for a fresh machine: `make demo` and `make test`.  Both create the
# virtual environment .venv with python3 -m venv and install the package into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
MUTANTS_STAMP := $(VENV)/.installed-mutants
DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test lint bench clean validate mutants docs

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dilatancy figures --output results

lint: $(STAMP)
	$(BIN)/ruff check .

test: lint
	$(BIN)/python -m pytest -q

# Regenerate every committed fit, comparison and closure from the committed data and check
# them against the committed files (docs/validation/validate.py); about 11 min on 2 cores.
validate: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python docs/validation/validate.py

# Mutation testing of the model's equations against the tests that exercise them
# (docs/mutants.md; [tool.mutmut] in pyproject.toml); about 11 min on 2 cores.
$(MUTANTS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,mutants]'
	touch $(MUTANTS_STAMP)

mutants: $(MUTANTS_STAMP)
	$(BIN)/python tools/mutants.py

# The documentation site (docs/conf.py) into build/docs, the gallery (docs/examples/)
# executed, every warning an error; open build/docs/index.html.
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	MPLBACKEND=Agg $(BIN)/python -m sphinx -W --keep-going -b html -d build/doctrees docs build/docs

clean:
	rm -rf $(VENV) results build src/*.egg-info .pytest_cache mutants docs/auto_examples docs/api/generated \
		docs/sg_execution_times.rst

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_steady_shear.py
	$(BIN)/python benchmarks/bench_command_line.py
	$(BIN)/python benchmarks/bench_dem.py
	$(BIN)/python benchmarks/bench_start_up.py
	$(BIN)/python benchmarks/bench_couette_cell.py
	$(BIN)/python benchmarks/bench_couette_cell.py --secondary-flow
