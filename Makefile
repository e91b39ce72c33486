# The two commands of the README. Both create .venv when missing and install the package into it.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

.PHONY: test reproduce lint typecheck format bench fuzz docs clean

$(STAMP): pyproject.toml
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,ray,slurm,minigrid,tensorboard]'
	@touch $(STAMP)

# The suite runs on every core (pytest-xdist), one test file per worker at a time: the files share
# module-level caches (compiled layouts, built domains) that would otherwise be rebuilt per worker.
test: $(STAMP)
	PATH="$(abspath $(VENV))/bin:$$PATH" $(VENV)/bin/pre-commit run --all-files
	$(PY) -m pytest -q -n auto --dist loadfile
	$(VENV)/bin/mkdocs build --strict --quiet

reproduce: $(STAMP)
	$(VENV)/bin/landmark-rl reproduce
	$(PY) benchmarks/beyond_generated.py experiments/beyond_generated.toml --out results/beyond_generated --quiet

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks tools

typecheck: $(STAMP)
	$(VENV)/bin/mypy

format: $(STAMP)
	$(VENV)/bin/ruff check --fix src tests benchmarks tools
	$(VENV)/bin/ruff format src tests benchmarks tools

# The documentation site (mkdocs, API reference from the docstrings) into site/; strict: a broken
# link or docstring warning fails.
docs: $(STAMP)
	$(VENV)/bin/mkdocs build --strict

bench: $(STAMP)
	$(PY) benchmarks/run.py
	$(PY) benchmarks/size_sweep.py --max-states $(BENCH_MAX_STATES)
	$(PY) benchmarks/minigrid_speed.py
	$(PY) benchmarks/continuous_speed.py

# The sparse model's size sweep (grids of 9×9 rooms) goes up to this many states in `make bench`;
# `make bench BENCH_MAX_STATES=1100000` runs it to the 1001×1001 map and beyond (~2 min).
BENCH_MAX_STATES ?= 110000

# 10 000 mutated inputs (corpus, maps, specs, .POMDP exports, manifests), each in a worker capped
# at 4 GiB of address space and 10 s; prints a table and fails on any non-package exception.
FUZZ_CASES ?= 10000
FUZZ_SEED ?= 0
fuzz: $(STAMP)
	PYTHONPATH=src $(PY) tools/fuzz.py --cases $(FUZZ_CASES) --seed $(FUZZ_SEED)

clean:
	rm -rf $(VENV) results site .pytest_cache
