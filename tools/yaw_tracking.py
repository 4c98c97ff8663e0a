#!/usr/bin/env python3
"""Fast yaw: the paper's controller beside geometric_se3 on RotorPy's kind of trajectories (docs/YAW_TRACKING.md).

Usage: yaw_tracking.py QUADTRACK RESULTS_DIR OUT.json FIGURE.png

Each trajectory (scenarios/rotorpy_yaw_circle.yaml, scenarios/rotorpy_minsnap.yaml, scenarios/rotorpy_minsnap_yaw.yaml;
and two that are not RotorPy's: the same waypoints with the circle's yaw swing set on top, and through quadtrack's
minimum-jerk spline) is first given `quadtrack design --write`'s scenario (RESULTS_DIR/<name>_designed.yaml:
the inner loop's weights for the hummingbird, and the outer loop's recommended settings for a vehicle that is
not the paper's). Then, with aerodynamics off and on (--set vehicle.aero.enabled=...), one `quadtrack run` each of:
the designed scenario as written (attitude_update: inner_feedforward, reference_thrust: tilted,
drag_feedforward: true); the same with the paper's outer loop (attitude_update: mpc, reference_thrust: hover, no drag
feedforward); with attitude_update: inner; that with the feedforward lead of docs/CONSTRAINED_MPC.md
(2/prefilter_bandwidth + dt/2 = 0.25 s); with attitude_update: inner_feedforward; that with reference_thrust: tilted
(each of these without the drag feedforward); geometric_se3 and cascade_pid on the scenario file (their own defaults),
and geometric_se3 with its drag_feedforward: true.
The score is the position RMSE over the scenarios' metrics window (t >= 2 s), from each run's metrics.json.
The mechanism table flies the designed yaw circle (aerodynamics off) with one switch at a time
(MECHANISM). The figure shows the circle's xy paths and the position error over time.
The page is tools/templates/YAW_TRACKING.md.j2 (tools/render_page.py).
"""
import csv
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import claims  # noqa: E402
import safeio  # noqa: E402
from pagedata import write_json_atomic  # noqa: E402
import figstyle  # noqa: E402

