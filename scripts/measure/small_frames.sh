#!/usr/bin/env bash
# small_frames.sh OLD_DIR NEW_DIR: the whole process (hyperfine, 20 runs, PNG to /dev/shm) against
# the median of 9 time_s.render, for the issue's small frame and 01_flat_sphere on 1 and 2
# threads, each binary in turn (docs/benchmarks.md, "Session 10, end", "Small frames").
set -euo pipefail
cd "$(dirname "$0")/../.."
for sc in tests/data/frames/small_frame.json scenes/assignment/01_flat_sphere.json; do for t in 1 2; do for B in "$1" "$2"; do
  w=$(hyperfine -N -w 3 -r 20 --export-json /tmp/hf.json "$B/raylanes render $sc -o /dev/shm/x.png --threads $t --quiet" >/dev/null 2>&1; python3 -c "import json;d=json.load(open('/tmp/hf.json'))['results'][0];print(round(d['median']*1000,2))")
  r=$(for i in $(seq 9); do "$B/raylanes" render $sc -o /dev/shm/x.png --threads $t --quiet --stats /dev/shm/s.json; python3 -c "import json;print(json.load(open('/dev/shm/s.json'))['time_s']['render']*1000)"; done | sort -n | sed -n 5p)
  echo "$sc t$t $B: process ${w} ms, render ${r} ms, ratio $(python3 -c "print(round($w/$r,2))")"
done; done; done
