#!/usr/bin/env python3
"""A flight animation of one quadtrack run (what `quadtrack animate` runs).

Usage: animate.py DIR [--out FILE.mp4|FILE.gif] [--speed S] [--fps N] [--size WxH] [--start T0] [--end T1]

Without --out: DIR/flight.mp4 where ffmpeg is installed, else DIR/flight.gif.

Draws the vehicle as its arms and rotors at the true attitude (ZYX Euler angles of trajectory.csv, arm
length and rotor layout from scenario.yaml), the reference path and the flown trail. Frame k shows the
state at t = T0 + k·S/N, so the video runs at S × real time (S = 1 by default). MP4 needs ffmpeg
(Debian: ffmpeg); GIF uses Pillow (a matplotlib dependency). A progress bar goes to stderr while encoding.

The file is written atomically (tools/safeio.py) and sealed: its mark (the MP4's comment metadata, a GIF
comment) carries a hash of its own bytes, so an existing output, DIR/flight.* or --out, is replaced only
while it is a previous animation, unedited, and anything else is left alone. At most
20,000 frames are drawn (MAX_FRAMES); a longer window is refused (raise --speed, lower --fps or shorten
--start/--end). Put DIR after `--` when it starts with a dash: `animate.py --fps 5 -- --odd-name`.

Exit 0 when written; 2 for bad input, before anything is written (no or a malformed trajectory.csv,
named with the row and column, a DIR that is not a directory, an --out whose folder does not exist or
with an unknown extension, a file at the output that quadtrack did not write, an empty time window,
too many frames); 1 for an unexpected error or a write error; 130 when interrupted; 3 without
matplotlib, or ffmpeg for MP4."""
import argparse
import math
import os
import re
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import figstyle  # noqa: E402
import resultfiles as rf  # noqa: E402
import safeio  # noqa: E402

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401
except ImportError as exc:
    print(f"animate.py: matplotlib is not available ({exc})", file=sys.stderr)
    sys.exit(3)


TOOL = "quadtrack animate"
MAX_FRAMES = 20000  # a 40 s run at 25 fps is 1001; more is a mistake in --fps/--speed/--start/--end


class MarkedPillowWriter(animation.PillowWriter):
    """matplotlib's GIF writer, with quadtrack's mark and seal as the GIF's comment (Pillow >= 9.0).
    matplotlib calls finish() also when the encoding fails or is interrupted (its `saving` context's
    `finally`); then there is nothing to save, and the exception on its way out must stay the one seen."""

    def finish(self):
        if not self._frames or sys.exc_info()[0] is not None:
            self._frames = []
            return
        self._frames[0].save(self.outfile, save_all=True, append_images=self._frames[1:],
                             duration=int(1000 / self.fps), loop=0, comment=f"{safeio.PROVENANCE} animate {safeio.SEAL_PLACEHOLDER}")


class MarkedFFMpegWriter(animation.FFMpegWriter):
    """matplotlib's MP4 writer with quadtrack's mark and seal (ffmpeg's `-metadata comment=`). When the
    encoding fails or is interrupted, finish() stops ffmpeg instead of waiting for it and checking its
    exit status, so that the exception on its way out stays the one seen (130 for Ctrl-C, not 1)."""

    def __init__(self, fps):
        super().__init__(fps=fps, metadata={"comment": f"{safeio.PROVENANCE} animate {safeio.SEAL_PLACEHOLDER}"})

    def finish(self):
        proc = getattr(self, "_proc", None)
        if sys.exc_info()[0] is not None and proc is not None:
            try:
                proc.kill()
                proc.communicate()
            except Exception:  # noqa: BLE001 - already failing; the first exception is the one to report
                pass
            return
        super().finish()


