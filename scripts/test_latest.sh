#!/usr/bin/env bash
# make test-latest: the early warning. A fresh environment (.venv-latest) with the newest
# release of every direct dependency, pyproject.toml's upper bounds lifted (uv overrides),
# then `biped-teleop info` and the whole suite in it. The pinned suite (make test) is CI's;
# this one tells before a user does what the next MuJoCo, Pinocchio, viser or Zenoh breaks.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv-latest
uv=.venv/bin/uv
rm -rf "$venv"
"$uv" venv --quiet --seed --python "${PY:-python3.11}" "$venv"
"$venv/bin/python" scripts/unbounded_requirements.py > "$venv/overrides.txt"
"$uv" pip install --quiet --python "$venv/bin/python" --upgrade --override "$venv/overrides.txt" -e '.[test]'
"$venv/bin/python" scripts/unbounded_requirements.py --compare uv.lock
bash scripts/system_deps.sh
"$venv/bin/biped-teleop" info > /dev/null
# As make test (its lanes), with this environment's pytest.
PYTEST="$venv/bin/pytest" bash scripts/test.sh "$@"
