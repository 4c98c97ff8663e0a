#!/usr/bin/env python3
"""Fly the rotor-level case matrix of docs/ROTOR_FLIGHT.md and gather its numbers into one JSON file.

Usage: rotor_cases.py QUADTRACK RESULTS_DIR OUT.json [BEFORE.json]

Cases: scenarios/rotor_{helix,lemniscate,waypoints}.yaml × start errors (reference yaw, yaw error
+0.2, +3.1, −3.1 rad, roll 0.3 rad, pitch 0.3 rad) × layouts (x, plus) × the registered controllers.
Every case is one `quadtrack run ... --set ...`; its status and whole-run metrics come from its
metrics.json, and the tracking error after the start transient (RMS and max of ‖ξ − ξ_d‖ over
t ≥ 10 s) from its trajectory.csv, which is then deleted (144 logs would take ~200 MB). BEFORE.json is the
same file from an earlier build (docs/data/rotor_flight_before.json: commit e1aed03, before the
saturation-aware controllers), whose ok/diverged counts the page shows beside today's. The page is
tools/templates/ROTOR_FLIGHT.md.j2 (tools/render_page.py).
"""
import concurrent.futures
import csv
import json
import math
import os
import subprocess
import sys

SCENARIOS = ["rotor_helix", "rotor_lemniscate", "rotor_waypoints"]
# (label, euler offset added to the reference's initial yaw, as [phi, theta, psi_offset])
STARTS = [("at the reference yaw", [0, 0, 0.0]), ("yaw +0.2 rad", [0, 0, 0.2]), ("yaw +3.1 rad", [0, 0, 3.1]),
          ("yaw −3.1 rad", [0, 0, -3.1]), ("roll 0.3 rad", [0.3, 0, 0.0]), ("pitch 0.3 rad", [0, 0.3, 0.0])]
LAYOUTS = ["x", "plus"]
SETTLED_AFTER_S = 10.0  # the "after the start transient" window starts here
REFERENCE_YAW = {"rotor_helix": 1.0471975511965976, "rotor_lemniscate": 0.0, "rotor_waypoints": 0.0}


def fly(args):
    q, root, sc, start, euler, layout, ctl = args
    name = f"{sc}__{layout}__{STARTS.index((start, euler))}__{ctl}"
    out = os.path.join(root, name)
    yaw = math.remainder(REFERENCE_YAW[sc] + euler[2], 2 * math.pi)  # the initial yaw lies in [-pi, pi]
    e = [euler[0], euler[1], yaw]
    cmd = [q, "run", f"scenarios/{sc}.yaml", "--out", out,
           "--set", f"plant.actuator.layout={layout}",
           "--set", f"initial_state.euler_rad=[{e[0]!r},{e[1]!r},{e[2]!r}]",
           "--set", f"controller.type={ctl}"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    try:
        with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
            m = json.load(f)
    except OSError:
        return {"scenario": sc, "start": start, "layout": layout, "controller": ctl, "status": "error",
                "reason": (p.stderr or p.stdout).strip()[:200], "rmse_position_m": None}
    rmse = m["rmse"]
    ok = m["status"] == "ok"
    pos = (rmse["x"] ** 2 + rmse["y"] ** 2 + rmse["z"] ** 2) ** 0.5 if ok else None
    sq, worst, n = 0.0, 0.0, 0
    log = os.path.join(out, "trajectory.csv")
    with open(log, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            if float(row["t"]) < SETTLED_AFTER_S:
                continue
            e2 = sum((float(row[k]) - float(row[k + "_ref"])) ** 2 for k in ("x", "y", "z"))
            sq, worst, n = sq + e2, max(worst, e2 ** 0.5), n + 1
    os.remove(log)
    return {"scenario": sc, "start": start, "layout": layout, "controller": ctl, "status": m["status"],
            "reason": m.get("status_reason", ""), "rmse_position_m": pos,
            "settled_rms_m": (sq / n) ** 0.5 if ok and n else None, "settled_max_m": worst if ok and n else None,
            "saturated_fraction": m.get("saturated_fraction")}


def main(argv):
    if len(argv) not in (4, 5):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    q, root, out = argv[1:4]
    ctls = [c["name"] for c in json.loads(subprocess.run([q, "controllers", "--json"], check=True,
                                                         capture_output=True, text=True).stdout)]
    jobs = [(q, root, sc, s, e, lay, c) for sc in SCENARIOS for s, e in STARTS for lay in LAYOUTS for c in ctls]
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        cases = list(ex.map(fly, jobs))
    def counts(cs):
        table = {}
        for c in cs:
            t = table.setdefault(c["controller"], {}).setdefault(c["scenario"], {"ok": 0, "not_ok": 0})
            t["ok" if c["status"] == "ok" else "not_ok"] += 1
        return table

    before = None
    if len(argv) == 5:
        with open(argv[4], encoding="utf-8") as f:
            before = counts(json.load(f)["cases"])
    data = {"scenarios": SCENARIOS, "starts": [s for s, _ in STARTS], "layouts": LAYOUTS, "controllers": ctls,
            "settled_after_s": SETTLED_AFTER_S, "cases": cases, "counts": counts(cases), "counts_before": before}
    with open(out + ".tmp", "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2)
        f.write("\n")
    os.replace(out + ".tmp", out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
