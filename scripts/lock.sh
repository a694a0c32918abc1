#!/usr/bin/env bash
# make lock: refresh uv.lock to the newest releases within pyproject.toml's ranges, and the
# hashed pin of uv itself (scripts/uv-bootstrap.txt) to the uv that the new lock holds.
# Then run `make test` (and commit both files) before anyone installs from them.
set -euo pipefail
cd "$(dirname "$0")/.."
uv=.venv/bin/uv
"$uv" lock --upgrade --python "${PY:-python3.11}"
version=$(grep -A1 '^name = "uv"$' uv.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
[ -n "$version" ] || { echo "uv.lock holds no uv: keep uv in the test extra of pyproject.toml" >&2; exit 1; }
{
  echo "# uv itself, pinned with hashes: the Makefile bootstraps it with pip, then uv installs uv.lock."
  echo "# Written by scripts/lock.sh (make lock) from the uv version in uv.lock; do not edit."
  echo "uv==$version" | "$uv" pip compile - --generate-hashes --universal --python-version 3.11 --quiet --no-header
} > scripts/uv-bootstrap.txt
echo "uv.lock refreshed (uv $version); now run: make test"
