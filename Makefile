# slidecert: `make test` and `make demo` do all the set-up on a fresh Debian machine.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
TEX_PACKAGES := texlive-latex-base texlive-latex-recommended latexmk poppler-utils

.PHONY: test check demo venv tex lint types bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null || \
	  { echo "error: Python 3.11+ not found (tried '$(PYTHON)'); set PYTHON=/path/to/python3.11"; exit 2; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	@touch $(STAMP)

# TeX Live from Debian's packages, only when pdflatex (or pdftotext) is missing.
tex:
	@if command -v pdflatex >/dev/null && command -v latexmk >/dev/null && command -v pdftotext >/dev/null; then \
	  echo "TeX: $$(command -v pdflatex)"; \
	elif command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ]; then \
	  echo "installing TeX Live from Debian's packages: $(TEX_PACKAGES)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(TEX_PACKAGES) >/dev/null; \
	elif command -v apt-get >/dev/null && command -v sudo >/dev/null; then \
	  sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $(TEX_PACKAGES) >/dev/null; \
	else \
	  echo "error: pdflatex is missing and cannot be installed here (no root/apt)."; \
	  echo "       install these Debian packages: $(TEX_PACKAGES)"; exit 2; \
	fi

# ruff, then the import layers of pyproject's [tool.importlinter] contract.
lint: venv
	$(BIN)/ruff check .
	$(BIN)/python tools/lint_layers.py


types: venv
	$(BIN)/mypy slidecert analysis proofs sim reports

# Everything, slow tests included (what CI runs). pytest-xdist spreads the files over the
# cores; --dist loadfile keeps a file's module fixtures in one worker.
PYTEST := $(BIN)/python -m pytest -q -p no:cacheprovider -n $(or $(JOBS),auto) --dist loadfile
test: venv tex lint types
	$(PYTEST)

# The fast lane for developers: lint, types and the tests not marked slow.
check: venv tex lint types
	$(PYTEST) -m "not slow"

# certify and simulate exit 1 when the design is not certified or a bound fails (the
# paper's example is refuted by its own chain): that is a result, so the demo goes on.
demo: venv tex
	-$(BIN)/slidecert certify examples/cho_noncircular.toml
	-$(BIN)/slidecert simulate examples/cho_noncircular.toml
	$(BIN)/slidecert report examples/cho_noncircular.toml -o build
	@echo "report: $$(pwd)/build/report.pdf"

bench: venv
	$(BIN)/python bench/run_all.py

clean:
	rm -rf $(VENV) build .pytest_cache .mypy_cache .ruff_cache
