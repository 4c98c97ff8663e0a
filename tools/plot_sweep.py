#!/usr/bin/env python3
"""ISE distributions of a sweep: plot_sweep.py DIR (reads DIR/runs.csv, writes DIR/figures/ise_distributions.png)."""
import csv
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as exc:
    print(f"plot_sweep.py: matplotlib is not available ({exc})", file=sys.stderr)
    sys.exit(3)

d = sys.argv[1]
rows = [r for r in csv.DictReader(open(os.path.join(d, "runs.csv"))) if r["status"] == "ok"]
states = ["x", "y", "z", "phi", "theta", "psi"]
fig, axes = plt.subplots(2, 3, figsize=(10, 5.5))
for ax, s in zip(axes.flat, states):
    v = [float(r[f"ise_{s}"]) for r in rows]
    ax.hist(v, bins=max(5, min(40, len(v) // 5)), color="tab:blue", alpha=0.8)
    ax.set_title(f"ISE {s}", fontsize=9)
    ax.grid(alpha=0.3)
fig.suptitle(f"{len(rows)} runs that ended ok", fontsize=10)
fig.tight_layout()
os.makedirs(os.path.join(d, "figures"), exist_ok=True)
fig.savefig(os.path.join(d, "figures", "ise_distributions.png"), dpi=90)
