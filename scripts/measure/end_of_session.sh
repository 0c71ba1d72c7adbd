#!/usr/bin/env bash
# end_of_session.sh OLD_DIR [NEW_DIR]: the measurement of docs/benchmarks.md "Session 10, end":
# an old build (a directory with raylanes and raylanes_bench) against the new one, on a quiet machine.
set -uo pipefail
cd "$(dirname "$0")/../.."
O=$1; N=${2:-build/release}
uptime; date
echo "== wfpk avx512"; python3 scripts/measure/wf_vs_packet.py $N/raylanes 960x540 3 avx512 scenes/*.json scenes/*/*.json
echo "== wfpk avx2"; python3 scripts/measure/wf_vs_packet.py $N/raylanes 960x540 3 avx2 scenes/*.json scenes/*/*.json
echo "== ab7 avx512"; python3 scripts/measure/old_vs_new.py $O/raylanes $N/raylanes 960x540 3 avx512 \
  scenes/showcase.json scenes/assignment/03_blinn_phong_sphere.json scenes/assignment/07_dielectric.json \
  scenes/bench/glass_heavy.json scenes/bench/spheres_2000.json scenes/bench/bunny_glass.json
uptime
for m in wavefront scalar; do
  $N/raylanes render scenes/showcase.json --width 1920 --height 1080 --samples 16 --threads 1 --mode $m -o /tmp/sc16.hdr --quiet --stats /tmp/sc16.json
  python3 -c "import json;d=json.load(open('/tmp/sc16.json'));print('showcase1080p16', '$m', d['time_s']['render'])"
done
for r in 1 2 3; do for m in scalar packet wavefront; do
  $N/raylanes render scenes/bench/spheres_2000.json --threads 1 --mode $m -o /tmp/sp.hdr --quiet --stats /tmp/sp.json
  python3 -c "import json;d=json.load(open('/tmp/sp.json'));print('spheres_2000', '$m', d['time_s']['render'])"
done; done
for B in $O $N; do echo "== bench $B"; $B/raylanes_bench --benchmark_filter='BM_.*list64.*/avx512|BM_Encode.*png|BM_(BuildCollapse)/terrain1M/' \
  --benchmark_repetitions=3 --benchmark_min_time=0.2 --benchmark_report_aggregates_only=true 2>/dev/null | grep median; done
uptime
for B in $O $N; do echo "== frames $B"; $B/raylanes_bench --benchmark_filter='BM_frame_threads/' --benchmark_repetitions=5 \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true 2>/dev/null | grep median; done
uptime
echo "== embree 1t"; $N/raylanes_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_filter='BM_Trace/(terrain1M|terrain64k|balls4k|balls256k)/(primary|shadow|incoherent)/(raylanes_avx512|embree_rtc[A-Za-z]+(1|16))(/iterations:16)?$' 2>/dev/null | grep median
echo "== embree 2t"; $N/raylanes_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_filter='BM_Trace/(terrain1M|terrain64k|balls4k|balls256k)/(primary|shadow|incoherent)/(raylanes_avx512|embree_rtc[A-Za-z]+(1|16))/2threads(/iterations:16)?/real_time$' 2>/dev/null | grep median
uptime
bash scripts/measure/small_frames.sh $O $N
uptime; date
