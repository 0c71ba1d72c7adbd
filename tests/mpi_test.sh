#!/usr/bin/env bash
# Distributed frames (docs/distributed.md): `mpirun -n 2` and `-n 3` write the same bytes as one
# process, for several scenes, modes and ISAs (ranks of one job on different ISAs too); a bad scene
# is one message and exit 2 on every rank with no file; a killed rank fails the job with no file.
set -uo pipefail
exe=$1 mpirun=$2 tmp=$3
rm -rf "$tmp" && mkdir -p "$tmp"
# This 2-core machine runs 3 ranks; CI runs as root.
mpi=("$mpirun" --oversubscribe)
[ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
# Under the asan preset: Open MPI keeps allocations until exit that are not raylanes' leaks.
export ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# --- same bytes -------------------------------------------------------------------------------
same_bytes() {  # name ranks scene args...
  local name=$1 ranks=$2 scene=$3; shift 3
  local one="$tmp/$name.one.png" many="$tmp/$name.n$ranks.png"
  [ -f "$one" ] || "$exe" render "$scene" -o "$one" --quiet "$@" || { fail "$name: one process failed"; return; }
  if ! "${mpi[@]}" -n "$ranks" "$exe" render "$scene" -o "$many" --quiet "$@"; then
    fail "$name: mpirun -n $ranks failed"; return
  fi
  cmp "$one" "$many" || fail "$name: mpirun -n $ranks differs from one process"
  echo "ok: $name, $ranks ranks: same bytes"
}
small=(--width 160 --height 120 --samples 4 --threads 2)
for n in 2 3; do
  same_bytes showcase_wavefront $n scenes/showcase.json "${small[@]}"
  same_bytes showcase_packet_sse $n scenes/showcase.json "${small[@]}" --mode packet --isa sse4.2
  same_bytes schlick_beer_scalar $n scenes/assignment/08_schlick_beer.json --width 96 --height 72 --samples 4 --mode scalar
  # An image that is not a multiple of the tile size, one thread per rank.
  same_bytes dielectric_odd $n scenes/assignment/07_dielectric.json --width 77 --height 45 --samples 1 --threads 1
done

# mpirun -n 1 is a plain render: no MPI (no "distributed" block in the stats), same bytes.
"${mpi[@]}" -n 1 "$exe" render scenes/showcase.json -o "$tmp/n1.png" --quiet "${small[@]}" --stats "$tmp/n1.json" &&
  cmp "$tmp/showcase_wavefront.one.png" "$tmp/n1.png" && ! grep -q '"distributed"' "$tmp/n1.json" ||
  fail "mpirun -n 1 is not a plain render"

# Ranks of one job on different ISAs (MPMD: one command per rank): the same bytes again.
isas=(scalar sse4.2)
grep -qw avx2 /proc/cpuinfo && isas+=(avx2)
grep -qw avx512f /proc/cpuinfo && isas+=(avx512)
mpmd=()
for i in "${!isas[@]}"; do
  ((i)) && mpmd+=(:)
  mpmd+=(-n 1 "$exe" render scenes/showcase.json -o "$tmp/mixed.png" --quiet "${small[@]}" --isa "${isas[$i]}"
         --stats "$tmp/mixed.json")
done
if "${mpi[@]}" "${mpmd[@]}"; then
  cmp "$tmp/showcase_wavefront.one.png" "$tmp/mixed.png" || fail "ranks on ${isas[*]} differ from one process"
  for isa in "${isas[@]}"; do
    grep -q "\"isa\": \"$isa\"" "$tmp/mixed.json" || fail "stats do not report a rank on $isa"
  done
  echo "ok: ranks on ${isas[*]}: same bytes"
else
  fail "mpirun with ranks on ${isas[*]} failed"
fi

# --stats aggregates every rank: total rays equal one process's, one block per rank.
"$exe" render scenes/showcase.json -o "$tmp/s1.png" --quiet "${small[@]}" --stats "$tmp/s1.json"
"${mpi[@]}" -n 3 "$exe" render scenes/showcase.json -o "$tmp/s3.png" --quiet "${small[@]}" --stats "$tmp/s3.json"
total() { grep -o '"total": [0-9]*' "$1" | head -1; }
[ -n "$(total "$tmp/s1.json")" ] && [ "$(total "$tmp/s1.json")" = "$(total "$tmp/s3.json")" ] ||
  fail "stats: total rays of 3 ranks ($(total "$tmp/s3.json")) differ from one process ($(total "$tmp/s1.json"))"
[ "$(grep -c '"busy_s"' "$tmp/s3.json")" -eq 3 ] || fail "stats: expected 3 per-rank blocks"
grep -q '"ranks": 3' "$tmp/s3.json" || fail "stats: no ranks count"
echo "ok: stats aggregate 3 ranks"

# --- a bad scene: one message (rank 0), exit 2 on every rank, no file --------------------------
printf '{ "camera": 5 }' >"$tmp/bad.json"
"${mpi[@]}" -n 3 "$exe" render "$tmp/bad.json" -o "$tmp/bad.png" --quiet 2>"$tmp/bad.err"
code=$?
[ "$code" -eq 2 ] || fail "bad scene: mpirun exit $code, expected 2"
[ "$(grep -c '^raylanes: error:' "$tmp/bad.err")" -eq 1 ] || fail "bad scene: expected one error line, got: $(cat "$tmp/bad.err")"
grep -q 'bad.json' "$tmp/bad.err" || fail "bad scene: the message does not name the file"
[ ! -e "$tmp/bad.png" ] || fail "bad scene: an output file was created"
echo "ok: bad scene, exit $code, one message"

# A bad flag is the same: every rank parses it, rank 0 says so.
"${mpi[@]}" -n 2 "$exe" render scenes/showcase.json --samples 0 -o "$tmp/flag.png" 2>"$tmp/flag.err"
code=$?
[ "$code" -eq 2 ] && [ "$(grep -c '^raylanes: error:' "$tmp/flag.err")" -eq 1 ] && [ ! -e "$tmp/flag.png" ] ||
  fail "bad flag: exit $code, stderr: $(cat "$tmp/flag.err")"

# Only one rank fails (a scene that is missing for rank 1): rank 0 prints rank 1's error, exit 2.
cp scenes/assignment/05_shadows.json "$tmp/only0.json"
"${mpi[@]}" -n 1 "$exe" render "$tmp/only0.json" -o "$tmp/one.png" --quiet : \
  -n 1 "$exe" render "$tmp/missing.json" -o "$tmp/one.png" --quiet 2>"$tmp/one.err"
code=$?
[ "$code" -eq 2 ] || fail "one failing rank: mpirun exit $code, expected 2"
grep -q '^raylanes: error: rank 1: .*missing.json' "$tmp/one.err" || fail "one failing rank: $(cat "$tmp/one.err")"
[ "$(grep -c '^raylanes: error:' "$tmp/one.err")" -eq 1 ] || fail "one failing rank: more than one message"
[ ! -e "$tmp/one.png" ] || fail "one failing rank: an output file was created"
echo "ok: one failing rank, exit $code"

# Ranks that would render different frames (different --samples) are refused.
"${mpi[@]}" -n 1 "$exe" render scenes/showcase.json -o "$tmp/dis.png" --quiet "${small[@]}" : \
  -n 1 "$exe" render scenes/showcase.json -o "$tmp/dis.png" --quiet "${small[@]}" --samples 9 2>"$tmp/dis.err"
code=$?
[ "$code" -eq 2 ] && grep -q 'disagree' "$tmp/dis.err" && [ ! -e "$tmp/dis.png" ] ||
  fail "disagreeing ranks: exit $code, stderr: $(cat "$tmp/dis.err")"

# --- a killed rank: the job fails, says which rank died, no file ------------------------------
for n in 2 3; do
  out="$tmp/killed$n.png"
  RAYLANES_TEST_KILL_RANK=1 "${mpi[@]}" -x RAYLANES_TEST_KILL_RANK -n $n "$exe" render scenes/showcase.json -o "$out" \
    --quiet --width 320 --height 240 --samples 4 --threads 1 --stats "$tmp/killed$n.json" 2>"$tmp/killed$n.err"
  code=$?
  [ "$code" -ne 0 ] || fail "killed rank ($n ranks): the job succeeded"
  grep -q 'rank 1 .*signal 9' "$tmp/killed$n.err" || fail "killed rank ($n ranks): no clear message: $(cat "$tmp/killed$n.err")"
  [ ! -e "$out" ] && [ ! -e "$tmp/killed$n.json" ] || fail "killed rank ($n ranks): an output file exists"
  ls -A "$tmp" | grep -q "^\.killed$n" && fail "killed rank ($n ranks): a temporary file was left"
  echo "ok: killed rank of $n, exit $code"
done

((failures == 0)) || { echo "$failures failure(s)" >&2; exit 1; }
echo "all MPI tests passed"
