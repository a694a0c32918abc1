# The two commands of the README: `make run` and `make test`. Both set up .venv first, from
# uv.lock (every dependency pinned, with hashes): uv is bootstrapped with pip from
# scripts/uv-bootstrap.txt (pinned and hashed too), then `uv sync --frozen` installs the lock.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
UV := $(BIN)/uv
# uv installs into .venv, never downloads a Python, and never rewrites the lock here.
export UV_PROJECT_ENVIRONMENT := $(abspath $(VENV))
export UV_PYTHON_DOWNLOADS := never

.PHONY: run test test-latest lock lint tracks bench clean

$(UV): scripts/uv-bootstrap.txt
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check --require-hashes --no-deps -r scripts/uv-bootstrap.txt
	@touch $@

$(BIN)/biped-teleop: pyproject.toml uv.lock $(UV)
	$(UV) sync --quiet --frozen --extra test --python $(BIN)/python
	@touch $@

run: $(BIN)/biped-teleop
	$(BIN)/biped-teleop run

test: $(BIN)/biped-teleop
	bash scripts/system_deps.sh
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/hadolint Dockerfile
	bash scripts/test.sh  # in lanes: the computing tests on every core, beside the realtime ones

# The early warning: a fresh environment with the newest release of every dependency (the
# upper bounds of pyproject.toml lifted), then the whole suite. CI keeps the pinned one.
test-latest: $(UV)
	bash scripts/test_latest.sh

# Refresh the lock: the newest releases within pyproject.toml's ranges. Then run make test.
lock: $(UV)
	bash scripts/lock.sh

bench: $(BIN)/biped-teleop
	$(BIN)/biped-teleop bench

tracks: $(BIN)/biped-teleop
	$(BIN)/python scripts/make_tracks.py

clean:
	rm -rf $(VENV) .venv-latest .pytest_cache .ruff_cache
