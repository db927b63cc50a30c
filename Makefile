# hb_drake: every target does its own set-up on a fresh machine (Python 3.11, pip, gcc).
#
# Dependencies install from lock files (exact versions of every direct and transitive package),
# written by `make lock` with pip-compile (pip-tools): it resolves with pip itself, so it sees
# the same indexes, find-links and wheels that `pip install -r` later uses.
#   requirements.lock      the project + its test extra (make demo, make bench)
#   requirements-gpu.lock  the same versions + the gpu extra (mujoco-warp, warp-lang; make test)
# The install stamp is named after the lock's content: a changed lock reinstalls, an unchanged
# one does not.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
LOCK     := requirements.lock
GPU_LOCK := requirements-gpu.lock
LOCK_TOOL := pip-tools==7.7.0
lock_hash = $(shell sha256sum $(1) 2>/dev/null | cut -c1-16)
STAMP     := $(VENV)/.installed-$(call lock_hash,$(LOCK))
GPU_STAMP := $(VENV)/.installed-gpu-$(call lock_hash,$(GPU_LOCK))
COMPILE = --quiet --strip-extras --no-emit-index-url --no-emit-find-links --allow-unsafe \
          --constraint=lock-constraints.txt

.PHONY: demo test test-fast test-latest install lock bench clean

$(VENV)/bin/python:
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "make: $(PYTHON) not found; set PYTHON=..." >&2; exit 1; }
	$(PYTHON) -m venv $(VENV)

# pip install -r the lock, then the project itself with --no-deps (nothing outside the lock).
$(STAMP): $(VENV)/bin/python $(LOCK)
	$(PY) -m pip install --quiet -r $(LOCK)
	$(PY) -m pip install --quiet --no-deps -e .
	@rm -f $(VENV)/.installed-[0-9a-f]* && touch $@

$(GPU_STAMP): $(VENV)/bin/python $(GPU_LOCK)
	$(PY) -m pip install --quiet -r $(GPU_LOCK)
	$(PY) -m pip install --quiet --no-deps -e .
	@rm -f $(VENV)/.installed-gpu-* && touch $@

install: $(STAMP)

demo: $(STAMP)
	$(PY) -m hb_drake.diagrams.rally

# The test suite runs against the GPU lock (a superset of the base lock, the same versions), so
# the mujoco_warp backend is exercised on Warp's CPU device. HB_DRAKE_LOCK names the lock the
# environment must match (tests/test_locked_environment.py).
# pytest's own exit code is kept in .pytest-exit-code (make itself reports any failure as 2).
test: $(GPU_STAMP)
	@HB_DRAKE_LOCK=$(GPU_LOCK) $(PY) -m pytest -q $(PYTEST_ARGS); rc=$$?; echo $$rc > .pytest-exit-code; exit $$rc

test-fast: $(GPU_STAMP)
	@HB_DRAKE_LOCK=$(GPU_LOCK) $(PY) -m pytest -q -m "not slow" $(PYTEST_ARGS)

bench: $(STAMP)
	$(PY) -m benchmarks.run

# Rewrites both locks from pyproject.toml's ranges (newest releases that satisfy them). The GPU
# lock is constrained by the base lock, so the two agree on every shared package.
# pip-tools lives in its own venv so it never enters the project's environment.
LOCK_VENV := build/venv-lock
lock:
	@test -x $(LOCK_VENV)/bin/pip-compile || { $(PYTHON) -m venv $(LOCK_VENV) && \
	  $(LOCK_VENV)/bin/python -m pip install --quiet "$(LOCK_TOOL)"; }
	$(LOCK_VENV)/bin/pip-compile $(COMPILE) --extra=test --output-file=$(LOCK) pyproject.toml
	$(LOCK_VENV)/bin/pip-compile $(COMPILE) --extra=test --extra=gpu --constraint=$(LOCK) \
	  --output-file=$(GPU_LOCK) pyproject.toml

# Drift check before bumping the lock (needs the network; not part of CI): a throwaway venv from
# pyproject.toml's ranges alone, the fast tests on it, and the packages that differ from the lock.
LATEST_VENV := build/venv-latest
test-latest:
	rm -rf $(LATEST_VENV)
	$(PYTHON) -m venv $(LATEST_VENV)
	$(LATEST_VENV)/bin/python -m pip install --quiet -c lock-constraints.txt -e ".[test,gpu]"
	$(LATEST_VENV)/bin/python -m tools.lock_drift $(GPU_LOCK)
	HB_DRAKE_LOCK= $(LATEST_VENV)/bin/python -m pytest -q -m "not slow" $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) .pytest_cache build/venv-latest build/venv-lock
