# Entry points of undulate. Every target bootstraps .venv from pyproject.toml if it is absent.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test fuzz sweep freq bench clean-cache clean-venv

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

# The property tests of make test with random examples, 20 times as many (tests/conftest.py).
# SEED=N repeats a run; a failing example also prints its @reproduce_failure line.
fuzz: $(STAMP)
	@seed=$${SEED:-$$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}; \
	echo "make fuzz: hypothesis seed $$seed"; \
	UNDULATE_HYPOTHESIS_PROFILE=fuzz $(BIN)/python -m pytest -q -m hypothesis -p no:cacheprovider \
		--hypothesis-seed=$$seed --hypothesis-show-statistics $(FUZZ_ARGS) \
	|| { echo "make fuzz: FAILED with seed $$seed; repeat this run with: make fuzz SEED=$$seed"; exit 1; }

sweep: $(STAMP)
	$(BIN)/undulate sweep-stiffness --config configs/experiments/sweep_stiffness.yaml --out results/sweep-stiffness

freq: $(STAMP)
	$(BIN)/undulate sweep-frequency --config configs/experiments/sweep_frequency.yaml --out results/sweep-frequency

bench: $(STAMP)
	$(BIN)/python -m undulate.bench

clean-cache:  # compiled kernels (numba); they rebuild on the next run
	find undulate -path '*/__pycache__/*' \( -name '*.nbi' -o -name '*.nbc' -o -name 'numba-*' \) -prune -exec rm -rf {} +

clean-venv:
	rm -rf $(VENV)
