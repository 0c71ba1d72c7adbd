#!/usr/bin/env bash
# Installs what is missing, then builds and runs every test suite: release (the Catch2 suite and the
# other ctests), asan (the same under AddressSanitizer + UndefinedBehaviorSanitizer) and fuzz (each
# libFuzzer target for a fixed time, docs/security.md). `test.sh release|asan|fuzz|debug...` runs only those.
# Every suite runs even when an earlier one fails; the exit status is 1 if any failed.
set -euo pipefail
cd "$(dirname "$0")/.."
suites=("$@")
((${#suites[@]})) || suites=(release asan fuzz)
setup_groups=(test)
for suite in "${suites[@]}"; do
  [ "$suite" != fuzz ] || setup_groups=(test fuzz)
done
bash scripts/setup.sh "${setup_groups[@]}"

failed=() summary=()
for suite in "${suites[@]}"; do
  start=$SECONDS
  echo "test: === $suite ===" >&2
  if cmake --preset "$suite" >/dev/null && cmake --build --preset "$suite" && ctest --preset "$suite"; then
    summary+=("$suite: passed in $((SECONDS - start)) s")
  else
    summary+=("$suite: FAILED after $((SECONDS - start)) s")
    failed+=("$suite")
  fi
done
printf 'test: %s\n' "${summary[@]}" >&2
((${#failed[@]} == 0))
