# bagwec developer targets. `make test` is what CI runs (.ci/run).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.bagwec-installed

.PHONY: venv test test-unit test-fast test-slow lint bench demo platform-deps

venv: $(STAMP)

# Reinstalls when pyproject.toml changes; creates the venv only if it is missing.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[dev]'
	touch $(STAMP)

# Test tiers (markers `slow` and `integration`, registered in pyproject.toml):
#   test-unit  -m "not slow and not integration"  each module on its own, under a minute
#   test-fast  -m "not slow"  the default tier: unit + integration (an FMU build, a BEM
#              solve, scenario and script runs end to end, a few seconds of simulation)
#   test-slow  -m slow        tests of more than about 20 s each (full BEM, long runs)
#   test       test-fast, then test-slow (CI)
# Every tier must collect tests: pytest's exit status 5 (none collected) fails the target.
test: venv
	$(MAKE) test-fast
	$(MAKE) test-slow

test-unit: venv
	$(PY) -m pytest -q -m "not slow and not integration"

test-fast: venv
	$(PY) -m pytest -q -m "not slow"

test-slow: venv
	$(PY) -m pytest -q -m slow

lint: venv
	$(VENV)/bin/ruff check src tests benchmarks scenarios scripts
	$(PY) scripts/check_architecture.py

bench: venv
	@set -e; for script in benchmarks/*.py; do \
	  [ -e "$$script" ] || continue; \
	  echo "== $$script"; $(PY) "$$script"; \
	done

demo: venv
	$(VENV)/bin/bagwec run scenarios/default.toml --out runs/demo

# Debian packages of the win64 FMU binary and its test under wine (`bagwec export-fmu
# --platforms linux64,win64`, tests/fmu/test_platforms.py) and libtbb12, the TBB runtime
# of ecospy (tests/fmu/test_importers.py): installed only when missing.
PLATFORM_PACKAGES := gcc-mingw-w64-x86-64 wine64 libtbb12
platform-deps:
	@missing=""; for pkg in $(PLATFORM_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$pkg 2>/dev/null | grep -q "ok installed" \
	    || missing="$$missing $$pkg"; \
	done; \
	if [ -z "$$missing" ]; then echo "platform-deps: installed ($(PLATFORM_PACKAGES))"; \
	else \
	  sudo=""; [ "$$(id -u)" = 0 ] || sudo=sudo; \
	  echo "platform-deps: installing$$missing"; \
	  $$sudo apt-get update && \
	  $$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; \
	fi
