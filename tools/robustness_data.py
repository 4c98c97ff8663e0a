#!/usr/bin/env python3
"""Collect the numbers of docs/ROBUSTNESS.md from the sweep directories of scripts/robustness.sh.

Usage: robustness_data.py RESULTS_DIR DOCS_DIR OUT.json BASELINE_ARGS...

The statistics themselves (mean, median, p95, worst, CVaR95, Clopper–Pearson interval) are computed by
`quadtrack sweep` into each summary.json; this script only gathers them, forms the baseline/proposed
ratios and notes which figures exist. The page is tools/templates/ROBUSTNESS.md.j2, rendered by
tools/render_page.py.
"""
import json
import os
import sys

from pagedata import write_json_atomic

STATES = ["x", "y", "z", "phi", "theta", "psi"]
STATS = ["mean", "median", "p95", "worst", "cvar95"]
CAMPAIGNS = [
    ("circle_vertices", "The paper's circle, all 16 vertices of the ±40 % box (mass, Ixx, Iyy, Izz)",
     "quadtrack sweep scenarios/circle_uncertainty.yaml --sampling vertices"),
    ("circle_lhs", "The paper's circle, 1,000 Latin-hypercube samples of the ±40 % box",
     "quadtrack sweep scenarios/circle_uncertainty.yaml --sampling lhs --samples 1000"),
    ("helix_turbulence", "The helix in Dryden turbulence (W20 = 7.5 m/s, through linear drag) with sensor noise, a 5 ms "
     "delay and the paper's 6-DOF steps; 200 Monte Carlo samples of the ±40 % box, each with its own turbulence "
     "and noise", "quadtrack sweep scenarios/helix_turbulence.yaml"),
]


def ratio(b, p):
    return b / p if p > 0 else float("nan")


def main(argv):
    if len(argv) < 4:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    root, docs, out = argv[1:4]
    data = {"baseline_args": " ".join(argv[4:]), "campaigns": []}
    for key, title, command in CAMPAIGNS:
        c = {"key": key, "title": title, "command": command, "controllers": {}, "rows": [], "worst_ratio": {}}
        summaries = {}
        for ctl in ("proposed", "baseline"):
            path = os.path.join(root, f"{key}_{ctl}", "summary.json")
            try:
                with open(path, encoding="utf-8") as f:
                    s = json.load(f)
            except (OSError, ValueError) as e:
                print(f"robustness_data.py: {path}: {e}", file=sys.stderr)
                return 2
            summaries[ctl] = s
            fig = f"figures/robustness/{key}_{ctl}_ise.png"
            c["controllers"][ctl] = {
                "runs": s["runs"], "failures": s["failures"], "failure_rate_ci95": s["failure_rate_ci95"],
                "invalid_configs": s.get("invalid_configs", 0),
                "ok_runs": s["ok_runs"], "settled_runs": s["settled_runs"],
                "settling_not_observed_runs": s["settling_not_observed_runs"],
                "interrupted": bool(s.get("interrupted")),
                "figure": fig if os.path.exists(os.path.join(docs, fig)) else "",
            }
        for st in STATES:
            for stat in STATS:
                p = summaries["proposed"]["ise"][st][stat]
                b = summaries["baseline"]["ise"][st][stat]
                c["rows"].append({"state": st, "stat": stat, "proposed": p, "baseline": b, "ratio": ratio(b, p)})
            c["worst_ratio"][st] = ratio(summaries["baseline"]["ise"][st]["worst"], summaries["proposed"]["ise"][st]["worst"])
        data["campaigns"].append(c)
    write_json_atomic(out, data)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
