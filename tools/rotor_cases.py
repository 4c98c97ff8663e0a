#!/usr/bin/env python3
"""Fly the rotor-level case matrix of docs/ROTOR_FLIGHT.md and gather its numbers into one JSON file.

Usage: rotor_cases.py QUADTRACK RESULTS_DIR OUT.json [BEFORE.json]

Cases: scenarios/rotor_{helix,lemniscate,waypoints}.yaml × start errors (reference yaw, yaw error
+0.2, +3.1, −3.1 rad, roll 0.3 rad, pitch 0.3 rad) × layouts (x, plus) × the registered controllers,
on the scenarios' own vehicle and on every preset of `quadtrack presets`, each controller with its
defaults (the H∞ structures' weights by `controller.defaults: auto`: the paper's on the paper's vehicle,
the design's on a preset); and the H∞ structures again with the weights they do not fly by default: on
the paper's vehicle those `quadtrack design --write` chose for each scenario and layout
(RESULTS_DIR/designs/), on a preset the paper's (`--set controller.defaults=paper`). Which of the two a
vehicle flies by default comes from `design --json`'s `flies_by_default`, not from this script.
Every case is one `quadtrack run ... --set ...`; its status and whole-run metrics come from its
metrics.json, and the tracking error after the start transient (RMS and max of ‖ξ − ξ_d‖ over
t ≥ 10 s) from its trajectory.csv, which is then deleted (the logs would take ~1.5 GB). BEFORE.json is the
same file from an earlier build (docs/data/rotor_flight_before.json: commit e1aed03, before the
saturation-aware controllers), whose ok/diverged counts the page shows beside today's. The page is
tools/templates/ROTOR_FLIGHT.md.j2 (tools/render_page.py).
"""
import concurrent.futures
import csv
import json
import math
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import claims  # noqa: E402
from pagedata import write_json_atomic  # noqa: E402

SCENARIOS = ["rotor_helix", "rotor_lemniscate", "rotor_waypoints"]
# (label, euler offset added to the reference's initial yaw, as [phi, theta, psi_offset])
STARTS = [("at the reference yaw", [0, 0, 0.0]), ("yaw +0.2 rad", [0, 0, 0.2]), ("yaw +3.1 rad", [0, 0, 3.1]),
          ("yaw −3.1 rad", [0, 0, -3.1]), ("roll 0.3 rad", [0.3, 0, 0.0]), ("pitch 0.3 rad", [0, 0.3, 0.0])]
LAYOUTS = ["x", "plus"]
SETTLED_AFTER_S = 10.0  # the "after the start transient" window starts here
REFERENCE_YAW = {"rotor_helix": 1.0471975511965976, "rotor_lemniscate": 0.0, "rotor_waypoints": 0.0}


def preset_sets(p):
    """--set arguments that put scenario `p` (a `quadtrack presets --json` entry) under the rotor scenarios:
    its vehicle and rotors, cross inertia 2.5/2/1.5 % of its Ixx, and steps sized to its authority at the
    scenario's +40 % mass: forces 4 % of the weight (z: −7 %), roll/pitch moments 3.5 % of the roll
    authority, yaw 25 % of the yaw authority."""
    v, a = p["vehicle"], p["actuator"]
    weight = 1.4 * v["mass_kg"] * v["gravity_mps2"]
    hover = weight / 4
    margin = min(a["rotor_thrust_max_n"] - hover, hover - a["rotor_thrust_min_n"])
    # From the preset's rotor table: every rotor moves by the margin, its lever about x is |y_i|.
    roll = margin * sum(abs(r["position_m"][1]) for r in a["rotors"])
    yaw = a["drag_to_thrust_m"] * min(weight - 4 * a["rotor_thrust_min_n"], 4 * a["rotor_thrust_max_n"] - weight)
    ixx = v["inertia_kgm2"][0]
    f, r, y = 0.04 * weight, 0.035 * roll, 0.25 * yaw
    steps = [(5, "moment_nm", [0, 0, y]), (10, "force_n", [0, 0, -0.07 * weight]), (15, "moment_nm", [r, 0, 0]),
             (20, "force_n", [f, 0, 0]), (25, "moment_nm", [0, r, 0]), (30, "force_n", [0, f, 0])]
    dist = ", ".join(f"{{type: step, t_s: {t}, {k}: [{x[0]!r}, {x[1]!r}, {x[2]!r}]}}" for t, k, x in steps)
    return ["--set", f"vehicle.preset={p['name']}"] + (["--set", "vehicle.aero.enabled=true"] if p.get("aero") else []) + [
            "--set", f"plant.cross_inertia_kgm2={{xy: {0.025 * ixx!r}, xz: {0.02 * ixx!r}, yz: {0.015 * ixx!r}}}",
            "--set", f"disturbances=[{dist}]"]


