#!/usr/bin/env bash
# hashes.sh EXE REPO (EXE an absolute path): every scene x mode x ISA x threads at 120x68 -> "scene mode isa threads md5"
exe=$1 repo=$2 tmp=$(mktemp -d)
cd "$repo"
for s in $(find scenes -name '*.json' | sort); do
  for m in scalar packet wavefront; do
    for i in sse4.2 avx2 avx512; do
      [ $m = scalar ] && [ $i != avx2 ] && continue
      for t in 1 2; do
        "$exe" render "$s" --width 120 --height 68 --mode $m --isa $i --threads $t -o $tmp/x.ppm --quiet 2>/dev/null || echo "FAIL $s $m $i $t"
        echo "$s $m $i $t $(md5sum < $tmp/x.ppm | cut -c1-16)"
      done
    done
  done
done
rm -rf "$tmp"
