# The two commands of the README: `make run` and `make test`. Both set up .venv first.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin

.PHONY: run test lint tracks bench clean

$(BIN)/biped-teleop: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	@touch $@

run: $(BIN)/biped-teleop
	$(BIN)/biped-teleop run

test: $(BIN)/biped-teleop
	bash scripts/system_deps.sh
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/hadolint Dockerfile
	$(BIN)/pytest -q

bench: $(BIN)/biped-teleop
	$(BIN)/biped-teleop bench

tracks: $(BIN)/biped-teleop
	$(BIN)/python scripts/make_tracks.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
