"""The chart of docs/scaling.md: median render time against N on a log2 axis, one line per scene
family, with its least-squares fit a + b log2 N dashed. matplotlib (Debian: python3-matplotlib,
bash scripts/setup.sh docs). Standalone: python3 scripts/scaling_plot.py RESULTS.json OUT.svg|OUT.png"""
import math
import sys

try:
    import matplotlib
except ImportError:
    sys.exit(f"scaling: the chart needs matplotlib, which {sys.executable} does not have (Debian's "
             "python3-matplotlib, for /usr/bin/python3: bash scripts/setup.sh docs)")
matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)

from gen_bench_scenes import size_label  # noqa: E402

LABELS = {"spheres": "spheres (box, constant volume fraction)", "terrain": "terrain (heightfield mesh)"}
COLOURS = {"spheres": "#1f77b4", "terrain": "#d62728"}


def plot(path, results, fit, meta, sizes, families):
    """Writes the chart to path (SVG or PNG by its extension). The SVG is reproducible: text stays
    text, no date, fixed element ids, so the same figures give the same file."""
    plt.rcParams.update({"svg.fonttype": "none", "svg.hashsalt": "raylanes-scaling", "font.size": 10,
                         "font.family": "DejaVu Sans"})
    fig, ax = plt.subplots(figsize=(7.6, 5.0), dpi=100)
    xs = [math.log2(n) for n in sizes]
    for fam in families:
        c = COLOURS.get(fam)
        ms = [results[(fam, n)]["render_s"] * 1e3 for n in sizes]
        ax.plot(xs, ms, color=c, linewidth=2.2, marker="o", markersize=5, label=LABELS.get(fam, fam))
        f = fit[fam]
        ax.plot([xs[0], xs[-1]], [f["a"] + f["b"] * xs[0], f["a"] + f["b"] * xs[-1]], color=c, linewidth=1.4,
                linestyle=(0, (6, 4)), alpha=0.85,
                label=f"fit: {f['a']:.1f} + {f['b']:.2f} log2 N ms, R\u00b2 = {f['r2']:.3f}")
    ax.set_xticks(xs, [size_label(n) for n in sizes])
    ax.set_xlim(xs[0] - 0.3, xs[-1] + 0.3)
    ax.set_ylim(bottom=0)
    ax.grid(True, color="#e4e4e4")
    ax.set_axisbelow(True)
    ax.set_xlabel(f"N, primitives (log2 scale: 2^{int(xs[0])} .. 2^{int(xs[-1])})")
    ax.set_ylabel("render time (ms)")
    ax.set_title("raylanes render time vs N (log scale)", fontweight="bold", fontsize=13, pad=22)
    ax.text(0.5, 1.02, f"{meta['width']}x{meta['height']}, 1 spp, wavefront, 1 thread, {meta['isa']}; "
                       f"median of {meta['reps']}; dashed: least-squares a + b log2 N",
            transform=ax.transAxes, ha="center", va="bottom", fontsize=9, color="#555555")
    # Lines and fits in the legend in the families' order: line, its fit, next line, its fit.
    ax.legend(loc="upper left", framealpha=0.92, edgecolor="#aaaaaa")
    fig.tight_layout()
    fig.savefig(path, metadata={"Date": None} if path.endswith(".svg") else None)
    plt.close(fig)


def main():
    import scaling_fit
    import scaling_run
    from gen_bench_scenes import FAMILIES, SIZES
    if len(sys.argv) != 3:
        sys.exit("usage: python3 scripts/scaling_plot.py RESULTS.json OUT.svg|OUT.png")
    meta, results = scaling_run.load_results(sys.argv[1])
    plot(sys.argv[2], results, scaling_fit.fits(results, SIZES, FAMILIES), meta, SIZES, FAMILIES)


if __name__ == "__main__":
    main()
