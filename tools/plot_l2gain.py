#!/usr/bin/env python3
"""Plot the measured L2 gain against frequency, with the attenuation level gamma.

Usage: plot_l2gain.py DIR   (reads DIR/l2gain.csv and DIR/sigma_max.csv, writes DIR/l2gain.png)
"""
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figstyle  # noqa: E402
import safeio  # noqa: E402

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as exc:
    print(f"plot_l2gain.py: matplotlib is not available ({exc})", file=sys.stderr)
    sys.exit(3)

d = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(d, "l2gain.csv"))))
sig = list(csv.DictReader(open(os.path.join(d, "sigma_max.csv"))))
gamma = float(rows[0]["gamma"])
fig, ax = plt.subplots(figsize=(7, 4))
ax.semilogx([float(r["frequency_radps"]) for r in sig], [float(r["sigma_max"]) for r in sig], "k-", lw=1,
            label="(a) sigma_max of the frequency response")
marks = {"a": "o", "a'": "s", "b": "^"}
for setting, m in marks.items():
    pts = [(float(r["frequency_radps"]), float(r["gain"])) for r in rows
           if r["setting"] == setting and r["family"] in ("sine", "worst-case") and r["gain"] not in ("nan", "")]
    if pts:
        ax.semilogx([p[0] for p in pts], [p[1] for p in pts], m, mfc="none", label=f"({setting}) measured, sinusoids")
ax.axhline(gamma, color="r", ls="--", label=f"gamma = {gamma:g}")
ax.set_xlabel("frequency [rad/s]")
ax.set_ylabel("L2 gain  ||zeta|| / ||d||")
ax.grid(alpha=0.3, which="both")
figstyle.legend_above(fig, [ax], title="Measured L2 gain of the H∞ error dynamics against γ", ncol=2, fontsize=8)
safeio.savefig(fig, os.path.join(d, "l2gain.png"))
