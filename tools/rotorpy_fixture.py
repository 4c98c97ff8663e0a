#!/usr/bin/python3
"""Writes tests/data/rotorpy/open_loop.json: RotorPy's own vehicle model flown open loop, for the presets
taken from it to be checked against (tests/test_rotorpy.cpp).

RotorPy is not a dependency of quadtrack. Run this once with a RotorPy checkout on the path:

    git clone https://github.com/spencerfolk/rotorpy /tmp/rotorpy   # the fixture used commit 9b760b8
    /usr/bin/python3 tools/rotorpy_fixture.py --rotorpy /tmp/rotorpy --commit 9b760b8 \
        --out tests/data/rotorpy/open_loop.json

For each preset (hummingbird, crazyflie2, quad450), each rotor-speed profile (stepped and sinusoidal) and
aerodynamics off and on (RotorPy's `aero` flag, with a steady wind), it drives RotorPy's state derivative
`Multirotor._s_dot_fn` with a fixed 1 ms classical RK4, holding the commanded rotor speeds over each step
and renormalising the quaternion after it (as `Multirotor.step` does after its own integrator), for 2 s.
It stores the position and the attitude (as w, x, y, z) every 50 ms. RotorPy's own `step` integrates with
scipy's adaptive RK45; a fixed RK4 is used instead so that the comparison measures the models, not two
integrators. Needs numpy and scipy (Debian's python3-numpy, python3-scipy).
"""
import argparse
import importlib
import json
import math
import subprocess
import sys

DT = 1e-3
STEPS = 2000
EVERY = 50  # store every 50 ms

PRESETS = {  # quadtrack preset -> RotorPy parameter module
    "hummingbird": "rotorpy.vehicles.hummingbird_params",
    "crazyflie2": "rotorpy.vehicles.crazyflie_params",
    "quad450": "rotorpy.vehicles.px4_sihsim_quadx_params",
}

# The profiles, as the C++ test recomputes them from this file: command_i(k) = hover * factor_i(k) at
# step k (t = k * DT), held over the step.
STEP_PROFILE = {"type": "step",  # piecewise constant factors, from step index `from`
                "steps": [{"from": 0, "factors": [1.0, 1.0, 1.0, 1.0]},
                          {"from": 300, "factors": [1.02, 1.0, 1.0, 1.0]},
                          {"from": 800, "factors": [1.02, 0.98, 1.0, 1.0]},
                          {"from": 1200, "factors": [1.05, 1.01, 1.03, 1.03]},
                          {"from": 1600, "factors": [1.05, 1.01, 1.05, 1.03]}]}
SINE_PROFILE = {"type": "sine",  # factor_i = 1 + amplitude_i sin(2 pi frequency_i t + phase_i)
                "amplitude": [0.03, 0.02, 0.03, 0.02], "frequency_hz": [1.0, 1.5, 2.0, 2.5],
                "phase_rad": [0.0, 1.0, 2.0, 3.0]}

INITIAL_VELOCITY = [0.5, 0.2, 0.0]
WIND = [1.5, -1.0, 0.3]  # with aerodynamics on (no effect without them)


def factors(profile, k):
    if profile["type"] == "step":
        f = profile["steps"][0]["factors"]
        for s in profile["steps"]:
            if k >= s["from"]:
                f = s["factors"]
        return f
    t = k * DT
    return [1.0 + profile["amplitude"][i] * math.sin(2.0 * math.pi * profile["frequency_hz"][i] * t +
                                                     profile["phase_rad"][i]) for i in range(4)]


def fly(np, Multirotor, params, profile, aero):
    vehicle = Multirotor(params, aero=aero)
    hover = math.sqrt(params["mass"] * vehicle.g / (4.0 * params["k_eta"]))
    s = np.zeros(20)
    s[3:6] = INITIAL_VELOCITY
    s[9] = 1.0  # q = [x, y, z, w] = identity
    s[13:16] = WIND if aero else [0.0, 0.0, 0.0]
    s[16:20] = hover
    rows = []
    for k in range(STEPS + 1):
        if k % EVERY == 0:
            q = s[6:10]
            rows.append([k * DT] + [float(v) for v in s[0:3]] + [float(q[3]), float(q[0]), float(q[1]), float(q[2])])
        if k == STEPS:
            break
        cmd = np.clip(hover * np.array(factors(profile, k)), vehicle.rotor_speed_min, vehicle.rotor_speed_max)
        f = lambda x: vehicle._s_dot_fn(0.0, x, cmd)
        k1 = f(s)
        k2 = f(s + 0.5 * DT * k1)
        k3 = f(s + 0.5 * DT * k2)
        k4 = f(s + DT * k3)
        s = s + DT / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        s[6:10] /= np.linalg.norm(s[6:10])
    return hover, rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rotorpy", required=True, help="a RotorPy checkout (the folder holding rotorpy/)")
    ap.add_argument("--commit", default="", help="its commit (read with git when not given)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    sys.path.insert(0, a.rotorpy)
    import numpy as np
    from rotorpy.vehicles.multirotor import Multirotor
    commit = a.commit or subprocess.run(["git", "-C", a.rotorpy, "rev-parse", "HEAD"], capture_output=True,
                                        text=True).stdout.strip()
    cases = []
    for preset, module in PRESETS.items():
        params = importlib.import_module(module).quad_params
        for profile in (STEP_PROFILE, SINE_PROFILE):
            for aero in (False, True):
                hover, rows = fly(np, Multirotor, params, profile, aero)
                cases.append({"preset": preset, "aero": aero, "profile": profile, "hover_radps": hover,
                              "initial_velocity_mps": INITIAL_VELOCITY, "wind_mps": WIND if aero else [0.0, 0.0, 0.0],
                              "rows": rows})
    out = {"source": "RotorPy (github.com/spencerfolk/rotorpy) rotorpy/vehicles/multirotor.py, Multirotor._s_dot_fn",
           "commit": commit,
           "command": "/usr/bin/python3 tools/rotorpy_fixture.py --rotorpy ROTORPY --commit " + commit +
                      " --out tests/data/rotorpy/open_loop.json",
           "integrator": "classical RK4, dt 1 ms, command held over each step, quaternion renormalised after each",
           "columns": ["t_s", "x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"], "dt_s": DT, "steps": STEPS, "cases": cases}
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
