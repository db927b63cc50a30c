# hb_drake: every target does its own set-up on a fresh machine (Python 3.11, pip, gcc).
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# torch is pinned so pip takes the local CPU build (an unpinned torch pulls a multi-GB CUDA one).
TORCH  := torch==2.13.0

.PHONY: demo test install bench clean

$(VENV)/bin/python:
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "make: $(PYTHON) not found; set PYTHON=..." >&2; exit 1; }
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(VENV)/bin/python pyproject.toml
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "$(TORCH)"
	$(PY) -m pip install --quiet -e ".[test]" "$(TORCH)"
	@touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	@$(PY) -c "import importlib.util, sys; sys.exit(0 if importlib.util.find_spec('hb_drake.diagrams.rally') else 1)" \
	  || { echo "make demo: hb_drake.diagrams.rally is not built yet (see the rally runtime issue); nothing was run." >&2; exit 2; }
	$(PY) -m hb_drake.diagrams.rally

# pytest's own exit code is kept in .pytest-exit-code (make itself reports any failure as 2).
test: $(STAMP)
	@$(PY) -m pytest -q $(PYTEST_ARGS); rc=$$?; echo $$rc > .pytest-exit-code; exit $$rc

bench: $(STAMP)
	$(PY) -m benchmarks.run

clean:
	rm -rf $(VENV) .pytest_cache
