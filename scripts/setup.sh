#!/usr/bin/env bash
# Installs raylanes' build and test dependencies from Debian 12's archive; does nothing when they are present.
# `setup.sh fuzz` also installs what the fuzz preset needs: clang-14, its libFuzzer/sanitizer runtimes, llvm-symbolizer.
set -euo pipefail
packages=(g++ cmake make pkg-config libxsimd-dev catch2 libbenchmark-dev libstb-dev nlohmann-json3-dev zlib1g-dev libopenexr-dev
          libtinyobjloader-dev assimp-testmodels valgrind binutils openmpi-bin libopenmpi-dev
          chromium)  # chromium: headless, loads the --report page in tests/report_test.cpp
for group in "$@"; do
  case $group in
    fuzz) packages+=(clang-14 libclang-rt-14-dev llvm-14) ;;
    *) echo "setup: unknown group '$group' (known: fuzz)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
