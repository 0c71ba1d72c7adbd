#!/usr/bin/env bash
# One fuzz ctest: copies the seed corpora into a scratch corpus, runs the libFuzzer target for a
# fixed time, and fails on any finding (crash, sanitizer report, uncaught exception, timeout, OOM).
# Usage: run_fuzzer.sh FUZZER WORKDIR SECONDS MAX_LEN DICT|- DIR=PATTERN...
set -euo pipefail
fuzzer=$1 work=$2 seconds=$3 max_len=$4 dict=$5
shift 5

rm -rf "$work"
mkdir -p "$work/corpus" "$work/artifacts"
# Files the targets write per input (the OBJ target's mesh) go to memory when /dev/shm is there.
scratch=$(mktemp -d /dev/shm/raylanes-fuzz.XXXXXX 2>/dev/null || mktemp -d "$work/tmp.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
for seed in "$@"; do
  dir=${seed%%=*} pattern=${seed#*=}
  if [ ! -d "$dir" ]; then
    echo "fuzz: seed folder $dir is missing; skipped" >&2
    continue
  fi
  # Named by content, as libFuzzer names its own corpus files; big files would only be truncated.
  find "$dir" -type f -name "$pattern" -size -128k -print0 |
    while IFS= read -r -d '' f; do cp "$f" "$work/corpus/$(sha1sum <"$f" | cut -c1-40)"; done
done
echo "fuzz: $(basename "$fuzzer"): $(find "$work/corpus" -type f | wc -l) seed files, ${seconds} s" >&2

args=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len="$max_len"
      -artifact_prefix="$work/artifacts/" -print_final_stats=1)
[ "$dict" = - ] || args+=(-dict="$dict")
symbolizer=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
[ -z "$symbolizer" ] || export ASAN_SYMBOLIZER_PATH=$symbolizer
status=0
TMPDIR=$scratch "$fuzzer" "${args[@]}" "$work/corpus" >"$work/log" 2>&1 || status=$?

findings=$(find "$work/artifacts" -type f | sort)
if [ "$status" -ne 0 ] || [ -n "$findings" ]; then
  # The report: the sanitizer's or libFuzzer's summary and the top of the stack.
  grep -v -E '^(#[0-9]+\s+(NEW|REDUCE|pulse|INITED|RELOAD)|INFO:)' "$work/log" | tail -n 60 >&2
  echo "fuzz: FINDING (exit $status); reproducer(s):" >&2
  for f in $findings; do echo "  $f   (replay: $fuzzer $f)" >&2; done
  exit 1
fi
tail -n 12 "$work/log" | grep -E '^(Done|stat::)' >&2 || true
echo "fuzz: $(basename "$fuzzer"): no finding in ${seconds} s" >&2
