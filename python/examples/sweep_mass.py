#!/usr/bin/env python3
"""A mass sweep of the paper's circle (scenarios/circle_uncertainty.yaml, mass only), tabulated and
plotted with pandas (apt-get install python3-pandas).

    PYTHONPATH=build/python /usr/bin/python3 python/examples/sweep_mass.py [--samples 40] [--out sweep_mass.png]
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import pandas as pd

import quadtrack

ROOT = Path(__file__).resolve().parents[2]
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--samples", type=int, default=40)
parser.add_argument("--out", default="sweep_mass.png")
args = parser.parse_args()

scenario = quadtrack.load_scenario(ROOT / "scenarios" / "circle_uncertainty.yaml",
                                   overrides={"uncertainty.parameters": {"mass": [0.6, 1.4]}})
runs, summary = quadtrack.sweep(scenario, samples=args.samples, seed=1, threads=2)
df = pd.DataFrame(runs).sort_values("mass")
print(df[["mass", "status", "ise_x", "ise_y", "ise_z", "ise_psi"]].to_string(index=False))
print(f"median ISE z {summary['ise']['z']['median']:.4g}, failures {summary['failures']} of {summary['runs']}")
ax = df.plot(x="mass", y=["ise_x", "ise_y", "ise_z"], marker="o", logy=True, figsize=(6, 4))
ax.set_xlabel("plant mass / nominal mass"), ax.set_ylabel("ISE")
ax.figure.tight_layout()
ax.figure.savefig(args.out, dpi=150)
print(f"wrote {args.out}")
