#!/usr/bin/env python3
"""Flies the paper's helix (scenarios/paper_helix.yaml) through `import quadtrack` and plots it.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/fly_helix.py [--out helix.png]
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import quadtrack

ROOT = Path(__file__).resolve().parents[2]

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="helix.png", help="figure file to write")
args = parser.parse_args()

result = quadtrack.run(quadtrack.load_scenario(ROOT / "scenarios" / "paper_helix.yaml"))
tr = result.trajectory
print(f"{result.status}: ISE x={result.metrics['ise']['x']:.4g} y={result.metrics['ise']['y']:.4g} "
      f"z={result.metrics['ise']['z']:.4g} psi={result.metrics['ise']['psi']:.4g}")

fig = plt.figure(figsize=(10, 4))
ax = fig.add_subplot(1, 2, 1, projection="3d")
ax.plot(tr["x_ref"], tr["y_ref"], tr["z_ref"], "k--", lw=1, label="reference")
ax.plot(tr["x"], tr["y"], tr["z"], lw=1.2, label="flown")
ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
ax.legend()
ax2 = fig.add_subplot(1, 2, 2)
for name in ("x", "y", "z"):
    ax2.plot(tr["t"], tr[name] - tr[name + "_ref"], label=f"{name} - {name}_ref")
ax2.set_xlabel("t [s]"), ax2.set_ylabel("error [m]")
ax2.legend()
fig.tight_layout()
fig.savefig(args.out, dpi=150)
print(f"wrote {args.out}")
