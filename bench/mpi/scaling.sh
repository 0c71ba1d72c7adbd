#!/usr/bin/env bash
# Scaling of one frame over 1, 2, 3 MPI ranks of one thread each (docs/distributed.md):
# median time_s.render of REPS runs per rank count, and the load of the machine around the run.
# Usage: bench/mpi/scaling.sh build/release/raylanes [REPS] [extra render flags...]
set -euo pipefail
exe=$1; reps=${2:-3}; shift $(( $# >= 2 ? 2 : 1 ))
scene=scenes/showcase.json
args=(--width 1920 --height 1080 --samples 16 --threads 1 --quiet "$@")
mpi=(mpirun --oversubscribe --bind-to none)
[ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)   $(date -u '+%F %T UTC')"
field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
declare -A median
for ranks in 1 2 3; do
  times=()
  for ((i = 0; i < reps; ++i)); do
    if ((ranks == 1)); then
      /usr/bin/time -f %U -o "$out/cpu" "$exe" render "$scene" -o "$out/r1.png" "${args[@]}" --stats "$out/s.json"
    else
      "${mpi[@]}" -n "$ranks" "$exe" render "$scene" -o "$out/r$ranks.png" "${args[@]}" --stats "$out/s.json"
    fi
    t=$(field "$out/s.json" 'd["time_s"]["render"]')
    times+=("$t")
    if ((ranks > 1)); then
      per=$(field "$out/s.json" '" ".join("r%d:%d tiles busy %.1fs idle %.1fs cpu %.1fs" % (r["rank"], r["tiles"], r["busy_s"], r["idle_s"], r["time_s"]["cpu"]) for r in d["distributed"]["per_rank"])')
      echo "  $ranks ranks run $i: render $t s, gather $(field "$out/s.json" '"%.3f" % d["distributed"]["gather"]["seconds"]') s; $per; load $(cut -d' ' -f1 /proc/loadavg)"
    else
      echo "  1 rank run $i: render $t s, process user cpu $(cat "$out/cpu") s; load $(cut -d' ' -f1 /proc/loadavg)"
    fi
  done
  median[$ranks]=$(printf '%s\n' "${times[@]}" | sort -g | sed -n "$(( (reps + 1) / 2 ))p")
  ((ranks == 1)) || cmp "$out/r1.png" "$out/r$ranks.png"
done
echo "load after:  $(cut -d' ' -f1-3 /proc/loadavg)   $(date -u '+%F %T UTC')"
for ranks in 1 2 3; do
  echo "ranks $ranks x 1 thread: median render ${median[$ranks]} s, speedup $(python3 -c "print('%.2f' % (${median[1]} / ${median[$ranks]}))")"
done
