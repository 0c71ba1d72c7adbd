#!/usr/bin/env python3
"""old_vs_new.py OLD NEW SIZE REPS ISA scene... : time_s.render medians, both binaries, packet+wavefront, interleaved."""
import json, subprocess, sys, statistics, tempfile, os
old, new, size, reps, isa = sys.argv[1:6]
w, h = size.split('x')
scenes = sys.argv[6:]
tmp = tempfile.mkdtemp()
def run(exe, scene, mode):
    st = os.path.join(tmp, 's.json')
    subprocess.run([exe, 'render', scene, '--width', w, '--height', h, '--threads', '1', '--isa', isa,
                    '--mode', mode, '-o', os.path.join(tmp, 'x.hdr'), '--quiet', '--stats', st], check=True)
    os.unlink(os.path.join(tmp, 'x.hdr'))
    t = json.load(open(st))['time_s']['render']; os.unlink(st); return t
print(f"| scene | old packet | old wf | new packet | new wf | old wf/pk | new wf/pk | new wf / old wf |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
for s in scenes:
    r = {k: [] for k in ('op', 'ow', 'np', 'nw')}
    for _ in range(int(reps)):
        r['op'].append(run(old, s, 'packet')); r['np'].append(run(new, s, 'packet'))
        r['ow'].append(run(old, s, 'wavefront')); r['nw'].append(run(new, s, 'wavefront'))
    m = {k: statistics.median(v) for k, v in r.items()}
    print(f"| {s} | {m['op']:.3f} | {m['ow']:.3f} | {m['np']:.3f} | {m['nw']:.3f} | {m['op']/m['ow']:.2f}x | {m['np']/m['nw']:.2f}x | {m['ow']/m['nw']:.2f}x |", flush=True)
