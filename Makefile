# The two set-up commands: `make run` and `make test`. Both create the virtual environment when
# missing, install the project with its dependencies and the system packages it needs.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SCENE  ?= mine
HOST   ?= 127.0.0.1
PORT   ?= 8000

.PHONY: run test test-corpus install system lint typecheck pytest bench clean

$(STAMP): pyproject.toml
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	@touch $@

install: $(STAMP)

system:
	@bash scripts/system-packages.sh --browser

run: system install
	$(VENV)/bin/explorer serve --host $(HOST) --port $(PORT) --scene $(SCENE)

lint: install
	$(VENV)/bin/ruff check explorer server tests benchmarks

typecheck: install
	$(VENV)/bin/mypy

pytest: install
	$(VENV)/bin/pytest -q -x --durations=15

test: system install lint typecheck pytest

test-corpus: install  # every corpus scene x every strategy (hours); fetch the mesh scenes first
	EXPLORER_CORPUS_TESTS=1 $(VENV)/bin/pytest -q tests/bench/test_corpus_invariant.py

bench: system install
	$(VENV)/bin/explorer bench --out out/bench

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache out
	find explorer -name '*.nbi' -delete -o -name '*.nbc' -delete  # numba's caches miss edits to inlined helpers
