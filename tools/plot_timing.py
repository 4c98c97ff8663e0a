#!/usr/bin/env python3
"""Latency histograms of `quadtrack run --timing`: plot_timing.py DIR (reads DIR/timing.json, writes
DIR/figures/timing.png): one panel per loop, log time axis, with its p50, p99 and budget marked."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import safeio  # noqa: E402

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as exc:
    print(f"plot_timing.py: matplotlib is not available ({exc})", file=sys.stderr)
    sys.exit(3)

d = sys.argv[1]
with open(os.path.join(d, "timing.json"), encoding="utf-8") as f:
    t = json.load(f)
loops = [lp for lp in t["loops"] if lp["calls"] > 0]
fig, axes = plt.subplots(len(loops), 1, figsize=(7, 1.9 * len(loops) + 0.6), squeeze=False)
for ax, lp in zip(axes[:, 0], loops):
    e, c = lp["histogram"]["edges_ns"], lp["histogram"]["counts"]
    ax.bar(e[:-1], c, width=[b - a for a, b in zip(e[:-1], e[1:])], align="edge", color="tab:blue", alpha=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for key, style, label in (("p50_ns", "-", "p50"), ("p99_ns", "--", "p99"), ("budget_ns", ":", "budget")):
        if lp[key] > 0:
            ax.axvline(lp[key], color="k" if key != "budget_ns" else "tab:red", ls=style, lw=1, label=f"{label} {lp[key]:.0f} ns")
    ax.set_title(f"{lp['name']} (period {lp['period_s'] * 1e3:g} ms): {lp['calls']} calls, {lp['overruns']} over budget",
                 fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1), frameon=False)  # beside the panel, off the bars
    ax.grid(alpha=0.3)
axes[-1, 0].set_xlabel("latency [ns]")
fig.tight_layout()
os.makedirs(os.path.join(d, "figures"), exist_ok=True)
safeio.savefig(fig, os.path.join(d, "figures", "timing.png"))
