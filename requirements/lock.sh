#!/usr/bin/env bash
# Refreshes the two lock files from pyproject.toml (and requirements/build.in, the build
# backend that `pip install --no-build-isolation -e .` uses), with every distribution's hashes,
# for Python 3.11 and newer on every platform (`--universal`):
#   requirements/runtime.txt  the service and its workers (the distributed extra included)
#   requirements/test.txt     the above plus the test extra
# Run from anywhere: `bash requirements/lock.sh`; pass `--upgrade` to take the newest releases
# that pyproject.toml's ranges admit (without it, versions already in a lock are kept where they
# still satisfy the ranges). Then run the test command, and commit the locks with what it needed.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -x .venv/bin/uv ]; then UV=.venv/bin/uv; elif command -v uv >/dev/null 2>&1; then UV=uv
else echo "lock.sh: uv not found: install the test environment first (README)" >&2; exit 2; fi
common=(--generate-hashes --universal --python-version 3.11 --quiet "$@")
"$UV" pip compile pyproject.toml requirements/build.in --extra distributed "${common[@]}" \
    -o requirements/runtime.txt
"$UV" pip compile pyproject.toml requirements/build.in --extra distributed --extra test \
    "${common[@]}" -o requirements/test.txt
echo "lock.sh: wrote requirements/runtime.txt and requirements/test.txt"
