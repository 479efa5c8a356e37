# Entry points of undulate. Every target bootstraps .venv from pyproject.toml if it is absent.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test sweep freq freq-bodies bench clean-cache clean-venv

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/undulate simulate --config configs/experiments/simulate.yaml

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q

sweep: $(STAMP)
	$(BIN)/undulate sweep-stiffness --config configs/experiments/sweep_stiffness.yaml --out results/sweep-stiffness

freq: $(STAMP)
	$(BIN)/undulate sweep-frequency --config configs/experiments/sweep_frequency.yaml --out results/sweep-frequency

freq-bodies: $(STAMP)  # the non-uniform bodies (3,5,4) and (5,1,5) of the README's frequency claim
	$(BIN)/undulate sweep-frequency --config configs/experiments/sweep_frequency_fig13.yaml --out results/sweep-frequency-bodies

bench: $(STAMP)
	$(BIN)/python -m undulate.bench

clean-cache:  # compiled kernels (numba); they rebuild on the next run
	find undulate -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' -o -name 'numba-*' \) -prune -exec rm -rf {} +

clean-venv:
	rm -rf $(VENV)
