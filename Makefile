# The two commands of the README:
#   make book   set up .venv and build the whole book (every notebook executed)
#   make test   set up .venv and run the tests (they execute every notebook too)
# .venv is (re)created from environment.txt when it is missing or older than
# environment.txt or pyproject.toml.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: book test clean

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check pip==26.3
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

book: $(STAMP)
	$(VENV)/bin/jupyter-book build book --all --warningiserror --nitpick --keep-going
	@echo "site written to book/_build/html/index.html"

test: $(STAMP)
	$(PY) -m pytest

clean:
	rm -rf $(VENV) book/_build
