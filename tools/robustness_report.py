#!/usr/bin/env python3
"""Write docs/ROBUSTNESS.md (stdout) from the sweep directories of scripts/robustness.sh."""
import csv
import json
import os
import sys

root = sys.argv[1]
states = ["x", "y", "z", "phi", "theta", "psi"]


def load(name):
    d = os.path.join(root, name)
    return json.load(open(os.path.join(d, "summary.json"))), list(csv.DictReader(open(os.path.join(d, "runs.csv"))))


def g(v):
    return f"{v:.4g}"


print("# Robustness campaigns\n")
print("Written by `scripts/robustness.sh` (run by `scripts/reproduce.sh`): every number below comes from the "
      "`quadtrack sweep` outputs in `results/robustness/`. ISE = ∫e²dt over the 40 s run from the full-rate "
      "record; statistics are over the runs that ended `ok`; CVaR95 is the mean of the worst 5 %; the failure "
      "interval is Clopper–Pearson at 95 %. *proposed* = MPCxy + underactuated NL H∞, *baseline* = the "
      "reconstructed MPCxyz + NL H∞ with its frozen R_z.\n")

campaigns = [
    ("circle_vertices", "The paper's circle, all 16 vertices of the ±40 % box (mass, Ixx, Iyy, Izz)",
     "`quadtrack sweep scenarios/circle_uncertainty.yaml --sampling vertices`"),
    ("circle_lhs", "The paper's circle, 1,000 Latin-hypercube samples of the ±40 % box",
     "`quadtrack sweep scenarios/circle_uncertainty.yaml --sampling lhs --samples 1000`"),
    ("helix_turbulence", "The helix in Dryden turbulence (W20 = 7.5 m/s, through linear drag) with sensor noise, a 5 ms "
     "delay and the paper's 6-DOF steps; 200 Monte Carlo samples of the ±40 % box, each with its own turbulence "
     "and noise", "`quadtrack sweep scenarios/helix_turbulence.yaml`"),
]
worst_ratios = {}
for key, title, cmd in campaigns:
    print(f"## {title}\n\nCommand: {cmd} (and the same with `--set controller.type=fully_actuated_hinf_mpcxyz "
          f"--set controller.outer.R_z=0.0001` for the baseline).\n")
    sums = {c: load(f"{key}_{c}") for c in ("proposed", "baseline")}
    for c, (s, _) in sums.items():
        lo, hi = s["failure_rate_ci95"]
        print(f"- {c}: {s['runs']} runs, {s['failures']} not `ok` (failure rate 95 % CI [{lo:.3g}, {hi:.3g}])"
              + (", **interrupted**" if s.get("interrupted") else ""))
    print("\n| state | stat | proposed | baseline | baseline/proposed |\n|---|---|---:|---:|---:|")
    for st in states:
        for stat in ("mean", "median", "p95", "worst", "cvar95"):
            p = sums["proposed"][0]["ise"][st][stat]
            b = sums["baseline"][0]["ise"][st][stat]
            ratio = b / p if p > 0 else float("nan")
            print(f"| {st} | {stat} | {g(p)} | {g(b)} | {ratio:.3f} |")
        p = sums["proposed"][0]["ise"][st]["worst"]
        b = sums["baseline"][0]["ise"][st]["worst"]
        worst_ratios.setdefault(key, {})[st] = b / p if p > 0 else float("nan")
    for c in ("proposed", "baseline"):
        fig = f"figures/robustness/{key}_{c}_ise.png"
        if os.path.exists(os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "..", "docs", fig)):
            print(f"\n**{c}: ISE distributions**\n\n![{key} {c}]({fig})")
    print()

print("## Worst-case ISE ratios (baseline / proposed)\n")
print("| campaign | " + " | ".join(states) + " |\n|---|" + "---:|" * len(states))
for key, _, _ in campaigns:
    print(f"| {key} | " + " | ".join(f"{worst_ratios[key][s]:.3f}" for s in states) + " |")
print("\nA ratio above 1 means the baseline's worst run is worse than the proposed controller's worst run.")
