# Two targets a new user needs: `make demo` and `make test`. Both create a virtual
# environment inside the checkout (.venv) and install what they need into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test lint docs bench clean

$(BIN)/gwac: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev,docs,bench,peers]"
	touch $(BIN)/gwac

demo: $(BIN)/gwac
	$(BIN)/gwac demo --out gwac-demo

# ruff, the documentation site with warnings as errors, then the tests (with the docstring
# examples as doctests)
test: $(BIN)/gwac
	$(BIN)/ruff check src tests benchmarks
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	$(BIN)/python -m pytest

lint: $(BIN)/gwac
	$(BIN)/ruff check src tests benchmarks

# The documentation site (mkdocs.yml, docs/) into site/.
docs: $(BIN)/gwac
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

bench: $(BIN)/gwac
	$(BIN)/python benchmarks/visibility.py
	$(BIN)/python benchmarks/ga.py
	$(BIN)/python benchmarks/dynamic.py
	$(BIN)/python benchmarks/startup.py

clean:
	rm -rf $(VENV) gwac-demo site .pytest_cache .ruff_cache .hypothesis
