"""The report's plots (matplotlib), each returned as PNG bytes. Backends are coloured by their place
in the one backend list (Backends.colour)."""
import io

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import analysis  # noqa: E402
from .prose import num  # noqa: E402


def figure_png(fig):
    # One tight_layout pass fits labels and legends: savefig's bbox_inches="tight" drew every figure
    # twice, and constrained layout's two passes were half of the drawing, profiled (the fixture's report,
    # 2 runs each alternated: constrained 12.3, 15.1 s; tight_layout 10.4, 11.1 s).
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def log_axes(ax, xlabel, ylabel, xbase=10, **legend):
    """Log-log axes, labelled, with a light grid and the legend (LEGEND: its options)."""
    ax.set_xscale("log", base=xbase)
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=.3)
    ax.legend(**legend)


def method_style(m, bk):
    """Colour: backend; line: solid = stochastic, dashed = fixed range, thin dotted = interleave 1;
    marker: o = ellipsoid, s = sphere, ^ = bounds that do not matter."""
    style = "--" if m["range"] == "fixed" else (":" if m["interleave"] == 1 else "-")
    marker = {"ellipsoid": "o", "sphere": "s"}.get(m["bounds"], "^")
    return bk.colour(m["backend"]), style, marker


def equal_error(ee, bk):
    """Time against error: every method's measured points and Pareto staircase, the target errors."""
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    for r in ee["methods"]:
        m, pts = r["method"], [p for p in r["points"] if p["error"] > 0]
        colour, style, marker = method_style(m, bk)
        ax.plot([p["error"] for p in pts], [p["time_ms"] for p in pts], marker, color=colour, ms=3, alpha=.4)
        stair = [r["points"][i] for i in r["staircase"] if r["points"][i]["error"] > 0]
        ax.plot([p["error"] for p in stair], [p["time_ms"] for p in stair], style, marker=marker, ms=4,
                color=colour, label=r["label"], drawstyle="steps-post")
        for p in stair:
            if p["time_interval"]:
                ax.plot([p["error"]] * 2, p["time_interval"], "-", color=colour, lw=.8)
    for t in ee["targets"]:
        ax.axvline(t, color="k", ls=":", lw=.7)
    log_axes(ax, "RMSE of the indirect image", "backend ms", fontsize=6, ncol=2)
    return figure_png(fig)


