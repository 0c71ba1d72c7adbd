"""The fits of docs/scaling.md: least squares t = a + b log2 N (and, for comparison, a straight line in
N and a power law) over the measured render times and ns per ray. Standard library only."""
import math


def fit_line(xs, ys):
    """Least squares y = a + b x; returns a, b, R^2."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    b = sxy / sxx
    a = my - b * mx
    ss_res = sum((y - (a + b * x)) ** 2 for x, y in zip(xs, ys))
    ss_tot = sum((y - my) ** 2 for y in ys)
    return a, b, (1 - ss_res / ss_tot) if ss_tot > 0 else 1.0


def fits(results, sizes, families):
    """results: {(family, n): the measured record of scaling_run.measure}. Per family: the log N fit
    of the render time (a ms, b ms per doubling, r2), the R^2 of the other two models, the ns per ray
    and its fit, and the same per render mode ("modes")."""
    out = {}
    xs = [math.log2(n) for n in sizes]
    for fam in families:
        ms = [results[(fam, n)]["render_s"] * 1e3 for n in sizes]
        ns_per_ray = [results[(fam, n)]["render_s"] * 1e9 / results[(fam, n)]["rays"]["total"] for n in sizes]
        a, b, r2 = fit_line(xs, ms)
        # for comparison: a straight line in N (what a BVH-less tracer would give) and a power law
        _, _, r2_lin = fit_line([float(n) for n in sizes], ms)
        _, alpha, r2_pow = fit_line([math.log(n) for n in sizes], [math.log(t) for t in ms])
        ar, br, r2r = fit_line(xs, ns_per_ray)
        modes = {}
        for m in ["wavefront"] + sorted(results[(fam, sizes[0])]["other_modes_s"]):
            ts = [results[(fam, n)]["render_s"] if m == "wavefront" else results[(fam, n)]["other_modes_s"][m]
                  for n in sizes]
            per_ray = [t * 1e9 / results[(fam, n)]["rays"]["total"] for t, n in zip(ts, sizes)]
            ma, mb, mr2 = fit_line(xs, per_ray)
            modes[m] = {"ns_per_ray": per_ray, "a": ma, "b": mb, "r2": mr2, "ratio": per_ray[-1] / per_ray[0]}
        out[fam] = {"modes": modes, "a": a, "b": b, "r2": r2, "r2_linear_in_n": r2_lin, "alpha": alpha, "r2_power": r2_pow,
                    "ratio": ms[-1] / ms[0], "ns_per_ray": ns_per_ray, "ray_a": ar, "ray_b": br, "ray_r2": r2r,
                    "ray_ratio": ns_per_ray[-1] / ns_per_ray[0]}
    return out
