#!/usr/bin/env python3
"""wf_vs_packet.py EXE SIZE REPS ISA scene... : time_s.render medians of packet and wavefront, interleaved, one binary.
SIZE 'own' keeps each scene's own size."""
import json, subprocess, sys, statistics, tempfile, os
exe, size, reps, isa = sys.argv[1:5]
scenes = sys.argv[5:]
tmp = tempfile.mkdtemp()
def run(scene, mode):
    st = os.path.join(tmp, 's.json')
    cmd = [exe, 'render', scene, '--threads', '1', '--isa', isa, '--mode', mode, '-o', os.path.join(tmp, 'x.hdr'), '--quiet', '--stats', st]
    if size != 'own':
        w, h = size.split('x'); cmd += ['--width', w, '--height', h]
    subprocess.run(cmd, check=True)
    os.unlink(os.path.join(tmp, 'x.hdr'))
    t = json.load(open(st))['time_s']['render']; os.unlink(st); return t
print(f"| scene ({isa}, {size}) | packet s | wavefront s | wf speed / pk |")
print("| --- | ---: | ---: | ---: |")
for s in scenes:
    p, w = [], []
    for _ in range(int(reps)):
        p.append(run(s, 'packet')); w.append(run(s, 'wavefront'))
    mp, mw = statistics.median(p), statistics.median(w)
    print(f"| {os.path.relpath(s, 'scenes')} | {mp:.4f} | {mw:.4f} | {mp/mw:.2f}x |", flush=True)
