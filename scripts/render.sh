#!/usr/bin/env bash
# Installs what is missing, builds Release, renders the built-in default scene to raylanes.png
# (or passes its arguments to raylanes: bash scripts/render.sh render SCENE.json -o OUT.png).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake --preset release >/dev/null
cmake --build --preset release --target raylanes
# raylanes itself names the file it wrote ("raylanes: wrote raylanes.png ..."), whatever "$@" asks for.
./build/release/raylanes "$@"
