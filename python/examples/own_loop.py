#!/usr/bin/env python3
"""The paper's controller inside a hand-written simulator: a 20-line RK4 loop of a rigid-body
quadrotor (ZYX Euler angles, body torques, no disturbances), flying the scenario's reference.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/own_loop.py
"""
from pathlib import Path

import numpy as np

import quadtrack

ROOT = Path(__file__).resolve().parents[2]
scenario = quadtrack.load_scenario(ROOT / "scenarios" / "paper_helix.yaml", overrides={"duration_s": 20})
vehicle = scenario.to_dict()["vehicle"]
m, g, J = vehicle["mass_kg"], vehicle["gravity_mps2"], np.diag(vehicle["inertia_kgm2"])
controller = quadtrack.make_controller(scenario)
dt = controller.period_s


c, s = np.cos, np.sin


def body_to_euler_rate(phi, theta):  # eta_dot = W(eta)^-1 omega_B, ZYX
    return np.array([[1, s(phi) * np.tan(theta), c(phi) * np.tan(theta)], [0, c(phi), -s(phi)],
                     [0, s(phi) / c(theta), c(phi) / c(theta)]])


def derivative(x, u1, tau_b):  # x = [position, velocity, euler, body rate]; tau_b in the body frame
    phi, theta, psi = x[6:9]
    z_body = np.array([c(psi) * s(theta) * c(phi) + s(psi) * s(phi), s(psi) * s(theta) * c(phi) - c(psi) * s(phi),
                       c(theta) * c(phi)])
    w = x[9:12]
    return np.concatenate([x[3:6], u1 / m * z_body - [0, 0, g], body_to_euler_rate(phi, theta) @ w,
                           np.linalg.solve(J, tau_b - np.cross(w, J @ w))])


x = np.zeros(12)
errors = []
for k in range(int(scenario.duration_s / dt)):
    state = {"position_m": x[0:3], "velocity_mps": x[3:6], "euler_rad": x[6:9],
             "euler_rate_radps": body_to_euler_rate(x[6], x[7]) @ x[9:12]}
    if k == 0:
        controller.reset(state, 0.0)
    cmd = controller.update(state, k * dt)
    u1, tau_b = cmd["U1_cmd"], np.array([cmd["tau_body_x_cmd"], cmd["tau_body_y_cmd"], cmd["tau_body_z_cmd"]])
    f = lambda y: derivative(y, u1, tau_b)
    k1 = f(x); k2 = f(x + dt / 2 * k1); k3 = f(x + dt / 2 * k2); k4 = f(x + dt * k3)
    x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    errors.append(np.linalg.norm(x[0:3] - cmd["setpoint"]["position_m"]))

print(f"{controller.name} in a hand-written RK4 loop: position error {errors[-1]:.4f} m at "
      f"t = {scenario.duration_s:g} s, largest after 5 s {max(errors[int(5 / dt):]):.4f} m")
