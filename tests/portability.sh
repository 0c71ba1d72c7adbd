#!/usr/bin/env bash
# The shipped binary on a CPU without AVX-512: nothing compiled for an ISA may run before main
# (no static initialisers in the per-ISA objects), and under valgrind, whose virtual CPU has
# AVX2 but no AVX-512, `--isa auto` must pick avx2 and render.
set -euo pipefail
exe=$1; shift
for obj in "$@"; do
  if objdump -h "$obj" | grep -qE '\.init_array|\.ctors'; then
    echo "FAIL: $obj has static initialisers: code for its ISA would run at start-up" >&2
    exit 1
  fi
done
if command -v valgrind >/dev/null; then
  out=$(valgrind -q --error-exitcode=3 "$exe" --version)
  echo "$out"
  grep -q "auto picks avx2" <<<"$out" || { echo "FAIL: expected auto to pick avx2 under valgrind" >&2; exit 1; }
  tmp=$(mktemp -d)
  valgrind -q --error-exitcode=3 "$exe" render scenes/assignment/05_shadows.json --width 24 --height 18 \
    --samples 1 -o "$tmp/p.png" --quiet --threads 1
  test -s "$tmp/p.png"
  rm -rf "$tmp"
else
  echo "valgrind not installed: only the static-initialiser check ran"
fi