def case_sets(sc, layout, preset):
    """The --set arguments of a case's vehicle: its layout and, for a preset, preset_sets. A preset's
    "x" is its own rotor table (every preset is a quad-x, numbered and spinning as its source); "plus"
    the plus shorthand at its arm length."""
    own_table = preset is not None and layout == "x"
    return ([] if own_table else ["--set", f"plant.actuator.layout={layout}"]) + (preset_sets(preset) if preset else [])


def tag(preset):
    """A file-name tag of a vehicle: the preset's name, with __aero for its aerodynamics on."""
    return (preset["name"] + ("__aero" if preset.get("aero") else "")) if preset else "scenario"


def label(preset):
    return (preset["name"] + (", aero on" if preset.get("aero") else "")) if preset else None


def design_path(root, sc, layout, preset):
    return os.path.join(root, "designs", f"{sc}__{layout}__{tag(preset)}.yaml")


def design(args):
    """`quadtrack design` for one scenario, layout and preset: writes the designed scenario, returns its JSON."""
    q, root, sc, layout, preset = args
    path = design_path(root, sc, layout, preset)
    p = subprocess.run([q, "design", f"scenarios/{sc}.yaml", "--json", "--write", path] + case_sets(sc, layout, preset),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"quadtrack design {sc} {layout} {preset and preset['name']}: {p.stderr.strip()}")
    return {"scenario": sc, "layout": layout, "preset": label(preset), "design": json.loads(p.stdout)}


def fly(args):
    """One case; `weights` is "default", "designed" (the file design --write wrote) or "paper"
    (controller.defaults: paper)."""
    q, root, sc, start, euler, layout, ctl, preset, weights = args
    designed = weights == "designed"
    name = (f"{sc}__{layout}__{STARTS.index((start, euler))}__{ctl}" + (f"__{tag(preset)}" if preset else "")
            + ("" if weights == "default" else f"__{weights}"))
    out = os.path.join(root, name)
    yaw = math.remainder(REFERENCE_YAW[sc] + euler[2], 2 * math.pi)  # the initial yaw lies in [-pi, pi]
    e = [euler[0], euler[1], yaw]
    # A designed case flies the scenario `design --write` resolved (its vehicle sets are already in it).
    source = design_path(root, sc, layout, preset) if designed else f"scenarios/{sc}.yaml"
    cmd = ([q, "run", source, "--out", out,
            "--set", f"initial_state.euler_rad=[{e[0]!r},{e[1]!r},{e[2]!r}]",
            "--set", f"controller.type={ctl}"] + ([] if designed else case_sets(sc, layout, preset))
           + (["--set", "controller.defaults=paper"] if weights == "paper" else []))
    p = subprocess.run(cmd, capture_output=True, text=True)
    base = {"scenario": sc, "start": start, "layout": layout, "controller": ctl,
            "preset": label(preset), "weights": weights}
    try:
        with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
            m = json.load(f)
    except OSError:
        return dict(base, status="error", reason=(p.stderr or p.stdout).strip()[:200], rmse_position_m=None,
                    settled_rms_m=None, settled_max_m=None)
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
    return dict(base, status=m["status"], reason=m.get("status_reason", ""), rmse_position_m=pos,
                outcome=claims.run_outcome(m),
                # True, False, or None when the run left no window after its last disturbance to tell
                settled=(None if ok and m["settled"]["window_s"][1] <= m["settled"]["window_s"][0]
                         else bool(ok and m["settled"]["settled"])),
                settled_rms_m=(sq / n) ** 0.5 if ok and n else None, settled_max_m=worst if ok and n else None,
                saturated_fraction=m.get("saturated_fraction"))


