#!/usr/bin/env python3
"""Draw the paper's figure set from one or more quadtrack trajectory.csv files.

Usage: plot_run.py --out DIR --prefix NAME [--title TEXT] LABEL=path/to/trajectory.csv [LABEL=...]

Writes DIR/NAME_path3d.png, _positions.png, _position_errors.png, _angles.png, _angle_errors.png and
_inputs.png: the 3-D path against the reference, positions, position errors, Euler angles, angle
errors and control inputs (the paper's Figs 3-7 for the helix, 8-13 for the circle). Every run is
overlaid. The position reference is drawn once (every run has the same); the attitude references φ_d,
θ_d come from each run's own outer loop, so each run's are drawn in its colour. Time series mark the
disturbance steps and shade where a run's inputs saturated. A LABEL that is a controller type is shown by
its reader's name (tools/figstyle.py). Exit 3 if matplotlib is not importable.
"""
import argparse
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
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)
except ImportError as exc:  # reported by the caller, never fatal to a run
    print(f"plot_run.py: matplotlib is not available ({exc})", file=sys.stderr)
    sys.exit(3)


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


wrap = figstyle.wrap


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
        runs.append((figstyle.controller_name(label), load(path)))
    os.makedirs(a.out, exist_ok=True)
    ref = runs[0][1]
    styles = ["-", "--", "-.", ":"]
    colors = figstyle.COLORS
    steps = figstyle.disturbance_times(ref)
    sat = [figstyle.saturation_intervals(d) for _, d in runs]

    def save(fig, name):
        if a.title:
            fig.suptitle(a.title, fontsize=10)
        fig.tight_layout()
        safeio.savefig(fig, os.path.join(a.out, f"{a.prefix}_{name}.png"), dpi=figstyle.DPI)
        plt.close(fig)

    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(ref["x_ref"], ref["y_ref"], ref["z_ref"], "k:", lw=1.5, label="reference")
    for i, (label, d) in enumerate(runs):
        ax.plot(d["x"], d["y"], d["z"], styles[i % 4], color=colors[i % 6], lw=1.2, label=label)
    ax.set_xlabel("x [m]"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    save(fig, "path3d")

    def panels(name, keys, refkeys, ylabels, error=False, angle=False, own_refs=()):
        fig, axes = plt.subplots(len(keys), 1, figsize=(7, 2.1 * len(keys)), sharex=True)
        for row, (ax, k, rk, yl) in enumerate(zip(axes, keys, refkeys, ylabels)):
            figstyle.mark_time_axis(ax, steps, [], first=row == 0)
            for i, spans in enumerate(sat):
                for j, (t0, t1) in enumerate(spans):
                    ax.axvspan(t0, t1, color=colors[i % 6], alpha=0.12, lw=0,
                               label=f"{runs[i][0]}: input saturated" if row == 0 and j == 0 else None)
            if not error and rk and k in own_refs:
                for i, (label, d) in enumerate(runs):
                    ax.plot(d["t"], d[rk], ":", color=colors[i % 6], lw=1.4,
                            label=f"{label}: reference" if len(runs) > 1 else "reference")
            elif not error and rk:
                ax.plot(ref["t"], ref[rk], "k:", lw=1.5, label="reference")
            for i, (label, d) in enumerate(runs):
                if error:
                    y = [v - r for v, r in zip(d[k], d[rk])]
                    if angle:
                        y = [wrap(v) for v in y]
                else:
                    y = d[k]
                ax.plot(d["t"], y, styles[i % 4], color=colors[i % 6], lw=1.1, label=label)
            ax.set_ylabel(yl)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7, loc="best")
        axes[-1].set_xlabel("t [s]")
        save(fig, name)

    panels("positions", ["x", "y", "z"], ["x_ref", "y_ref", "z_ref"], ["x [m]", "y [m]", "z [m]"])
    panels("position_errors", ["x", "y", "z"], ["x_ref", "y_ref", "z_ref"],
           ["x − x_d [m]", "y − y_d [m]", "z − z_d [m]"], error=True)
    panels("angles", ["phi", "theta", "psi"], ["phi_ref", "theta_ref", "psi_ref"],
           ["φ [rad]", "θ [rad]", "ψ [rad]"], own_refs=("phi", "theta"))
    panels("angle_errors", ["phi", "theta", "psi"], ["phi_ref", "theta_ref", "psi_ref"],
           ["φ − φ_d [rad]", "θ − θ_d [rad]", "ψ − ψ_d [rad]"], error=True, angle=True)
    panels("inputs", ["U1", "tau_phi", "tau_theta", "tau_psi"], [None] * 4,
           ["U1 [N]", "τ_φ [N·m]", "τ_θ [N·m]", "τ_ψ [N·m]"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