def vehicle_geometry(scenario):
    """Arm length [m] and rotor layout ('plus' or 'x') of a resolved scenario.yaml; the defaults without one."""
    arm, layout, section, sub = 0.21, "plus", "", ""
    if not os.path.lexists(scenario):
        return arm, layout
    for line in rf.read_text(scenario).splitlines():
        m = re.match(r"^(\w+):", line)
        if m:
            section, sub = m.group(1), ""
            continue
        m = re.match(r"^  (\w+):\s*(.*)$", line)
        if m:
            sub = m.group(1)
            if section == "vehicle" and sub == "arm_length_m":
                try:
                    arm = float(m.group(2))
                except ValueError:
                    arm = float("nan")
                if not (math.isfinite(arm) and arm > 0):
                    raise safeio.BadInput(f"{scenario}: vehicle.arm_length_m: {m.group(2).strip()!r} is not a length > 0")
        m = re.match(r"^    layout:\s*(\w+)", line)
        if m and section == "plant":
            layout = m.group(1)
    return arm, layout


def rotation(phi, theta, psi):
    """R_IB = Rz(ψ) Ry(θ) Rx(φ): body → inertial."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return [[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf]]


def apply(R, v):
    return [sum(R[i][j] * v[j] for j in range(3)) for i in range(3)]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", metavar="DIR")
    ap.add_argument("--out", default="")
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--fps", type=int, default=25)
    ap.add_argument("--size", default="960x720")
    ap.add_argument("--start", type=float, default=0.0)
    ap.add_argument("--end", type=float, default=None)  # None: the end of the run
    a = ap.parse_args(argv[1:])
    rf.directory(a.dir)
    traj = os.path.join(a.dir, "trajectory.csv")
    if not os.path.lexists(traj):
        print(f"animate.py: {traj}: no such file (a run made with --no-log has no trajectory to animate)", file=sys.stderr)
        return 2
    out = a.out
    if not out:  # MP4 where ffmpeg is installed, else a GIF rather than an error
        out = os.path.join(a.dir, "flight.mp4" if shutil.which("ffmpeg") else "flight.gif")
        if not shutil.which("ffmpeg"):
            print("animate.py: no ffmpeg (Debian: apt-get install ffmpeg), so writing a GIF", file=sys.stderr)
    else:
        rf.out_folder(out)
    refusal = safeio.refusal(out, TOOL)  # a previous animation (sealed, unedited) is replaced; nothing else
    if refusal:
        print(f"animate.py: {'--out ' if a.out else ''}{refusal}", file=sys.stderr)
        return 2
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".mp4", ".gif"):
        print(f"animate.py: --out {out}: expected a .mp4 or .gif file", file=sys.stderr)
        return 2
    if not (a.speed > 0 and math.isfinite(a.speed)) or not (0 < a.fps <= 240):
        print(f"animate.py: --speed {a.speed} / --fps {a.fps}: expected a speed > 0 and 1 <= fps <= 240", file=sys.stderr)
        return 2
    m = re.match(r"^(\d+)x(\d+)$", a.size)
    if not m or not (64 <= int(m.group(1)) <= 4096 and 64 <= int(m.group(2)) <= 4096):
        print(f"animate.py: --size {a.size}: expected WxH in pixels, each 64-4096", file=sys.stderr)
        return 2
    if not (math.isfinite(a.start) and (a.end is None or math.isfinite(a.end))):
        print(f"animate.py: --start {a.start} / --end {a.end}: expected finite times in seconds", file=sys.stderr)
        return 2
    if a.start < 0 or (a.end is not None and a.end < 0):
        print(f"animate.py: --start {a.start} / --end {a.end}: expected times >= 0 s (a run starts at 0)", file=sys.stderr)
        return 2
    if ext == ".mp4" and shutil.which("ffmpeg") is None:
        print("animate.py: MP4 needs ffmpeg (Debian: apt-get install ffmpeg); or write a .gif", file=sys.stderr)
        return 3
    d = rf.read_trajectory(traj)
    t = d["t"]
    t1 = t[-1] if a.end is None else min(a.end, t[-1])
    if not t1 > a.start:
        print(f"animate.py: --start {a.start} / --end {a.end}: the window holds no time of a run that ends at {t[-1]} s",
              file=sys.stderr)
        return 2
    frames = int(math.floor((t1 - a.start) * a.fps / a.speed + 1e-9)) + 1
    if frames > MAX_FRAMES:
        print(f"animate.py: {frames} frames ({t1 - a.start:g} s from --start {a.start:g} to --end {t1:g} at --fps {a.fps} "
              f"and --speed {a.speed:g}) is more than the cap of {MAX_FRAMES} frames; nothing was written. Raise --speed, "
              "lower --fps or shorten the window with --start/--end", file=sys.stderr)
        return 2
    times = [a.start + k * a.speed / a.fps for k in range(frames)]
    arm, layout = vehicle_geometry(os.path.join(a.dir, "scenario.yaml"))
    angles = [0, 90, 180, 270] if layout == "plus" else [45, 135, 225, 315]
    arms = [[arm * math.cos(math.radians(q)), arm * math.sin(math.radians(q)), 0.0] for q in angles]
    ring = [[0.35 * arm * math.cos(2 * math.pi * k / 16), 0.35 * arm * math.sin(2 * math.pi * k / 16), 0.0] for k in range(17)]

    w, h = int(m.group(1)), int(m.group(2))
    dpi = 100
    fig = plt.figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    ax = fig.add_subplot(111, projection="3d")
    ax.plot(d["x_ref"], d["y_ref"], d["z_ref"], ":", color="black", lw=1, label="reference")
    pad = 2 * arm
    for key, setter in (("x", ax.set_xlim), ("y", ax.set_ylim), ("z", ax.set_zlim)):
        vals = d[key] + d[key + "_ref"]
        setter(min(vals) - pad, max(vals) + pad)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    trail, = ax.plot([], [], [], color="tab:blue", lw=1.5, label="flown")
    arm_lines = [ax.plot([], [], [], color="tab:gray", lw=2.5)[0] for _ in arms]
    rotor_lines = [ax.plot([], [], [], color="tab:red" if k == 0 else "tab:orange", lw=1.5)[0] for k in range(len(arms))]
    label = ax.text2D(0.02, 0.95, "", transform=ax.transAxes)
    ax.legend(loc="upper right", fontsize=8)
    n = len(t)

    def index_at(time):
        lo, hi = 0, n - 1
        while lo < hi:  # last row with t <= time
            mid = (lo + hi + 1) // 2
            if t[mid] <= time + 1e-9:
                lo = mid
            else:
                hi = mid - 1
        return lo

    def draw(k):
        i = index_at(times[k])
        p = [d["x"][i], d["y"][i], d["z"][i]]
        R = rotation(d["phi"][i], d["theta"][i], d["psi"][i])
        trail.set_data_3d(d["x"][: i + 1], d["y"][: i + 1], d["z"][: i + 1])
        for line, rl, a_b in zip(arm_lines, rotor_lines, arms):
            e = apply(R, a_b)
            line.set_data_3d([p[0], p[0] + e[0]], [p[1], p[1] + e[1]], [p[2], p[2] + e[2]])
            pts = [apply(R, [a_b[0] + r[0], a_b[1] + r[1], 0.0]) for r in ring]
            rl.set_data_3d([p[0] + q[0] for q in pts], [p[1] + q[1] for q in pts], [p[2] + q[2] for q in pts])
        label.set_text(f"t = {t[i]:.2f} s   ({a.speed:g}× real time)")
        return [trail, label] + arm_lines + rotor_lines

    def progress(k, total):
        width = 30
        done = int(width * (k + 1) / total)
        print(f"\r  encoding {out}: [{'#' * done}{'.' * (width - done)}] {k + 1}/{total} frames", end="", file=sys.stderr)

    anim = animation.FuncAnimation(fig, draw, frames=frames, blit=False)
    writer = MarkedFFMpegWriter(fps=a.fps) if ext == ".mp4" else MarkedPillowWriter(fps=a.fps)
    safeio.refuse_unless_owned(out, TOOL)  # again, just before: the frames took a while to set up
    safeio.save_marked(out, lambda tmp: anim.save(tmp, writer=writer, dpi=dpi, progress_callback=progress), TOOL)
    print(file=sys.stderr)
    safeio.say(f"wrote {out}: {frames} frames at {a.fps} fps, {a.speed:g}× real time")
    return 0


if __name__ == "__main__":
    sys.exit(safeio.run_main(main, "animate.py"))