def summarise(cases, ctls):
    """Per controller over `cases`, by outcome (docs/conventions.md, "Outcomes"): how many settled, ended
    ok with settling not observed, ended ok bounded but not settled, or failed; the median and worst RMS
    after SETTLED_AFTER_S over the settled ones only (a count or a spread is over the runs that settled);
    and the first case that did not settle."""
    out = {}
    for c in ctls:
        mine = [k for k in cases if k["controller"] == c]
        ok = [k for k in mine if k["status"] == "ok"]
        settled = [k for k in ok if k.get("settled") is True]
        unobserved = [k for k in ok if k.get("settled") is None]
        failed = [k for k in mine if k["status"] != "ok"]
        not_settled = [k for k in mine if k not in settled and k not in unobserved]
        rms = [k["settled_rms_m"] for k in settled if k["settled_rms_m"] is not None]
        first = not_settled[0] if not_settled else None
        out[c] = {"ok": len(ok), "settled": len(settled), "not_observed": len(unobserved), "failed": len(failed),
                  "total": len(mine), "not_settled": len(ok) - len(settled) - len(unobserved),
                  "worst_settled_rms_m": max(rms, default=None),
                  "median_settled_rms_m": statistics.median(rms) if rms else None,
                  "first_failure": (f"{first['scenario']}, {first['start']}, {first['layout']}: "
                                    f"{first['outcome'] if 'outcome' in first else first['status']}"
                                    f"{' (' + first['reason'] + ')' if first.get('reason') else ''}") if first else ""}
    return out


def beside_rotorpy(q, root):
    """scenarios/rotorpy_helix.yaml flown here with aerodynamics off and on, beside RotorPy's flights of it
    (docs/data/rotorpy_tracking.json, made by python/examples/rotorpy_loop.py with RotorPy on the path)."""
    with open("docs/data/rotorpy_tracking.json", encoding="utf-8") as f:
        stored = json.load(f)
    rows = []
    for r in stored["rows"]:
        out = os.path.join(root, "rotorpy_helix__aero" if r["aero"] else "rotorpy_helix")
        subprocess.run([q, "run", "scenarios/rotorpy_helix.yaml", "--out", out, "--no-figures",
                        "--set", f"vehicle.aero.enabled={'true' if r['aero'] else 'false'}"], check=True, capture_output=True)
        with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
            m = json.load(f)
        os.remove(os.path.join(out, "trajectory.csv"))
        rows.append({"aero": r["aero"], "quadtrack": {"status": m["status"], "ise": {k: m["ise"][k] for k in "xyz"}},
                     "rotorpy": r["rotorpy"], "quadtrack_when_stored": r["quadtrack"]})
    return {"commit": stored["rotorpy_commit"], "command": stored["command"], "rows": rows}


def counts(cs):
    """Per controller and scenario: how many cases settled, ended ok with settling not observed (or, for
    the stored cases of a commit before `settled`, unknown), ended ok bounded but not settled, or failed."""
    table = {}
    for c in cs:
        t = table.setdefault(c["controller"], {}).setdefault(
            c["scenario"], {"ok": 0, "not_ok": 0, "settled": 0, "not_observed": 0, "not_settled": 0})
        ok = c["status"] == "ok"
        t["ok" if ok else "not_ok"] += 1
        verdict = c.get("settled")  # absent in cases stored before `settled`: unknown, as not observed
        t["settled"] += ok and verdict is True
        t["not_observed"] += ok and verdict is None
        t["not_settled"] += ok and verdict is False
    return table


