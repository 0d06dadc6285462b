# The two commands of the README:
#   make book   set up .venv and build the whole book (every notebook executed), every chapter's
#               study computed beside it, several at once, into the results cache the notebooks read
#   make test   set up .venv and Chromium, run every test (they execute every notebook too)
# Also:
#   make fast   the fast layer only (pytest -m "not book"), for the edit-test loop
#   make lint   ruff (configured in pyproject.toml) over the tree
#   make chromium   Debian's chromium and chromium-driver, for the browser test
#   make lab    JupyterLab on the book's notebooks (LAB_ARGS="--port=8890" to pass options)
# .venv is (re)created from environment.txt when it is missing or older than
# environment.txt or pyproject.toml.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: book test fast lint chromium lab clean

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check pip==26.3
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

book: $(STAMP)
	$(PY) -m driveline book
	@echo "site written to book/_build/html/index.html"

# the browser test drives Debian's chromium; install it when it is missing (needs root)
chromium:
	@if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then :; else \
	  echo "installing Debian's chromium and chromium-driver"; \
	  apt-get update -q >/dev/null && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium chromium-driver >/dev/null; fi

# the tests in two processes (pytest-xdist), a test file's tests in one of them: the book's build
# (tests/test_book.py, whose tests share it) runs beside the other files instead of after them
XDIST := -n 2 --dist loadfile

test: $(STAMP) chromium
	$(PY) -m pytest $(XDIST)

fast: $(STAMP)
	$(PY) -m pytest -m "not book" $(XDIST)

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# JupyterLab from the pinned environment, opened on book/: every chapter's first cell is its
# parameters (or rerun one from the shell: python -m driveline run fig07 -p harmonics=8)
LAB_ARGS ?=
lab: $(STAMP)
	$(VENV)/bin/jupyter lab --notebook-dir=book --no-browser --ip=127.0.0.1 $(if $(filter 0,$(shell id -u)),--allow-root) $(LAB_ARGS)

clean:
	rm -rf $(VENV) book/_build
