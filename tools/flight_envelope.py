#!/usr/bin/env python3
"""The flight-envelope map of the outer loop (docs/CONSTRAINED_MPC.md, "Where each mode flies").

Usage: flight_envelope.py QUADTRACK RESULTS_DIR OUT.json FIGURE.png

Circles of every radius in RADII at every rate in RATES, entered from rest at their start point
(scenarios/envelope_circle.yaml), for each tilt limit in LIMITS, each tilt handling (clamp, constrained),
each anti-windup (controller.outer.anti_windup: allocator, as before; limits, the default) and both paper
structures (the proposed MPCxy + underactuated H-infinity, the baseline MPCxyz + fully
actuated H-infinity), with the paper's feedforward and horizon; then the proposed structure's constrained
loop with a 3 s horizon; then, with the anti-windup, every structure and tilt handling with the
feedforward lead (controller.outer.feedforward_lead_s = LEAD), and both structures' constrained loop with
the lead and a 1.5 s horizon; last, the proposed structure's constrained loop at the paper's horizon and
with the lead and the 1.5 s horizon again, with the MPC's step spread over the inner updates
(controller.outer.schedule: spread, what the firmware core flies behind a 1 kHz hook; OUT.json's
`spread_summary` beside the immediate rows): one `quadtrack run --no-log` per cell, two at a time. Each cell is "settled" (ended
ok and settled: metrics.json's `settled`, the position error within 0.1 m over the last quarter of the run),
"bounded, not settled" (ended ok, but the error over the last quarter exceeds 0.1 m) or "diverged"
(docs/conventions.md, "Outcomes"). Steady flight on
a circle needs the tilt atan(r w^2 / g); a cell is feasible when that is below the limit, and the figure
draws that boundary. OUT.json holds every cell and, per structure and mode, the fraction of the feasible
cells that fly (ok and settled), overall and where the steady tilt is at most 90 % of the limit.
"""
import concurrent.futures
import json
import math
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import claims  # noqa: E402
import safeio  # noqa: E402
from pagedata import write_json_atomic  # noqa: E402

SCENARIO = "scenarios/envelope_circle.yaml"
G = 9.81
RADII = [0.5, 1.0, 1.5, 2.0]
RATES = [0.6, 0.9, 1.2, 1.5, 1.8]
LIMITS = [0.2, 0.3, 0.45]
MODES = ["clamp", "constrained"]
# controller.outer.anti_windup: "allocator" is the outer loop before its own limits stopped its integrators
# (what every cell did before); "limits" is the default now.
ANTI_WINDUP = ["allocator", "limits"]
# Horizons: the paper's 0.6 s (N2 = 6, Nu = 3), and longer ones in which the catch-up manoeuvre from a
# saturated chase fits.
HORIZONS = {"0.6 s": [], "1.5 s": ["controller.outer.horizon_N2=15", "controller.outer.control_horizon_Nu=5"],
            "3 s": ["controller.outer.horizon_N2=30", "controller.outer.control_horizon_Nu=10"]}
# controller.outer.feedforward_lead_s: 0 is the paper's feedforward at t; 0.25 s = 2/ω_prefilter + Δt/2
# anticipates the prefilter's delay and the hold's (docs/CONSTRAINED_MPC.md, "The tracking lag").
LEAD = 0.25
STRUCTURES = [("proposed", "underactuated_hinf"), ("baseline", "fully_actuated_hinf_mpcxyz")]
# controller.outer.schedule: spread is a key of the paper's cascade only (the baseline's MPCxyz has none).
SPREAD_CONFIGS = [("proposed", "underactuated_hinf", "constrained", "limits", "0.6 s", 0.0),
                  ("proposed", "underactuated_hinf", "constrained", "limits", "1.5 s", LEAD)]
MARGIN = 0.9  # the test band: steady tilt at most 90 % of the limit


def steady_tilt(r, w):
    return math.atan(r * w * w / G)