def main(argv):
    if len(argv) not in (4, 5):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    q, root, out = argv[1:4]
    registry = json.loads(subprocess.run([q, "controllers", "--json"], check=True, capture_output=True, text=True).stdout)
    # Each control law once: a build of another's law in other arithmetic (the float32 core) is not a case.
    laws = [c for c in registry if not c.get("implements")]
    ctls = [c["name"] for c in laws]
    designable = [c["name"] for c in laws if c["has_design"]]
    presets = json.loads(subprocess.run([q, "presets", "--json"], check=True, capture_output=True, text=True).stdout)
    # None: the scenarios as written (the paper's vehicle); then every preset, and again with its source's
    # aerodynamics on where it has any (vehicle.aero).
    def has_aero(p):
        ae = p["vehicle"]["aero"]
        return any((any(v) if isinstance(v, list) else v) for k, v in ae.items() if k != "enabled")
    vehicles = [None] + presets + [dict(p, aero=True) for p in presets if has_aero(p)]
    os.makedirs(os.path.join(root, "designs"), exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as ex:
        designs = list(ex.map(design, [(q, root, sc, lay, v) for v in vehicles for sc in SCENARIOS for lay in LAYOUTS]))
        # Per vehicle, whether its scenarios fly the design by default (every scenario and layout alike).
        by_default = {}
        for d in designs:
            by_default.setdefault(d["preset"], set()).add(bool(d["design"].get("flies_by_default")))
        if any(len(s) != 1 for s in by_default.values()):
            raise RuntimeError(f"the scenarios of a vehicle differ in their default weights: {by_default}")
        other = {name: ("paper" if s == {True} else "designed") for name, s in by_default.items()}
        jobs = [(q, root, sc, s, e, lay, c, v, "default") for v in vehicles for sc in SCENARIOS
                for s, e in STARTS for lay in LAYOUTS for c in ctls]
        jobs += [(q, root, sc, s, e, lay, c, v, other[label(v)]) for v in vehicles for sc in SCENARIOS
                 for s, e in STARTS for lay in LAYOUTS for c in designable]
        flown = list(ex.map(fly, jobs))
    cases = [k for k in flown if k["preset"] is None and k["weights"] == "default"]
    vehicle_rows = []
    for v in vehicles:
        name = label(v)
        mine = [k for k in flown if k["preset"] == name]
        # The three scenarios share vehicle and actuator, so their designs agree; the table shows the helix's.
        table = {lay: next(d["design"] for d in designs if d["preset"] == name and d["layout"] == lay
                           and d["scenario"] == SCENARIOS[0]) for lay in LAYOUTS}
        for d in designs:
            if d["preset"] == name and d["design"]["channels"] != table[d["layout"]]["channels"]:
                raise RuntimeError(f"{name}: the design of {d['scenario']} differs from {SCENARIOS[0]}'s")
        default = summarise([k for k in mine if k["weights"] == "default"], ctls)
        flown_other = summarise([k for k in mine if k["weights"] == other[name]], designable)
        # The weights a vehicle flies by default are the default cases themselves, not flown twice.
        as_default = {c: default[c] for c in designable}
        vehicle_rows.append({"name": name or "scenarios as written", "source": v["source"] if v and not v.get("aero") else "",
                             "aero": bool(v and v.get("aero")), "preset": v["name"] if v else None,
                             "default_weights": "designed" if other[name] == "paper" else "paper",
                             "default": default,
                             "paper": flown_other if other[name] == "paper" else as_default,
                             "designed": flown_other if other[name] == "designed" else as_default,
                             "design": table})
    before = None
    if len(argv) == 5:
        with open(argv[4], encoding="utf-8") as f:
            before = counts(json.load(f)["cases"])
    data = {"rotorpy": beside_rotorpy(q, root), "presets": presets, "scenarios": SCENARIOS, "starts": [s for s, _ in STARTS], "layouts": LAYOUTS, "controllers": ctls,
            "designable": designable, "settled_after_s": SETTLED_AFTER_S, "cases": cases, "counts": counts(cases),
            "counts_before": before, "vehicles": vehicle_rows,
            "other_weights_cases": [k for k in flown if k["weights"] != "default"]}
    write_json_atomic(out, data)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
