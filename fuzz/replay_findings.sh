#!/usr/bin/env bash
# Replays every saved reproducer (fuzz/findings/TARGET/*) through its fuzz target; fails if any
# still crashes, times out or runs out of memory. A fixed bug's reproducer stays as a regression test.
# Usage: replay_findings.sh FUZZER FINDINGS_DIR
set -uo pipefail
fuzzer=$1 dir=$2
symbolizer=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
[ -z "$symbolizer" ] || export ASAN_SYMBOLIZER_PATH=$symbolizer
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
failed=0 count=0
for f in "$dir"/*; do
  [ -f "$f" ] || continue
  count=$((count + 1))
  if ! TMPDIR=$scratch "$fuzzer" -timeout=10 -rss_limit_mb=2048 "$f" >"$scratch/log" 2>&1; then
    failed=$((failed + 1))
    echo "fuzz: STILL FAILS: $f" >&2
    grep -E 'ERROR|SUMMARY|what\(\)|#[0-9]+ 0x[0-9a-f]+ in rt::' "$scratch/log" | sed -E 's/\(.*\) \// \//' | cut -c1-200 | head -n 6 >&2
  fi
done
echo "fuzz: $(basename "$fuzzer"): $failed of $count reproducers in $dir still fail" >&2
((failed == 0))