def fly(qt, out_dir, cell):
    name = "{structure}_{mode}_{anti_windup}_{horizon}_lead{lead}_{schedule}_L{limit}_r{radius}_w{rate}".format(**cell)
    name = name.replace(" ", "")
    run_dir = os.path.join(out_dir, name)
    sets = [f"controller.type={cell['controller']}", f"controller.outer.tilt_handling={cell['mode']}",
            f"controller.outer.max_tilt_rad={cell['limit']}", f"controller.outer.anti_windup={cell['anti_windup']}",
            f"reference.radius_m={cell['radius']}",
            f"reference.angular_rate_radps={cell['rate']}", f"initial_state.position_m=[{cell['radius']}, 0, 1]"]
    sets += HORIZONS[cell["horizon"]] + [f"controller.outer.feedforward_lead_s={cell['lead']}"]
    if cell["schedule"] != "immediate":
        sets.append(f"controller.outer.schedule={cell['schedule']}")
    cmd = [qt, "run", SCENARIO, "--no-log", "--no-figures", "--out", run_dir]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(run_dir, "metrics.json")) as f:
        m = json.load(f)
    # The outcome's class in docs/conventions.md's words (the cell keeps its error beside it).
    words = claims.run_outcome(m)
    verdict = "bounded, not settled" if words.startswith("bounded") else ("diverged" if m["status"] != "ok" else words)
    return dict(cell, verdict=verdict, status_reason=m["status_reason"], status_time_s=m["status_time_s"],
                max_error_final_m=m["settled"]["max_position_error_m"], trend=m["settled"].get("trend"), position_ise=m["ise"]["x"] + m["ise"]["y"] + m["ise"]["z"])


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__.strip().splitlines()[2])
    qt, out_dir, out_json, figure = argv[1:]
    safeio.refuse_unless_owned(figure, "flight_envelope.py", "choose another FIGURE.png, or move it away yourself")
    cells = []
    # Before (the paper's feedforward, both anti-windups), then with the lead, then the longer horizons.
    configs = [(st, ctl, m, a, "0.6 s", 0.0) for st, ctl in STRUCTURES for m in MODES for a in ANTI_WINDUP]
    configs.append(("proposed", "underactuated_hinf", "constrained", "limits", "3 s", 0.0))
    configs += [(st, ctl, m, "limits", "0.6 s", LEAD) for st, ctl in STRUCTURES for m in MODES]
    configs += [(st, ctl, "constrained", "limits", "1.5 s", LEAD) for st, ctl in STRUCTURES]
    planned = [(c, "immediate") for c in configs] + [(c, "spread") for c in SPREAD_CONFIGS]
    for (structure, controller, mode, anti, horizon, lead), schedule in planned:
        for limit, radius, rate in [(l, r, w) for l in LIMITS for r in RADII for w in RATES]:
            tilt = steady_tilt(radius, rate)
            cells.append({"structure": structure, "controller": controller, "mode": mode, "anti_windup": anti,
                          "horizon": horizon, "lead": lead, "schedule": schedule, "limit": limit, "radius": radius,
                          "rate": rate, "steady_tilt_rad": tilt, "feasible": tilt < limit,
                          "margin_ok": tilt <= MARGIN * limit})
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        flown = list(pool.map(lambda c: fly(qt, out_dir, c), cells))
    results = [c for c in flown if c["schedule"] == "immediate"]
    spread_cells = [c for c in flown if c["schedule"] != "immediate"]

    def row(cells_of, structure, mode, anti, horizon, lead):
        mine = [c for c in cells_of if c["structure"] == structure and c["mode"] == mode and c["anti_windup"] == anti
                and c["horizon"] == horizon and c["lead"] == lead]
        feasible = [c for c in mine if c["feasible"]]
        band = [c for c in mine if c["margin_ok"]]
        return {
            "structure": structure, "mode": mode, "anti_windup": anti, "horizon": horizon, "lead": lead,
            "feasible": len(feasible),
            "feasible_fly": sum(c["verdict"] == "settled" for c in feasible),
            "band": len(band), "band_fly": sum(c["verdict"] == "settled" for c in band),
            "feasible_diverged": sum(c["verdict"] == "diverged" for c in feasible),
            "feasible_not_settled": sum(c["verdict"] == "bounded, not settled" for c in feasible),
            "feasible_not_observed": sum(c["verdict"] == "settling not observed" for c in feasible),
            "infeasible_ok": sum(c["verdict"] == "settled" for c in mine if not c["feasible"]),
        }

    summary = [row(results, st, m, a, h, l) for st, _, m, a, h, l in configs]
    # Spread against immediate, cell by cell: the same circle, limit and loop, the schedule alone changed.
    spread_summary = []
    for st, _, m, a, h, l in SPREAD_CONFIGS:
        r = row(spread_cells, st, m, a, h, l)
        r["immediate"] = row(results, st, m, a, h, l)
        pairs, r["lost"], r["gained"] = [], [], []
        keys = ("structure", "mode", "anti_windup", "horizon", "lead", "limit", "radius", "rate")
        for c in spread_cells:
            if (c["structure"], c["mode"], c["anti_windup"], c["horizon"], c["lead"]) != (st, m, a, h, l) or not c["feasible"]:
                continue
            twin = next(i for i in results if all(i[k] == c[k] for k in keys))
            was, now = twin["verdict"] == "settled", c["verdict"] == "settled"
            if was and now:
                pairs.append(c["position_ise"] / twin["position_ise"])
            elif was:  # settled immediate, not spread
                r["lost"].append({k: c[k] for k in ("limit", "radius", "rate", "verdict")})
            elif now:
                r["gained"].append({k: c[k] for k in ("limit", "radius", "rate")})
        pairs.sort()
        r["both_settled"] = len(pairs)
        r["ise_ratio_median"] = statistics.median(pairs) if pairs else None
        r["ise_ratio_max"] = pairs[-1] if pairs else None
        r["ise_ratio_min"] = pairs[0] if pairs else None
        spread_summary.append(r)
    data = {"scenario": SCENARIO, "radii_m": RADII, "rates_radps": RATES, "limits_rad": LIMITS, "lead_s": LEAD,
            "margin": MARGIN, "settle_tolerance_m": 0.1, "cells": results, "summary": summary,
            "spread_cells": spread_cells, "spread_summary": spread_summary,
            "command": f"python3 tools/flight_envelope.py build/bin/quadtrack DIR OUT.json FIGURE.png"}

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"settled": "tab:green", "bounded, not settled": "tab:orange", "settling not observed": "tab:gray",
              "diverged": "tab:red"}
    markers = {"settled": "o", "bounded, not settled": "s", "settling not observed": "^", "diverged": "x"}
    rows = [("proposed", m, "0.6 s", lead) for lead in (0.0, LEAD) for m in MODES]
    rows += [(st, "constrained", "1.5 s", LEAD) for st, _ in STRUCTURES]
    fig, axes = plt.subplots(len(rows), len(LIMITS), figsize=(3.6 * len(LIMITS), 2.8 * len(rows)), sharex=True, sharey=True)
    w_line = [0.4 + 1.6 * k / 200 for k in range(201)]
    for i, (structure, mode, horizon, lead) in enumerate(rows):
        for j, limit in enumerate(LIMITS):
            ax = axes[i][j]
            # The feasibility boundary: r w^2 = g tan(limit); below it the circle can be flown in steady state.
            ax.plot(w_line, [G * math.tan(limit) / (w * w) for w in w_line], "k-", lw=1, label="steady tilt = limit")
            ax.plot(w_line, [G * math.tan(MARGIN * limit) / (w * w) for w in w_line], "k:", lw=1,
                    label=f"steady tilt = {MARGIN:.0%} of the limit")
            for verdict in colors:
                pts = [c for c in results if c["structure"] == structure and c["mode"] == mode and c["limit"] == limit
                       and c["anti_windup"] == "limits" and c["horizon"] == horizon and c["lead"] == lead
                       and c["verdict"] == verdict]
                if pts:  # a legend entry only for what is drawn
                    ax.scatter([c["rate"] for c in pts], [c["radius"] for c in pts], c=colors[verdict],
                               marker=markers[verdict], s=36, label=verdict)
            ax.set_ylim(0.3, 2.2)
            ax.set_xlim(0.45, 1.95)
            ax.set_title(f"{structure}, {mode}, {horizon}, lead {lead:g} s, limit {limit} rad", fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel("angular rate ω [rad/s]")
            if j == 0:
                ax.set_ylabel("radius r [m]")
    seen = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    fig.legend(list(seen.values()), list(seen), loc="lower center", ncol=6, fontsize=8, frameon=False)
    fig.suptitle("Flight envelope of the outer loop (anti_windup: limits): circles from rest, +40 % plant", fontsize=11)
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    safeio.savefig(fig, figure)
    write_json_atomic(out_json, data)


if __name__ == "__main__":
    sys.exit(safeio.run_main(main, "flight_envelope.py"))
