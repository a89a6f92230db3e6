# Two commands for a new user: `make demo` and `make test`. Each creates (or reuses) the
# virtual environment in .venv, installs the package with bounded dependency versions, and
# installs the system libraries it needs (libusb for open3d, a Java runtime for the OWL
# reasoners) when they are missing and we are root. `make test` also builds the docs strictly.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.wba-installed
BENCH_STAMP := $(VENV)/.wba-bench-installed
MUTATION_STAMP := $(VENV)/.wba-mutation-installed

.PHONY: demo test docs bench conformance mutation setup system-deps browser-deps clean

demo: $(STAMP)
	$(VENV)/bin/wba demo dining-room --report wba-demo-report

# On every core, each test file on one worker (its module fixtures built once); docs/guide/development.md gives the
# suite's size and time.
test: $(STAMP) browser-deps
	$(PY) -m pytest -n auto --dist loadfile

# The user guide, formats and API reference as a site in site/; any warning is an error.
docs: $(STAMP)
	$(PY) -m mkdocs build --strict

bench: $(STAMP) $(BENCH_STAMP)
	$(PY) benchmarks/extraction.py
	$(PY) benchmarks/knowledge_base.py
	$(PY) benchmarks/rules.py
	$(PY) benchmarks/pipeline.py

# The W3C SPARQL suites on the embedded store, Oxigraph and rdflib alone: docs/sparql-conformance.md
conformance: $(STAMP)
	$(PY) -m tests.conformance.report

# Mutation testing (mutmut) of the rules, the KB and the primitives format; rewrites the report in
# docs/testing.md. Slow (hours on two cores; docs/testing.md shows how to sample), so not part of make test.
mutation: $(STAMP) $(MUTATION_STAMP)
	$(PY) -m tests.mutation.run --write-docs

setup: $(STAMP)

# apt-get needs a fresh package list on a new machine, so update runs before install.
system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "Installing the system library libusb-1.0-0 (needed by open3d)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 >/dev/null; \
	  else \
	    echo "open3d needs the system library libusb-1.0-0. Run:"; \
	    echo "  sudo apt-get update && sudo apt-get install -y libusb-1.0-0"; \
	    exit 1; \
	  fi; \
	fi
	@if ! command -v java >/dev/null 2>&1 && [ -z "$${JAVA_HOME:-}" ] && ! ls /usr/lib/jvm/*/bin/java >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "Installing a Java runtime (the OWL reasoners need it)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq default-jre-headless >/dev/null; \
	  else \
	    echo "The OWL reasoners need Java 17+ (Pellet: 25+). Run:"; \
	    echo "  sudo apt-get update && sudo apt-get install -y default-jre-headless"; \
	    exit 1; \
	  fi; \
	fi
	@if ! $(PYTHON) -c 'import ensurepip, venv' 2>/dev/null; then \
	  pkg="python3-venv"; \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "Installing $$pkg"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$pkg >/dev/null; \
	  else \
	    echo "$(PYTHON) cannot create virtual environments. Run:"; \
	    echo "  sudo apt-get update && sudo apt-get install -y $$pkg"; \
	    exit 1; \
	  fi; \
	fi

# The browser test (tests/integration/test_report_browser.py) opens the report's scene.html in
# Debian's Chromium through its chromedriver: installed when missing and we are root. Otherwise the
# exact command is printed, and under CI=true that fails (elsewhere the test skips with the same advice).
browser-deps:
	@if [ ! -x /usr/bin/chromium ] || [ ! -x /usr/bin/chromedriver ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "Installing chromium and chromium-driver (the browser test opens the report's HTML in them)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null; \
	  else \
	    echo "The browser test needs Chromium and its driver. Run:"; \
	    echo "  sudo apt-get update && sudo apt-get install -y chromium chromium-driver"; \
	    if [ "$$(echo "$${CI:-}" | tr A-Z a-z)" = true ]; then exit 1; fi; \
	  fi; \
	fi

$(STAMP): pyproject.toml | system-deps
	@[ -x $(PY) ] || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade "pip>=23,<27"
	$(PY) -m pip install --quiet -e ".[test,docs]"
	@touch $@

$(MUTATION_STAMP): pyproject.toml | $(STAMP)
	$(PY) -m pip install --quiet -e ".[test,docs,mutation]"
	@touch $@

$(BENCH_STAMP): pyproject.toml | $(STAMP)
	$(PY) -m pip install --quiet -e ".[test,docs,bench]"
	@touch $@

clean:
	rm -rf $(VENV) build site *.egg-info .pytest_cache .hypothesis
