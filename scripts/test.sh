#!/usr/bin/env bash
# Installs what is missing, builds (preset: release, or the first argument), runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
bash scripts/setup.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
ctest --preset "$preset"