SWING = ["reference.yaw_swing_rad=1.2566370614359172", "reference.yaw_swing_rate_radps=2.5"]
# (key, label, scenario file, extra --set on every run of it, one of RotorPy's trajectories?). The target counts
# RotorPy's; the other two rows are harder variants of ours, shown with their own verdicts.
TRAJECTORIES = [
    ("yaw_circle", "circle, yaw ±72° at 2.5 rad/s", "scenarios/rotorpy_yaw_circle.yaml", [], True),
    ("minsnap", "MinSnap, yaw 0", "scenarios/rotorpy_minsnap.yaml", [], True),
    ("minsnap_yaw", "MinSnap, yaw 0, ±72°, 0 at the waypoints", "scenarios/rotorpy_minsnap_yaw.yaml", [], True),
    ("minsnap_swing", "rotorpy_minsnap's waypoints with the circle's yaw ±72° at 2.5 rad/s (not RotorPy's)", "scenarios/rotorpy_minsnap.yaml", SWING, False),
    ("minjerk", "rotorpy_minsnap's waypoints through the minimum-jerk spline, yaw 0 (not RotorPy's)", "scenarios/rotorpy_minsnap.yaml",
     ["reference.spline=minimum_jerk"], False),
]
# (key, label, on the designed scenario?, extra --set). The designed file has the outer loop's recommended settings
# (attitude_update: inner_feedforward, reference_thrust: tilted, drag_feedforward: true); each other column of the
# paper's controller sets all three, so that it is the designed weights under that outer loop.
PAPERS = ["controller.outer.reference_thrust=hover", "controller.outer.drag_feedforward=false"]
CONTROLLERS = [
    ("paper", "underactuated_hinf, as `design --write` leaves it", True, []),
    ("paper_mpc", "underactuated_hinf, designed, the paper's outer loop (attitude_update: mpc)", True,
     ["controller.outer.attitude_update=mpc"] + PAPERS),
    ("paper_inner", "underactuated_hinf, designed, attitude_update: inner", True,
     ["controller.outer.attitude_update=inner"] + PAPERS),
    ("paper_inner_drag", "underactuated_hinf, designed, inner, drag_feedforward: true", True,
     ["controller.outer.attitude_update=inner", "controller.outer.reference_thrust=hover", "controller.outer.drag_feedforward=true"]),
    ("paper_lead", "underactuated_hinf, designed, inner, feedforward_lead_s: 0.25", True,
     ["controller.outer.attitude_update=inner", "controller.outer.feedforward_lead_s=0.25"] + PAPERS),
    ("paper_ff", "underactuated_hinf, designed, attitude_update: inner_feedforward", True,
     ["controller.outer.attitude_update=inner_feedforward"] + PAPERS),
    ("paper_ff_tilted", "underactuated_hinf, designed, inner_feedforward, reference_thrust: tilted", True,
     ["controller.outer.attitude_update=inner_feedforward", "controller.outer.reference_thrust=tilted",
      "controller.outer.drag_feedforward=false"]),
    ("se3", "geometric_se3", False, ["controller.type=geometric_se3"]),
    ("se3_drag", "geometric_se3, drag_feedforward: true", False,
     ["controller.type=geometric_se3", "controller.geometric_se3.drag_feedforward=true"]),
    ("pid", "cascade_pid", False, ["controller.type=cascade_pid"]),
]
# The hypotheses of docs/YAW_TRACKING.md, "Why": the designed yaw circle, aerodynamics off, one switch each.
MECHANISM = [
    ("H0", "the paper's cascade: eq. 34 at the MPC step, φ_d, θ_d held and prefiltered", ["controller.outer.attitude_update=mpc"]),
    ("H0, no swing", "the same, yaw held at 0 (no yaw motion)", ["controller.outer.attitude_update=mpc", "reference.yaw_swing_rad=0"]),
    ("H1", "no prefilter: the MPC's staircase φ_d, θ_d (held, zero rate)", ["controller.outer.attitude_update=mpc", "controller.outer.prefilter=false"]),
    ("H2", "eq. 34 at every inner step with the present yaw, u held (no prefilter)", ["controller.outer.attitude_update=inner", "controller.outer.prefilter=false"]),
    ("H3", "eq. 34 at every inner step, u prefiltered (attitude_update: inner)", ["controller.outer.attitude_update=inner"]),
    ("H3, no swing", "the same, yaw held at 0", ["controller.outer.attitude_update=inner", "reference.yaw_swing_rad=0"]),
    ("H4", "H0 with the MPC at 50 Hz (Δt = 0.02 s, N2 = 30, Nu = 15: the same 0.6 s horizon)",
     ["controller.outer.attitude_update=mpc", "controller.outer.dt_s=0.02", "controller.outer.horizon_N2=30", "controller.outer.control_horizon_Nu=15"]),
    ("H5", "H0 with the feedforward lead 0.25 s", ["controller.outer.attitude_update=mpc", "controller.outer.feedforward_lead_s=0.25"]),
    ("H6", "H3 with the feedforward lead 0.25 s", ["controller.outer.attitude_update=inner", "controller.outer.feedforward_lead_s=0.25"]),
    ("H7", "eq. 34 at every inner step, eq. 35's feedforward from the present setpoint, only the MPC's correction prefiltered (attitude_update: inner_feedforward)",
     ["controller.outer.attitude_update=inner_feedforward"]),
]


# Every case flies the paper's U1d and no drag feedforward (the designed file's recommended tilted and
# drag_feedforward are the other columns' subject): the switches are the attitude update's.
MECHANISM = [(name, what, sets + PAPERS) for name, what, sets in MECHANISM]


def read_columns(path, names):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {n: [float(r[n]) for r in rows] for n in names}


