#!/usr/bin/env python3
"""Whole-process cost of raylanes runs: wall time, CPU time (user + system) and minor page faults,
medians of N runs of each executable, interleaved (docs/benchmarks.md, "Small frames and two
threads, session 9"). On a shared machine wall time measures the scheduler; CPU time and faults
(getrusage of each child) are what to compare. Standard library only.

    python3 scripts/process_cost.py N "ARGS" EXE...
    python3 scripts/process_cost.py 20 "render scenes/assignment/01_flat_sphere.json -o /dev/shm/x.png --threads 1 --quiet" OLD NEW
"""
import os
import shlex
import statistics
import subprocess
import sys
import time


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    runs, args, exes = int(sys.argv[1]), shlex.split(sys.argv[2]), sys.argv[3:]
    samples = {exe: [] for exe in exes}
    for _ in range(runs):
        for exe in exes:
            start = time.monotonic()
            child = subprocess.Popen([exe] + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            _, status, usage = os.wait4(child.pid, 0)
            wall = time.monotonic() - start
            if status != 0:
                sys.exit(f"{exe} {sys.argv[2]}: exit status {status}")
            samples[exe].append((wall * 1e3, (usage.ru_utime + usage.ru_stime) * 1e3, usage.ru_utime * 1e3,
                                 usage.ru_stime * 1e3, usage.ru_minflt))
    for exe in exes:
        median = [statistics.median(s[k] for s in samples[exe]) for k in range(5)]
        print(f"{exe}: wall {median[0]:.2f} ms, cpu {median[1]:.2f} ms (user {median[2]:.2f}, sys {median[3]:.2f}), "
              f"minor faults {median[4]:.0f}")


if __name__ == "__main__":
    main()
