# bagwec developer targets. `make test` is what CI runs (.ci/run).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.bagwec-installed

.PHONY: venv test test-fast test-slow lint bench demo

venv: $(STAMP)

# Reinstalls when pyproject.toml changes; creates the venv only if it is missing.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[dev]'
	touch $(STAMP)

test: test-fast test-slow

test-fast: venv
	$(PY) -m pytest -q -m "not slow"

# Exit status 5 (no test collected) is success for the slow tier only.
test-slow: venv test-fast
	$(PY) -m pytest -q -m slow; status=$$?; \
	if [ $$status -eq 5 ]; then echo "no slow tests collected"; exit 0; fi; exit $$status

lint: venv
	$(VENV)/bin/ruff check src tests $(wildcard benchmarks) scenarios
	$(PY) scripts/check_architecture.py

bench: venv
	@set -e; for script in benchmarks/*.py; do \
	  [ -e "$$script" ] || continue; \
	  echo "== $$script"; $(PY) "$$script"; \
	done

demo: venv
	$(VENV)/bin/bagwec run scenarios/default.toml --out runs/demo
