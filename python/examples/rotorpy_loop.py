#!/usr/bin/python3
"""A quadtrack controller flying inside RotorPy's loop: RotorPy's AscTec Hummingbird (its own vehicle
model, integrator and, with --aero, its aerodynamics) commanded by rotor speeds from
quadtrack's controller, beside the same scenario flown in quadtrack's simulator.

RotorPy is not a quadtrack dependency and this example is not run in CI. With a RotorPy checkout
(needs numpy and scipy; the presets were checked against commit 9b760b8):

    PYTHONPATH=build/python /usr/bin/python3 python/examples/rotorpy_loop.py --rotorpy /path/to/rotorpy [--aero]
    # the table of docs/ROTOR_FLIGHT.md ("Beside RotorPy"), both aero settings into one file:
    PYTHONPATH=build/python /usr/bin/python3 python/examples/rotorpy_loop.py --rotorpy /path/to/rotorpy \
        --commit 9b760b898f0cefe1f82348c462e84834d0662c98 --json docs/data/rotorpy_tracking.json

Each control period (the scenario's, 1 ms) the loop hands quadtrack RotorPy's state (position,
velocity, quaternion, body rates), asks for the update along the scenario's reference, and passes the
allocation's rotor speeds, in the rotor table's order and spin convention (the same as RotorPy's for
this preset), to RotorPy's `Multirotor.step` (scipy's RK45 over the period).
"""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import quadtrack

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "rotorpy_helix.yaml"


def fly_rotorpy(aero: bool, rtol: float = 0.0) -> dict:
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    scenario = quadtrack.load_scenario(SCENARIO, overrides={"vehicle.aero.enabled": aero})
    controller = quadtrack.make_controller(scenario)
    dt = controller.period_s
    start = scenario.to_dict()["initial_state"]["position_m"]
    tolerances = {"method": "RK45", "rtol": rtol, "atol": rtol * 1e-3} if rtol > 0 else None  # None: RotorPy's
    vehicle = Multirotor(quad_params, aero=aero, control_abstraction="cmd_motor_speeds", integrator_kwargs=tolerances)
    state = {"x": np.array(start, float), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3),
             "wind": np.zeros(3), "rotor_speeds": np.zeros(4)}
    ise = np.zeros(3)
    steps = int(round(scenario.duration_s / dt))
    for k in range(steps):
        q = state["q"]
        estimate = {"position_m": state["x"], "velocity_mps": state["v"], "quaternion_wxyz": [q[3], q[0], q[1], q[2]],
                    "body_rate_radps": state["w"]}
        if k == 0:
            controller.reset(estimate, 0.0)
        out = controller.update(estimate, k * dt)
        e = state["x"] - out["setpoint"]["position_m"]
        ise += e * e * dt  # rectangle rule at the control instants, as quadtrack's metrics
        speeds = controller.last_allocation()["rotor_speed_cmd_radps"]
        if k == 0:
            state["rotor_speeds"] = speeds.copy()  # the motors spun up to the first command, as quadtrack's runs start
        state = vehicle.step(state, {"cmd_motor_speeds": speeds}, dt)
        if not np.all(np.isfinite(state["x"])) or np.linalg.norm(e) > 10:
            return {"status": "diverged", "ise": dict(zip("xyz", ise.tolist()))}
    return {"status": "ok", "ise": dict(zip("xyz", ise.tolist()))}


def fly_quadtrack(aero: bool) -> dict:
    m = quadtrack.run(quadtrack.load_scenario(SCENARIO, overrides={"vehicle.aero.enabled": aero}), log=False).metrics
    return {"status": m["status"], "ise": {k: m["ise"][k] for k in "xyz"}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rotorpy", required=True, help="a RotorPy checkout (the folder holding rotorpy/)")
    ap.add_argument("--aero", action="store_true", help="aerodynamics on in both simulators")
    ap.add_argument("--json", help="fly aero off and on and write both to this file")
    ap.add_argument("--rtol", type=float, default=0.0,
                    help="RotorPy's RK45 relative tolerance (default: RotorPy's own, scipy's 1e-3)")
    ap.add_argument("--commit", default="", help="the RotorPy commit, for the file (read with git when not given)")
    a = ap.parse_args()
    sys.path.insert(0, a.rotorpy)
    commit = a.commit or subprocess.run(["git", "-C", a.rotorpy, "rev-parse", "HEAD"], capture_output=True,
                                        text=True).stdout.strip()
    rows = []
    for aero in ((False, True) if a.json else (a.aero,)):
        t0 = time.perf_counter()
        rp = fly_rotorpy(aero, a.rtol)
        rows.append({"aero": aero, "rotorpy": rp, "quadtrack": fly_quadtrack(aero),
                     "rotorpy_wall_s": round(time.perf_counter() - t0, 1)})
        r = rows[-1]
        print(f"aero {'on ' if aero else 'off'}: position ISE x, y, z [m^2 s]  RotorPy "
              + ", ".join(f"{r['rotorpy']['ise'][k]:.6g}" for k in "xyz") + "  quadtrack "
              + ", ".join(f"{r['quadtrack']['ise'][k]:.6g}" for k in "xyz") + f"  ({r['rotorpy']['status']})")
    if a.json:
        data = {"scenario": "scenarios/rotorpy_helix.yaml", "rotorpy_commit": commit or "unknown",
                "command": "PYTHONPATH=build/python /usr/bin/python3 python/examples/rotorpy_loop.py --rotorpy ROTORPY "
                           "--commit " + (commit or "COMMIT") + " --json docs/data/rotorpy_tracking.json", "rows": rows}
        Path(a.json).write_text(json.dumps(data, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
