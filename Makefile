# pathplan: every target builds its own virtual environment in .venv if needed.
# Two install stamps: the package alone (demo, bench, reproduce), and the package with
# the development tools, Ray and the baselines' ORCA (install, test, lint).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEV    := $(VENV)/.installed-dev
SEEDS  ?= 0 1 2

.PHONY: install demo test lint bench reproduce clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	touch $(STAMP)

$(DEV): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,ray,baselines]'
	touch $(DEV)

install: $(DEV)

## The main job: the paper's experiment (10^6 episodes) on the default world, with figures,
## each time into a new runs/demo-<time>/ (the plan figure as plan.png in it).
demo: $(STAMP)
	d=runs/demo-$$(date +%Y%m%d-%H%M%S) && \
	$(BIN)/pathplan plan worlds/fig1.yaml --deterministic --plot $$d/plan.png && \
	$(BIN)/pathplan learn worlds/fig1.yaml --out $$d

test: $(DEV)
	$(BIN)/python -m pytest

lint: $(DEV)
	$(BIN)/ruff check pathplan_cli tests benchmarks scripts
	$(BIN)/ruff format --check pathplan_cli tests benchmarks scripts
	$(BIN)/lint-imports --no-cache

bench: $(STAMP)
	$(BIN)/pathplan bench worlds/fig1.yaml

## The paper's Sect. 4 for each seed in SEEDS, then the figures and the table in docs/.
reproduce: $(STAMP)
	$(BIN)/pathplan reproduce $(foreach s,$(SEEDS),--seed $(s)) --out runs/reproduce --docs docs --readme README.md --force

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
