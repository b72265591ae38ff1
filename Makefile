# Developer entry points. Everything runs inside .venv (created on demand).
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed
PYTEST_ARGS ?=

.PHONY: venv test lint demo clean

venv: $(STAMP)

# Re-installs only when the packaging files change. No pip self-upgrade: nothing network-heavy.
$(STAMP): pyproject.toml constraints.txt
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install -c constraints.txt -e '.[torch,drake,dev,fast,cluster]'
	touch $(STAMP)

test: venv
	$(VENV)/bin/python -m pytest $(PYTEST_ARGS)

lint: venv
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .

demo: venv
	$(VENV)/bin/snmode demo --force

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
