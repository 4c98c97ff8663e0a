#!/usr/bin/env python3
"""Draw the paper's figure set from one or more quadtrack trajectory.csv files.

Usage: plot_run.py --out DIR --prefix NAME [--title TEXT] LABEL=path/to/trajectory.csv [LABEL=...]

Writes DIR/NAME_path3d.png, _positions.png, _position_errors.png, _angles.png, _angle_errors.png and
_inputs.png: the 3-D path against the reference, positions, position errors, Euler angles, angle
errors and control inputs (the paper's Figs 3-7 for the helix, 8-13 for the circle). Every run is
overlaid; the reference is drawn from the first run. Exit 3 if matplotlib is not importable.
"""
import argparse
import csv
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)
except ImportError as exc:  # reported by the caller, never fatal to a run
    print(f"plot_run.py: matplotlib is not available ({exc})", file=sys.stderr)
    sys.exit(3)


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--prefix", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("runs", nargs="+", help="LABEL=path/to/trajectory.csv")
    a = ap.parse_args()
    runs = []
    for spec in a.runs:
        label, _, path = spec.rpartition("=")
        runs.append((label, load(path)))
    os.makedirs(a.out, exist_ok=True)
    ref = runs[0][1]
    styles = ["-", "--", "-.", ":"]

    def save(fig, name):
        if a.title:
            fig.suptitle(a.title, fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, f"{a.prefix}_{name}.png"), dpi=90)
        plt.close(fig)

    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(ref["x_ref"], ref["y_ref"], ref["z_ref"], "k:", lw=1.5, label="reference")
    for i, (label, d) in enumerate(runs):
        ax.plot(d["x"], d["y"], d["z"], styles[i % 4], lw=1.2, label=label)
    ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    save(fig, "path3d")

    def panels(name, keys, refkeys, ylabels, error=False, angle=False):
        fig, axes = plt.subplots(len(keys), 1, figsize=(7, 2.1 * len(keys)), sharex=True)
        for ax, k, rk, yl in zip(axes, keys, refkeys, ylabels):
            if not error and rk:
                ax.plot(ref["t"], ref[rk], "k:", lw=1.5, label="reference")
            for i, (label, d) in enumerate(runs):
                if error:
                    y = [v - r for v, r in zip(d[k], d[rk])]
                    if angle:
                        y = [wrap(v) for v in y]
                else:
                    y = d[k]
                ax.plot(d["t"], y, styles[i % 4], lw=1.1, label=label)
            ax.set_ylabel(yl)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=8, loc="best")
        axes[-1].set_xlabel("t [s]")
        save(fig, name)

    panels("positions", ["x", "y", "z"], ["x_ref", "y_ref", "z_ref"], ["x [m]", "y [m]", "z [m]"])
    panels("position_errors", ["x", "y", "z"], ["x_ref", "y_ref", "z_ref"],
           ["x - x_d [m]", "y - y_d [m]", "z - z_d [m]"], error=True)
    panels("angles", ["phi", "theta", "psi"], ["phi_ref", "theta_ref", "psi_ref"],
           ["phi [rad]", "theta [rad]", "psi [rad]"])
    panels("angle_errors", ["phi", "theta", "psi"], ["phi_ref", "theta_ref", "psi_ref"],
           ["phi - phi_d [rad]", "theta - theta_d [rad]", "psi - psi_d [rad]"], error=True, angle=True)
    panels("inputs", ["U1", "tau_phi", "tau_theta", "tau_psi"], [None] * 4,
           ["U1 [N]", "tau_phi [N m]", "tau_theta [N m]", "tau_psi [N m]"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