def bounds(f, paper):
    """(a) VPLs/pixel and time against alpha: sphere, spheroid (the paper's ellipsoid) and the narrowed
    ellipsoid where measured, beside the paper's sphere and ellipsoid."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9.6, 3.6))
    for bound, style in (("sphere", "s--"), ("spheroid", "o-"), ("ellipsoid", "D-")):
        pts = [(r["alpha"], r[bound]) for r in f["rows"] if r[bound]]
        ax.plot([x for x, _ in pts], [v["glossy_vpls_per_pixel"] for _, v in pts], style, label=bound)
        bx.plot([x for x, _ in pts], [v["time_ms"] for _, v in pts], style, label=bound)
    pb = paper["bounds"]
    for bound, marker, label in (("sphere", "s", "paper sphere"), ("ellipsoid", "o", "paper ellipsoid (spheroid)")):
        ax.plot(pb["alphas"], pb[f"{bound}_vpls_per_pixel"], "k:", marker=marker, alpha=.5, label=label)
        bx.plot(pb["alphas"], pb[f"{bound}_tiled_ms"], "k:", marker=marker, alpha=.5, label=label)
    for x, y in ((ax, "VPLs / pixel"), (bx, "backend ms")):
        x.set_xscale("log")
        x.invert_xaxis()
        x.set_xlabel("GGX alpha (rougher to the left)")
        x.set_ylabel(y)
        x.grid(alpha=.3)
        x.legend(fontsize=7)
    return figure_png(fig)


def vpl_count(f):
    """(b) time, accepted VPLs/pixel and bias at equal delta, and time at equal error, against VPLs."""
    rows = f["at_equal_delta"]
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.4))
    deltas = sorted({r["error_bound"] for r in rows if r["error_bound"] is not None})
    colours = plt.get_cmap("viridis")(np.linspace(0, .9, max(len(deltas), 1)))
    for d, c in zip(deltas, colours):
        for g, style in (("stochastic", "o-"), ("fixed", "s--")):
            pts = sorted((r for r in rows if r["range"] == g and r["error_bound"] == d), key=lambda r: r["vpls"] or 0)
            if not pts:
                continue
            xs = [r["vpls"] for r in pts]
            axes[0].plot(xs, [r["time_ms"] for r in pts], style, color=c, ms=3, label=f"{g} {num(d)}")
            axes[1].plot(xs, [r["accepted_vpls_per_pixel"] for r in pts], style, color=c, ms=3)
            axes[2].plot(xs, [r["bias"]["mean"] if r["bias"] else float("nan") for r in pts], style, color=c, ms=3)
    for t in f["targets"]:
        for g, style in (("stochastic", "o-"), ("fixed", "s--")):
            pts = sorted((r for r in f["at_equal_error"] if r["range"] == g and r["target"] == t
                          and r["time_ms"] is not None), key=lambda r: r["rsm"])
            if pts:
                axes[3].plot([r["rsm"] for r in pts], [r["time_ms"] for r in pts], style, ms=3,
                             label=f"{g} RMSE {num(t)}")
    for ax, title in zip(axes, ("ms at equal delta", "accepted VPLs/px at equal delta",
                                f"bias ({analysis.MIN_SEEDS}+ seeds) at equal delta", "ms at equal error")):
        ax.set_title(title, fontsize=9)
        ax.set_xscale("log", base=2)
        ax.grid(alpha=.3)
        ax.set_xlabel("RSM side" if ax is axes[3] else "VPLs")
        if ax.lines and ax in (axes[0], axes[3]):
            ax.legend(fontsize=6)
    return figure_png(fig)


def backends(f, others, paper_ratios):
    """(c) each other backend's time over tiled's per error bound, with the paper's ranges as bands."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for n, b in enumerate(others):
        pts = [(r["error_bound"], r[f"{b}_over_tiled"]) for r in f["rows"] if r[f"{b}_over_tiled"]]
        line, = ax.plot([x for x, _ in pts], [c["speedup"] for _, c in pts], "os^vD"[n % 5] + "-",
                        label=f"{b} / tiled")
        for x, c in pts:
            if c["interval"]:
                ax.plot([x, x], c["interval"], "-", color=line.get_color(), lw=.8)
        if b in paper_ratios:
            lo, hi = paper_ratios[b]
            ax.axhspan(lo, hi, alpha=.12, color=line.get_color(), label=f"paper {b} / tiled")
    log_axes(ax, "error bound delta", "time over tiled's (the same image)", fontsize=7)
    return figure_png(fig)


def seeds(found):
    """(d) RMSE of the K-seed mean against K, beside slope -0.5."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for f in found:
        ax.plot(f["k"], f["rmse"], "o-", label=f"{f['label']} ({f['problem']['scene']})")
    k = max((f["k"] for f in found), key=len)
    e0 = max(f["rmse"][0] for f in found)
    ax.plot(k, [e0 * x ** -0.5 for x in k], "k:", label="slope -0.5")
    log_axes(ax, "K seeds averaged", "RMSE", xbase=2, fontsize=7)
    return figure_png(fig)


def frames(scene, lines):
    """Per-frame times: LINES of (label, frame_times_ms)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for lab, t in lines:
        ax.plot(range(1, len(t) + 1), t, "o-", ms=3, label=lab)
    ax.set_xlabel("timed frame")
    ax.set_ylabel("frame ms")
    ax.set_title(scene)
    ax.legend(fontsize=6)
    ax.grid(alpha=.3)
    return figure_png(fig)


def temporal(scene, lines):
    """Flicker and running-mean RMSE per frame: LINES of (label, flicker, running_mean_rmse)."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 3.6))
    for lab, flicker, running in lines:
        fl = [v if v is not None else float("nan") for v in flicker]
        rm = [v if v is not None else float("nan") for v in running]
        if fl:
            a.plot(range(1, len(fl) + 1), fl, "o-", ms=3, label=lab)
        if rm:
            b.plot(range(1, len(rm) + 1), rm, "o-", ms=3, label=lab)
    a.set_xlabel("frame")
    a.set_ylabel("relative frame-to-frame difference")
    a.set_title(f"{scene}: flicker")
    b.set_xlabel("frames averaged")
    b.set_ylabel("RMSE of the running mean")
    b.set_title(f"{scene}: convergence")
    if all(v is not None and v > 0 for _, _, running in lines for v in running):
        b.set_yscale("log")
    for ax in (a, b):
        ax.grid(alpha=.3)
        if ax.lines:
            ax.legend(fontsize=6)
    return figure_png(fig)
