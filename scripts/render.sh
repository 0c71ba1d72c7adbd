#!/usr/bin/env bash
# Installs what is missing, builds Release, renders the built-in default scene to raylanes.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release --target raylanes
./build/release/raylanes "$@"
echo "wrote $(pwd)/raylanes.png"
