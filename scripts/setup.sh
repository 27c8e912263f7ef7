#!/usr/bin/env bash
# Sourced by test.sh and reproduce.sh: a virtual environment in .venv with the project installed.
# pip runs only when .venv is new or pyproject.toml changed since the last install: the stamp
# beside the environment holds the hash of the pyproject.toml it was installed from (the
# install is editable, so source edits need no reinstall). pip honours PIP_CONSTRAINT: CI sets it
# to constraints/ci.txt (the exact releases it was green with), and the stamp then covers that
# file too; without it pip takes the newest releases pyproject.toml's ranges allow.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
stamp=.venv/.trimule-installed
want="$(cat pyproject.toml ${PIP_CONSTRAINT:+"$PIP_CONSTRAINT"} | sha256sum | cut -d' ' -f1)"
[ -x .venv/bin/python ] || python3 -m venv .venv
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
    .venv/bin/python -m pip install --quiet --upgrade pip
    .venv/bin/python -m pip install --quiet -e ".[test]"
    echo "$want" > "$stamp"
fi
