#!/usr/bin/env bash
# Set up .venv (see setup.sh) and run the main job into out/ (arguments go to the command).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
exec .venv/bin/trimule reproduce --out out/reproduce "$@"
