#!/usr/bin/env bash
# Installs raylanes' dependencies from Debian 12's archive; does nothing when they are present.
# `setup.sh` installs what building and rendering need; `setup.sh mpi`, `test`, `fuzz`, `docs` add the groups below.
set -euo pipefail
# What building and rendering need.
packages=(g++ cmake make pkg-config libxsimd-dev libstb-dev nlohmann-json3-dev libtinyobjloader-dev
          zlib1g-dev libopenexr-dev)
for group in "$@"; do
  case $group in
    # MPI rendering across processes and machines (docs/distributed.md).
    mpi) packages+=(openmpi-bin libopenmpi-dev) ;;
    # The tests and benchmarks: Catch2, Google Benchmark, valgrind + binutils (portability test),
    # Debian's OBJ test models, MPI (the mpirun tests), chromium (the --report page, headless).
    test) packages+=(catch2 libbenchmark-dev valgrind binutils assimp-testmodels openmpi-bin libopenmpi-dev chromium) ;;
    # The fuzz preset: clang-14, its libFuzzer and sanitizer runtimes, llvm-symbolizer.
    fuzz) packages+=(clang-14 libclang-rt-14-dev llvm-14) ;;
    # Redrawing the chart of docs/scaling.md (scripts/scaling.py, scripts/scaling_plot.py).
    docs) packages+=(python3 python3-matplotlib) ;;
    *) echo "setup: unknown group '$group' (known: mpi, test, fuzz, docs)" >&2; exit 2 ;;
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
