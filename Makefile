# Two targets a new user needs: `make demo` and `make test`. Both create a virtual
# environment inside the checkout (.venv) and install what they need into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test lint bench clean

$(BIN)/gwac: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch $(BIN)/gwac

demo: $(BIN)/gwac
	$(BIN)/gwac demo --out gwac-demo

test: $(BIN)/gwac
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest

bench: $(BIN)/gwac
	$(BIN)/python benchmarks/visibility.py
	$(BIN)/python benchmarks/ga.py
	$(BIN)/python benchmarks/dynamic.py

clean:
	rm -rf $(VENV) gwac-demo .pytest_cache .ruff_cache .hypothesis
