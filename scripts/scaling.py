#!/usr/bin/env python3
"""Render time against log N: the BVH's promise, measured from 1k to 1M primitives (docs/scaling.md).

The driver of four parts:
  gen_bench_scenes.py  the two scene families (spheres, terrain; N = 1024 * 4^k, 1024 .. 1048576)
  scaling_run.py       renders each scene a few times with one thread and reads the --stats files
  scaling_fit.py       least squares t = a + b log2 N, and the models it is compared with
  scaling_plot.py      the chart, docs/scaling.svg (matplotlib)
  scaling_report.py    the page, docs/scaling.md (tables, fits and what they mean)
The figures go to docs/scaling.json as well, so the chart and the page can be redrawn without
rendering anything (--replot).

Run from the project root with Debian's python3 and python3-matplotlib (bash scripts/setup.sh docs):

  python3 scripts/scaling.py [BINARY] [--reps 3] [--width 512 --height 512] [--workdir build/scaling]
  python3 scripts/scaling.py --replot docs/scaling.json     # only redraw docs/ from saved figures
  python3 scripts/scaling.py --generate-only                 # only write the scenes into --workdir

BINARY defaults to ./build/release/raylanes. Scenes and renders go to --workdir (kept, so the
images can be looked at; the scene files are reused when their parameters have not changed).
"""
import argparse
import datetime
import hashlib
import os
import shutil
import sys
import time

import gen_bench_scenes
from gen_bench_scenes import FAMILIES, SIZES
import scaling_fit
import scaling_report
import scaling_run


def write_docs(docs, results, meta):
    import scaling_plot  # matplotlib: only when drawing
    fit = scaling_fit.fits(results, SIZES, FAMILIES)
    meta["interpretation"] = scaling_report.interpret(results, fit)
    os.makedirs(docs, exist_ok=True)
    scaling_plot.plot(os.path.join(docs, "scaling.svg"), results, fit, meta, SIZES, FAMILIES)
    scaling_report.write_md(os.path.join(docs, "scaling.md"), results, fit, meta)
    return fit


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("binary", nargs="?", default="./build/release/raylanes")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=512)
    ap.add_argument("--workdir", default="build/scaling")
    ap.add_argument("--docs", default="docs")
    ap.add_argument("--other-modes", default="scalar,packet",
                    help="comma-separated render modes run once per scene for comparison ('' for none)")
    ap.add_argument("--generate-only", action="store_true")
    ap.add_argument("--replot", metavar="RESULTS_JSON",
                    help="only rewrite the chart and the page from the figures of an earlier run (docs/scaling.json)")
    args = ap.parse_args()

    if args.replot:
        meta, results = scaling_run.load_results(args.replot)
        meta.pop("interpretation", None)
        write_docs(args.docs, results, meta)
        print(f"rewrote {args.docs}/scaling.svg and {args.docs}/scaling.md from {args.replot}", file=sys.stderr)
        return
    if not args.generate_only:
        import scaling_plot  # noqa: F401 (fail now, not after the run, when matplotlib is missing)
        if not (os.path.isfile(args.binary) and os.access(args.binary, os.X_OK)):
            sys.exit(f"scaling.py: {args.binary}: not an executable file")
    t_start = time.time()
    load_before = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    print("generating scenes in " + args.workdir, file=sys.stderr)
    scenes = gen_bench_scenes.write_scaling_scenes(args.workdir)
    if args.generate_only:
        return
    # Run a private copy: the build directory may be rebuilt by someone else during the run, and every
    # measurement must come from the same binary.
    st = os.stat(args.binary)
    binary_info = {"path": args.binary, "bytes": st.st_size,
                   "mtime": datetime.datetime.fromtimestamp(st.st_mtime, datetime.timezone.utc)
                   .strftime("%Y-%m-%d %H:%M:%S UTC"),
                   "sha256": hashlib.sha256(open(args.binary, "rb").read()).hexdigest()}
    snapshot = os.path.join(args.workdir, "raylanes.snapshot")
    shutil.copy2(args.binary, snapshot)
    print(f"rendering with a copy of {args.binary} ({binary_info['mtime']}, sha256 {binary_info['sha256'][:12]}), "
          f"{args.reps} repetitions each", file=sys.stderr)
    other_modes = [m for m in args.other_modes.split(",") if m]
    results = scaling_run.measure(snapshot, scenes, SIZES, FAMILIES, args.reps, args.width, args.height, args.workdir,
                                  other_modes)
    any_r = results[(FAMILIES[0], SIZES[0])]
    meta = {"binary": args.binary, "binary_info": binary_info, "reps": args.reps, "other_modes": other_modes,
            "width": any_r["width"], "height": any_r["height"], "isa": any_r["isa"], "lanes": any_r["lanes"],
            "cpu": cpu_name(), "ncpu": os.cpu_count(),
            "load_before": load_before, "load_after": " / ".join(f"{x:.2f}" for x in os.getloadavg()),
            "elapsed_s": time.time() - t_start,
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
    scaling_run.save_results(os.path.join(args.workdir, "results.json"), meta, results)
    os.makedirs(args.docs, exist_ok=True)
    scaling_run.save_results(os.path.join(args.docs, "scaling.json"), meta, results)
    fit = write_docs(args.docs, results, meta)
    for fam in FAMILIES:
        f = fit[fam]
        print(f"{fam}: t = {f['a']:.2f} + {f['b']:.3f} log2 N ms, R^2 {f['r2']:.4f}, "
              f"t(1M)/t(1k) {f['ratio']:.2f}", file=sys.stderr)
    print(f"wrote {args.docs}/scaling.json, scaling.svg and scaling.md in {meta['elapsed_s']:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