def run(qt, scenario, run_dir, sets, log=False):
    cmd = [qt, "run", scenario, "--out", run_dir, "--no-figures"] + ([] if log else ["--no-log"])
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    m = json.load(open(os.path.join(run_dir, "metrics.json")))
    return {"status": m["status"], "outcome": claims.run_outcome(m),
            "rmse_position_mm": 1000 * math.sqrt(sum(m["rmse"][c] ** 2 for c in ("x", "y", "z"))),
            "rmse_attitude_rad": {c: m["rmse"][c] for c in ("phi", "theta", "psi")},
            "window_s": [m["t_start_s"], m["t_end_s"]] if "t_start_s" in m else None,
            "command": " ".join(["quadtrack", "run", os.path.relpath(scenario) if not scenario.startswith("scenarios/") else scenario]
                                + [a for s in sets for a in ("--set", s)])}


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__.strip().splitlines()[2])
    qt, out_dir, out_json, figure = argv[1:5]
    safeio.refuse_unless_owned(figure, "yaw_tracking.py", "choose another FIGURE.png, or move it away yourself")
    data = {"trajectories": [], "mechanism": [], "designed_settings": {}}
    designed = {}
    for key, label, scenario, extra, rotorpy in TRAJECTORIES:
        path = os.path.join(out_dir, f"{key}_designed.yaml")
        if scenario not in designed:
            subprocess.run([qt, "design", scenario, "--write", path], check=True, stdout=subprocess.DEVNULL)
            designed[scenario] = path
        path = designed[scenario]
        rows = []
        for aero in (False, True):
            row = {"aero": aero, "runs": {}}
            for ckey, clabel, on_designed, csets in CONTROLLERS:
                sets = extra + csets + [f"vehicle.aero.enabled={'true' if aero else 'false'}"]
                r = run(qt, path if on_designed else scenario, os.path.join(out_dir, f"{key}_{'aero' if aero else 'noaero'}_{ckey}"), sets)
                if on_designed:  # the command a reader repeats: design, then run the designed file
                    r["command"] = f"quadtrack design {scenario} --write designed.yaml && " + r["command"].replace(
                        os.path.relpath(path), "designed.yaml")
                row["runs"][ckey] = r
            row["paper_vs_se3"] = claims.within(row["runs"]["paper"]["rmse_position_mm"], row["runs"]["se3"]["rmse_position_mm"])
            row["paper_met"] = row["runs"]["paper"]["rmse_position_mm"] <= row["runs"]["se3"]["rmse_position_mm"]
            # Against geometric_se3 with the same drag feedforward as the designed file's.
            paper, se3_drag = row["runs"]["paper"]["rmse_position_mm"], row["runs"]["se3_drag"]["rmse_position_mm"]
            row["paper_vs_se3_drag"], row["paper_met_drag"] = claims.within(paper, se3_drag), paper <= se3_drag
            rows.append(row)
        data["trajectories"].append({"key": key, "label": label, "scenario": scenario, "extra": extra, "rotorpy": rotorpy, "rows": rows})
    data["controllers"] = [{"key": k, "label": lab} for k, lab, _, _ in CONTROLLERS]
    ours = [t for t in data["trajectories"] if t["rotorpy"]]
    data["verdict"] = claims.all_met(r["paper_met"] for t in ours for r in t["rows"])
    data["verdict_se3_drag"] = claims.all_met(r["paper_met_drag"] for t in ours for r in t["rows"])
    data["verdict_every_row"] = claims.all_met(r["paper_met"] for t in data["trajectories"] for r in t["rows"])
    # With aerodynamics off the nominal model has no drag: the drag columns are the runs without it, to the bit.
    data["drag_off_identical"] = all(row["runs"]["paper"]["rmse_position_mm"] == row["runs"]["paper_ff_tilted"]["rmse_position_mm"]
                                     and row["runs"]["se3_drag"]["rmse_position_mm"] == row["runs"]["se3"]["rmse_position_mm"]
                                     for t in data["trajectories"] for row in t["rows"] if not row["aero"])
    # The drag feedforward on each controller, per trajectory and aerodynamics.
    data["drag"] = [{"label": t["label"], "aero": row["aero"], **{k: row["runs"][k]["rmse_position_mm"] for k in
                     ("paper_ff_tilted", "paper", "se3", "se3_drag")}, "vs_se3": row["paper_vs_se3"],
                     "vs_se3_drag": row["paper_vs_se3_drag"]} for t in data["trajectories"] for row in t["rows"]]
    with open(designed["scenarios/rotorpy_yaw_circle.yaml"], encoding="utf-8") as f:
        text = f.read()
    # What the designed file says of the outer loop's three recommended keys (read from the file written).
    # (`design --write` writes each key of controller.outer on a line of its own, "    key: value".)
    data["designed_settings"] = {k: (lambda m: m.group(1) if m else None)(re.search(r"^    %s: (\S+)$" % k, text, re.M))
                                 for k in ("attitude_update", "reference_thrust", "drag_feedforward")}

    circle = designed["scenarios/rotorpy_yaw_circle.yaml"]
    for name, what, sets in MECHANISM:
        r = run(qt, circle, os.path.join(out_dir, "mechanism_" + name.replace(" ", "_").replace(",", "")), sets)
        r["command"] = r["command"].replace(os.path.relpath(circle), "designed.yaml")
        data["mechanism"].append({"name": name, "what": what, **r})

    by = {m["name"]: m["rmse_position_mm"] for m in data["mechanism"]}
    # What the yaw swing costs each update: its RMSE over the same run without the swing.
    data["swing_cost"] = {"mpc": by["H0"] / by["H0, no swing"], "inner": by["H3"] / by["H3, no swing"]}
    data["ff_vs_inner"] = by["H7"] / by["H3"]
    circle_aero = data["trajectories"][0]["rows"][1]["runs"]  # the circle, aerodynamics on
    data["ff_circle_aero"] = {"ff": circle_aero["paper_ff"]["rmse_position_mm"], "inner": circle_aero["paper_inner"]["rmse_position_mm"],
                              "drag": circle_aero["paper"]["rmse_position_mm"]}
    # The reference's thrust: inner_feedforward with the paper's U1d and with the tilted one, per trajectory and aerodynamics.
    data["tilted"] = [{"label": t["label"], "aero": row["aero"], "hover": row["runs"]["paper_ff"]["rmse_position_mm"],
                       "tilted": row["runs"]["paper_ff_tilted"]["rmse_position_mm"], "se3": row["runs"]["se3"]["rmse_position_mm"]}
                      for t in data["trajectories"] for row in t["rows"]]
    # geometric_se3 on the same circle without the swing, beside H0 without it.
    se3_no_swing = run(qt, "scenarios/rotorpy_yaw_circle.yaml", os.path.join(out_dir, "mechanism_se3_no_swing"),
                       ["controller.type=geometric_se3", "reference.yaw_swing_rad=0", "vehicle.aero.enabled=false"])
    data["no_swing"] = {"h0_mm": by["H0, no swing"], "se3_mm": se3_no_swing["rmse_position_mm"],
                        "ratio": by["H0, no swing"] / se3_no_swing["rmse_position_mm"], "se3_command": se3_no_swing["command"]}
    att = {m["name"]: m["rmse_attitude_rad"] for m in data["mechanism"]}
    data["inner_tracking_max_rad"] = max(att[h][c] for h in ("H0", "H3") for c in ("phi", "theta"))
    data["yaw_error_rad"] = {"H0": att["H0"]["psi"], "H3": att["H3"]["psi"]}
    data["lead_circle_aero"] = {"lead": circle_aero["paper_lead"]["rmse_position_mm"], "inner": circle_aero["paper_inner"]["rmse_position_mm"]}
    data["outside"] = {"trajectories": sum(1 for t in data["trajectories"] if not t["rotorpy"]),
                       "rows": sum(len(t["rows"]) for t in data["trajectories"] if not t["rotorpy"])}

    # What the rows that are not met show (aerodynamics off). First the two splines through rotorpy_minsnap's
    # waypoints: the designed run and geometric_se3's, logged, split at the instant the reference stops (the
    # last sample at which it still moves), with the attitude errors against each controller's own references
    # and the largest pitch/roll error in the 0.3 s after the stop.
    by_key = {t[0]: t for t in TRAJECTORIES}
    data["remains"] = []
    for key in ("minjerk", "minsnap"):
        _, label, scenario, extra, _ = by_key[key]
        row = {"key": key, "label": label}
        for who, path, sets in (("paper", designed[scenario], []), ("se3", scenario, ["controller.type=geometric_se3"])):
            d = os.path.join(out_dir, f"remains_{key}_{who}")
            r = run(qt, path, d, extra + sets + ["vehicle.aero.enabled=false"], log=True)
            tr = read_columns(os.path.join(d, "trajectory.csv"), ["t", "x", "y", "z", "x_ref", "y_ref", "z_ref",
                                                                   "phi", "theta", "phi_ref", "theta_ref"])
            final = [tr[c][-1] for c in ("x_ref", "y_ref", "z_ref")]
            stop = max(t for k, t in enumerate(tr["t"]) if any(abs(tr[c][k] - f) > 1e-9 for c, f in zip(("x_ref", "y_ref", "z_ref"), final)))
            def window(a, b):
                e = [(tr["x"][k] - tr["x_ref"][k]) ** 2 + (tr["y"][k] - tr["y_ref"][k]) ** 2 + (tr["z"][k] - tr["z_ref"][k]) ** 2
                     for k, t in enumerate(tr["t"]) if a <= t < b]
                return 1000 * math.sqrt(sum(e) / len(e))
            t0, t1 = r["window_s"] if r["window_s"] else (2.0, tr["t"][-1])
            peak = max(max(abs(tr["phi"][k] - tr["phi_ref"][k]), abs(tr["theta"][k] - tr["theta_ref"][k]))
                       for k, t in enumerate(tr["t"]) if stop <= t <= stop + 0.3)
            row[who] = {"moving_mm": window(t0, stop), "stopped_mm": window(stop, t1 + 1e-9), "all_mm": r["rmse_position_mm"],
                        "attitude_rad": r["rmse_attitude_rad"], "peak_after_stop_rad": peak}
            row["stop_s"], row["window_start_s"] = stop, t0
            # The reference's jerk just before it stops: third differences of the logged reference.
            k = tr["t"].index(stop)
            dt = tr["t"][1] - tr["t"][0]
            acc = lambda j: [(tr[c][j + 1] - 2 * tr[c][j] + tr[c][j - 1]) / dt ** 2 for c in ("x_ref", "y_ref", "z_ref")]
            row["jerk_before_stop_mps3"] = math.sqrt(sum(((a1 - a0) / dt) ** 2 for a0, a1 in zip(acc(k - 3), acc(k - 2))))
        row["after_stop_ratio"] = row["paper"]["stopped_mm"] / row["se3"]["stopped_mm"]
        data["remains"].append(row)

    # Then the circle's yaw swing on those waypoints: it starts at its full rate A·ω_ψ with the vehicle at
    # rest. The same runs from the initial yaw rate A·ω_ψ (the swing's own at t = 0), and the designed
    # file with the yaw's ω_u divided by 2 and by 4 (its pole b = 1/(I ω_u²) four and sixteen times faster),
    # each with what `design` says a step from the yaw envelope then demands of the yaw authority.
    _, label, scenario, extra, _ = by_key["minsnap_swing"]
    swing_rate = float(extra[0].split("=")[1]) * float(extra[1].split("=")[1])
    start = [f"initial_state.euler_rate_radps=[0, 0, {swing_rate!r}]", "vehicle.aero.enabled=false"]
    swing_row = next(t for t in data["trajectories"] if t["key"] == "minsnap_swing")["rows"][0]
    design_json = lambda path, sets: json.loads(subprocess.run(
        [qt, "design", path, "--json"] + [a for x in sets for a in ("--set", x)], check=True, capture_output=True, text=True).stdout)
    channels = design_json(designed[scenario], [])["channels"]
    psi = channels["psi"]
    omega_u = [channels[c]["input"]["weights"]["omega_u"] for c in ("z", "phi", "theta", "psi")]  # the file's own
    swing = {"label": label, "rate_radps": swing_rate,
             "paper": swing_row["runs"]["paper"], "se3": swing_row["runs"]["se3"],
             "yaw_poles_radps": [p[0] for p in psi["input"]["poles"]], "yaw_b_radps": 1.0 / (psi["inertia"] * omega_u[3] ** 2),
             "yaw_margin": psi["input"]["margin"],
             "yaw_envelope_rad": psi["envelope"]}
    for who, path, sets in (("paper_start", designed[scenario], []), ("se3_start", scenario, ["controller.type=geometric_se3"])):
        swing[who] = run(qt, path, os.path.join(out_dir, f"swing_{who}"), extra + sets + start)
    swing["start_vs_se3"] = claims.within(swing["paper_start"]["rmse_position_mm"], swing["se3_start"]["rmse_position_mm"])
    swing["probes"] = []
    for div in (2, 4):
        sets = ["controller.inner.channel_weights.omega_u=[%s]" % ", ".join(repr(w) for w in omega_u[:3] + [omega_u[3] / div])]
        r = run(qt, designed[scenario], os.path.join(out_dir, f"swing_omega_u_{div}"), extra + sets + ["vehicle.aero.enabled=false"])
        probe = design_json(designed[scenario], sets)["channels"]["psi"]["input"]
        swing["probes"].append({"divisor": div, "omega_u": omega_u[3] / div, "b_radps": 1.0 / (psi["inertia"] * (omega_u[3] / div) ** 2),
                                "margin": probe["margin"], "run": r, "vs_se3": claims.within(r["rmse_position_mm"], swing["se3"]["rmse_position_mm"])})
    data["swing"] = swing

    # The figure: the designed circle, aerodynamics off, with the paper's attitude update, inner, inner_feedforward, and geometric_se3.
    traces = []
    for k, (label, scen, sets) in enumerate((
            ("underactuated_hinf, attitude_update: mpc (the paper's)", circle, ["controller.outer.attitude_update=mpc"] + PAPERS),
            ("underactuated_hinf, attitude_update: inner", circle, ["controller.outer.attitude_update=inner"] + PAPERS),
            ("underactuated_hinf, attitude_update: inner_feedforward", circle, ["controller.outer.attitude_update=inner_feedforward"] + PAPERS),
            ("geometric_se3", "scenarios/rotorpy_yaw_circle.yaml", ["controller.type=geometric_se3"]))):
        d = os.path.join(out_dir, f"figure{k}")
        run(qt, scen, d, sets, log=True)
        traces.append((label, read_columns(os.path.join(d, "trajectory.csv"), ["t", "x", "y", "z", "x_ref", "y_ref", "z_ref", "psi", "psi_ref"])))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
    tr = traces[0][1]
    ax1.plot(tr["x_ref"], tr["y_ref"], "k--", lw=1, label="reference")
    for k, (label, tr) in enumerate(traces):
        err = [1000 * math.sqrt((x - xr) ** 2 + (y - yr) ** 2 + (z - zr) ** 2)
               for x, y, z, xr, yr, zr in zip(tr["x"], tr["y"], tr["z"], tr["x_ref"], tr["y_ref"], tr["z_ref"])]
        ax1.plot(tr["x"], tr["y"], color=figstyle.COLORS[k], lw=1.1, label=label)
        ax2.plot(tr["t"], err, color=figstyle.COLORS[k], lw=1.1, label=label)
    ax2.axvline(2.0, color="k", ls=":", lw=1)
    ax1.set_xlabel("x [m]"), ax1.set_ylabel("y [m]"), ax1.set_aspect("equal")
    ax2.set_xlabel("t [s]"), ax2.set_ylabel("position error [mm]"), ax2.set_yscale("log")
    figstyle.legend_above(fig, [ax1, ax2], title="rotorpy_yaw_circle (hummingbird, aerodynamics off, designed weights)", ncol=2)
    safeio.savefig(fig, figure)
    write_json_atomic(out_json, data)


if __name__ == "__main__":
    sys.exit(safeio.run_main(main, "yaw_tracking.py"))
