"""Runs the scaling measurement of docs/scaling.md: every scene of scripts/gen_bench_scenes.py's
scaling families, rendered with one thread, repetitions interleaved; reads the times and ray
counts from raylanes' --stats file (docs/stats.md). Standard library only."""
import json
import os
import shlex
import statistics
import subprocess
import sys


def render_cmd(binary, scene, width, height, stats, out, mode="wavefront"):
    return [binary, "render", scene, "--width", str(width), "--height", str(height), "--samples", "1",
            "--threads", "1", "--mode", mode, "--stats", stats, "-o", out, "--progress", "never", "--quiet"]


def run_once(binary, scene, width, height, stats_path, out, mode):
    cmd = render_cmd(binary, scene, width, height, stats_path, out, mode)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"scaling.py: {shlex.join(cmd)} failed with exit code {p.returncode}:\n{p.stderr}")
    with open(stats_path) as f:
        return json.load(f)


def measure(binary, scenes, sizes, families, reps, width, height, workdir, other_modes):
    """reps wavefront runs per scene, interleaved (repetition k of every scene before repetition k + 1 of
    any), so that a burst of load from other users lands on one repetition of several scenes rather than
    on every repetition of one scene. Then one run per scene in each of other_modes, for comparison.
    Returns {(family, n): record}: median render / build / load times, every render time, rays, ISA."""
    runs = {key: [] for key in scenes}
    for rep in range(reps):
        for n in sizes:
            for fam in families:
                stats = run_once(binary, scenes[(fam, n)], width, height,
                                 os.path.join(workdir, f"{fam}_{n}.stats.json"),
                                 os.path.join(workdir, f"{fam}_{n}.png"), "wavefront")
                runs[(fam, n)].append(stats)
                print(f"  rep {rep + 1}/{reps} {fam:8s} N={n:8d}  render {stats['time_s']['render'] * 1e3:8.2f} ms",
                      file=sys.stderr)
    results = {}
    for n in sizes:
        for fam in families:
            rs = runs[(fam, n)]
            render_s = [s["time_s"]["render"] for s in rs]
            last = rs[-1]
            if any(s["rays"] != last["rays"] for s in rs):  # same scene, same binary: the same rays
                sys.exit(f"scaling.py: {fam} N={n}: the ray counts changed between repetitions")
            r = {"render_s": statistics.median(render_s), "render_all_s": render_s,
                 "build_s": statistics.median(s["time_s"]["build"] for s in rs),
                 "load_s": statistics.median(s["time_s"]["load"] for s in rs),
                 "rays": last["rays"], "isa": last["isa"], "lanes": last["lanes"],
                 "width": last["width"], "height": last["height"], "other_modes_s": {}}
            r["mrays_per_s"] = r["rays"]["total"] / r["render_s"] / 1e6
            results[(fam, n)] = r
    for mode in other_modes:
        for n in sizes:
            for fam in families:
                stats = run_once(binary, scenes[(fam, n)], width, height,
                                 os.path.join(workdir, f"{fam}_{n}.{mode}.stats.json"),
                                 os.path.join(workdir, f"{fam}_{n}.{mode}.png"), mode)
                if stats["rays"] != results[(fam, n)]["rays"]:
                    sys.exit(f"scaling.py: {fam} N={n}: --mode {mode} traced {stats['rays']} rays, --mode wavefront "
                             f"{results[(fam, n)]['rays']}: the modes disagree, so the binary is broken; no figures "
                             "written")
                results[(fam, n)]["other_modes_s"][mode] = stats["time_s"]["render"]
                print(f"  {mode:9s} {fam:8s} N={n:8d}  render {stats['time_s']['render'] * 1e3:8.2f} ms",
                      file=sys.stderr)
    for n in sizes:
        for fam in families:
            r = results[(fam, n)]
            spread = (max(r["render_all_s"]) - min(r["render_all_s"])) / r["render_s"] * 100
            print(f"  {fam:8s} N={n:8d}  render {r['render_s'] * 1e3:8.2f} ms (spread {spread:5.1f} %)  "
                  f"build {r['build_s'] * 1e3:8.1f} ms  load {r['load_s']:6.2f} s  "
                  f"{r['rays']['total']:8d} rays  {r['mrays_per_s']:6.2f} Mrays/s", file=sys.stderr)
    return results


def save_results(path, meta, results):
    """The measurement as JSON: {"meta": ..., "results": {"<family>_<n>": record}}."""
    with open(path + ".tmp", "w") as f:
        json.dump({"meta": meta, "results": {f"{fam}_{n}": r for (fam, n), r in results.items()}}, f, indent=1)
        f.write("\n")
    os.replace(path + ".tmp", path)


def load_results(path):
    """The inverse of save_results: meta, {(family, n): record}."""
    with open(path) as f:
        saved = json.load(f)
    results = {}
    for key, r in saved["results"].items():
        fam, n = key.rsplit("_", 1)
        results[(fam, int(n))] = r
    return saved["meta"], results
