"""quadtrack.RotorPyController: a quadtrack controller behind RotorPy's update(t, state, flat_output).

RotorPy is not installed in CI: the adapter is fed RotorPy-shaped dicts (state x, v, q as [x, y, z, w],
w; the eight flat-output keys every RotorPy trajectory gives) built from quadtrack's own Env, and it must
return exactly what the scenario's controller returns for the same state and setpoint. RotorPy's rotor
positions and spins quoted below are facts from its vehicle files (commit 9b760b8)."""
import math
import re

import numpy as np
import pytest

import quadtrack
from quadtrack.rotorpy import euler_zyx_to_quaternion_xyzw, order_by_position

# RotorPy's hummingbird_params.py and crazyflie_params.py: r1..r4 at d * (1, 1), (1, -1), (-1, -1), (-1, 1)
# / sqrt(2), rotor_directions [1, -1, 1, -1]; px4_sihsim_quadx_params.py: d * (1, -1), (-1, 1), (1, 1),
# (-1, -1), rotor_directions [-1, -1, 1, 1].
ROTORPY_QUAD_X_AZIMUTH_DEG = [45.0, -45.0, -135.0, 135.0]
ROTORPY_QUAD_X_DIRECTIONS = [1, -1, 1, -1]
ROTORPY_PX4_AZIMUTH_DEG = [-45.0, 135.0, 45.0, -135.0]
ROTORPY_PX4_DIRECTIONS = [-1, -1, 1, 1]


def quad_params(d, azimuth_deg, directions):
    """The rotor entries of a RotorPy vehicle dict."""
    return {"rotor_pos": {f"r{k + 1}": d * np.array([math.cos(math.radians(a)), math.sin(math.radians(a)), 0.0])
                          for k, a in enumerate(azimuth_deg)},
            "rotor_directions": np.array(directions)}


def scenario(preset="hummingbird", controller="geometric_se3", **overrides):
    d = {"name": "adapter", "duration_s": 6.0, "vehicle": {"preset": preset}, "controller": {"type": controller},
         "initial_state": {"position_m": [0.5, 0.0, 1.0]},
         "reference": {"type": "hover", "position_m": [0.5, 0.0, 1.0]}}  # Env needs one; the loops bring theirs
    return quadtrack.load_scenario(d, overrides=overrides or None)


# --- the references: RotorPy's flat outputs, and the same as quadtrack setpoints -------------------


def circle_with_yaw_swing(t):
    """A 0.5 m circle at 1 rad/s about (0, 0, 1) with yaw swinging 0.8 sin(1.5 t): position to snap and
    yaw to its acceleration, analytic."""
    r, w, a, wy = 0.5, 1.0, 0.8, 1.5
    c, s = math.cos(w * t), math.sin(w * t)
    return {"x": np.array([r * c, r * s, 1.0]), "x_dot": np.array([-r * w * s, r * w * c, 0.0]),
            "x_ddot": np.array([-r * w**2 * c, -r * w**2 * s, 0.0]), "x_dddot": np.array([r * w**3 * s, -r * w**3 * c, 0.0]),
            "x_ddddot": np.array([r * w**4 * c, r * w**4 * s, 0.0]),
            "yaw": a * math.sin(wy * t), "yaw_dot": a * wy * math.cos(wy * t), "yaw_ddot": -a * wy**2 * math.sin(wy * t)}


WAYPOINTS = np.array([[0.5, 0.0, 1.0], [1.0, 0.6, 1.3], [0.2, 1.0, 1.1], [-0.4, 0.3, 0.9]])
WAYPOINT_YAW = [0.0, 0.6, -0.4, 0.3]
SEGMENT_S = 2.0


def minimum_snap_waypoints(t):
    """Rest-to-rest segments through WAYPOINTS, SEGMENT_S each: s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 -
    20 tau^7, the 7th-order polynomial with zero velocity, acceleration and jerk at both ends (a single
    segment's minimum-snap solution); yaw the same between its keyframes. Held at the last waypoint."""
    k = min(int(t // SEGMENT_S), len(WAYPOINTS) - 2)
    tau = min(max((t - k * SEGMENT_S) / SEGMENT_S, 0.0), 1.0)
    c = [0, 0, 0, 0, 35, -84, 70, -20]
    derivs = []
    for n in range(5):  # d^n s / dt^n
        v = 0.0
        for i in range(n, 8):
            v += c[i] * math.perm(i, n) * tau ** (i - n)
        derivs.append(v / SEGMENT_S**n)
    dp, dy = WAYPOINTS[k + 1] - WAYPOINTS[k], WAYPOINT_YAW[k + 1] - WAYPOINT_YAW[k]
    return {"x": WAYPOINTS[k] + derivs[0] * dp, "x_dot": derivs[1] * dp, "x_ddot": derivs[2] * dp,
            "x_dddot": derivs[3] * dp, "x_ddddot": derivs[4] * dp,
            "yaw": WAYPOINT_YAW[k] + derivs[0] * dy, "yaw_dot": derivs[1] * dy, "yaw_ddot": derivs[2] * dy}


def setpoint_of(flat):
    return {"position_m": flat["x"], "velocity_mps": flat["x_dot"], "acceleration_mps2": flat["x_ddot"],
            "jerk_mps3": flat["x_dddot"], "snap_mps4": flat["x_ddddot"], "yaw_rad": flat["yaw"],
            "yaw_rate_radps": flat["yaw_dot"], "yaw_acceleration_radps2": flat["yaw_ddot"]}


def rotorpy_state(env_state):
    """quadtrack's Env state as RotorPy's state dict (q scalar last), with RotorPy's extra keys."""
    qw, qx, qy, qz = env_state["quaternion_wxyz"]
    return {"x": env_state["position_m"].copy(), "v": env_state["velocity_mps"].copy(), "q": np.array([qx, qy, qz, qw]),
            "w": env_state["body_rate_radps"].copy(), "wind": np.zeros(3), "rotor_speeds": np.zeros(4)}


SETTLED_AFTER_S = 3.0  # the start transient (from rest onto a moving reference) is over by then


def fly(s, reference, through_adapter, action, back_to_table_order=True):
    """Closed loop in quadtrack's Env: the scenario's controller, directly or through the adapter, fed the
    true state and ``reference``'s setpoints. Returns (position RMSE [m] after SETTLED_AFTER_S, commands
    per step); None for a run that ended (diverged) before its duration."""
    env = quadtrack.Env(s, action=action)
    env.reset()
    ctl = quadtrack.RotorPyController(s, rate_hz=1.0 / env.period_s) if through_adapter else quadtrack.make_controller(s)
    key = "rotor_speed_cmd_radps" if action == "rotor_speeds" else "rotor_thrust_cmd_n"
    rotorpy_key = "cmd_motor_speeds" if action == "rotor_speeds" else "cmd_motor_thrusts"
    sq, counted, commands = 0.0, 0, []
    steps = int(round(s.duration_s / env.period_s))
    for k in range(steps):
        t = k * env.period_s
        state, flat = env.state(), reference(t)
        if through_adapter:
            out = ctl.update(t, rotorpy_state(state), flat)
            a = ctl.to_table_order(out[rotorpy_key]) if back_to_table_order else out[rotorpy_key]
            commands.append([out["cmd_thrust"], *out["cmd_moment"]])
        else:
            st = {k_: state[k_] for k_ in ("position_m", "velocity_mps", "quaternion_wxyz", "body_rate_radps")}
            if k == 0:
                ctl.reset(st, t)
            out = ctl.update(st, t, setpoint_of(flat))
            a = ctl.last_allocation()[key]
            commands.append([out["U1_cmd"], out["tau_body_x_cmd"], out["tau_body_y_cmd"], out["tau_body_z_cmd"]])
        if t >= SETTLED_AFTER_S:
            e = state["position_m"] - flat["x"]
            sq += float(e @ e)
            counted += 1
        _, _, terminated, _, _ = env.step(a)
        if terminated:
            return None
    return math.sqrt(sq / counted), np.array(commands)


# --- equal to the direct controller -----------------------------------------------------------------


@pytest.mark.parametrize("controller", ["underactuated_hinf", "geometric_se3", "cascade_pid"])
def test_adapter_returns_exactly_the_direct_controllers_commands_on_the_same_states(controller):
    # GIVEN the states of a quadtrack run of the direct controller along the yaw-swinging circle
    s = scenario(controller=controller, duration_s=1.0)
    env = quadtrack.Env(s, action="rotor_speeds")
    env.reset()
    direct = quadtrack.make_controller(s)
    adapter = quadtrack.RotorPyController(s)
    for k in range(int(round(s.duration_s / env.period_s))):
        t = k * env.period_s
        state, flat = env.state(), circle_with_yaw_swing(t)
        st = {k_: state[k_] for k_ in ("position_m", "velocity_mps", "quaternion_wxyz", "body_rate_radps")}
        if k == 0:
            direct.reset(st, t)
        want = direct.update(st, t, setpoint_of(flat))
        want_alloc = direct.last_allocation()
        # WHEN the adapter gets the same state as RotorPy's dict and the same reference as its flat output
        got = adapter.update(t, rotorpy_state(state), flat)
        # THEN its commands are the direct controller's, bit for bit: the same doubles go into the same law
        # (the quaternion only moves its scalar, the setpoint keys are renamed), so no tolerance is due.
        assert got["cmd_thrust"] == want["U1_cmd"]
        np.testing.assert_array_equal(got["cmd_moment"], [want["tau_body_x_cmd"], want["tau_body_y_cmd"], want["tau_body_z_cmd"]])
        np.testing.assert_array_equal(got["cmd_motor_speeds"], want_alloc["rotor_speed_cmd_radps"])  # hummingbird: RotorPy's order is the table's
        np.testing.assert_array_equal(got["cmd_motor_thrusts"], want_alloc["rotor_thrust_cmd_n"])
        # cmd_q is the attitude setpoint, scalar last: its yaw is the flat output's (to rounding: every
        # controller here passes the yaw setpoint to its attitude loop unchanged)
        x, y, z, w = got["cmd_q"]
        assert math.remainder(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) - flat["yaw"], 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
        env.step(want_alloc["rotor_speed_cmd_radps"])


@pytest.mark.parametrize("reference", [circle_with_yaw_swing, minimum_snap_waypoints], ids=["yaw_circle", "min_snap"])
def test_closed_loop_through_the_adapter_tracks_as_the_direct_controller(reference):
    # GIVEN the hummingbird (RotorPy's vehicle) and geometric_se3 at 500 Hz, flown in quadtrack's Env on rotor speeds
    s = scenario(controller="geometric_se3", **{"controller.geometric_se3.rate_hz": 500})
    rmse_direct, cmd_direct = fly(s, reference, through_adapter=False, action="rotor_speeds")
    rmse_adapter, cmd_adapter = fly(s, reference, through_adapter=True, action="rotor_speeds")
    # THEN the two loops are the same loop: equal commands at every step and equal RMSE to rounding (1e-12
    # relative: the sums are taken in the same order, so only a difference in the loop could show)
    np.testing.assert_array_equal(cmd_adapter, cmd_direct)
    assert rmse_adapter == pytest.approx(rmse_direct, rel=1e-12)
    # AND it tracks: after the start transient the RMSE is under 2 cm (measured 6 mm on the circle, whose
    # yaw swings at 1.2 rad/s, and 0.3 mm on the waypoints)
    assert rmse_adapter < 0.02


def test_closed_loop_on_thrusts_with_a_reordered_table_equals_the_direct_controller():
    # GIVEN paper_rotors, whose table is numbered counter-clockwise (1 front-left, 2 back-left, ...): the
    # adapter reorders it to RotorPy's clockwise numbering, and the loop must order it back
    s = scenario(preset="paper_rotors", controller="underactuated_hinf")
    adapter = quadtrack.RotorPyController(s)
    assert adapter.rotor_order == [0, 3, 2, 1]
    rmse_direct, cmd_direct = fly(s, circle_with_yaw_swing, through_adapter=False, action="rotor_thrusts")
    rmse_adapter, cmd_adapter = fly(s, circle_with_yaw_swing, through_adapter=True, action="rotor_thrusts")
    np.testing.assert_array_equal(cmd_adapter, cmd_direct)
    assert rmse_adapter == pytest.approx(rmse_direct, rel=1e-12)
    assert rmse_adapter < 0.05  # measured 3.2 cm: the paper's MPC (10 Hz) lags the circle a little
    # the commands left in RotorPy's order swap the left and right rear rotors' thrusts: the flight is lost
    # (diverged) or far off the path
    wrong = fly(s, circle_with_yaw_swing, through_adapter=True, action="rotor_thrusts", back_to_table_order=False)
    assert wrong is None or wrong[0] > 10 * rmse_adapter


# --- what the commands mean -------------------------------------------------------------------------


def test_hover_commands_are_weight_and_no_moment_and_rotorpy_speeds():
    # GIVEN the hummingbird at rest on its hover setpoint, yaw 0.4 rad
    s = scenario(controller="geometric_se3")
    adapter = quadtrack.RotorPyController(s)
    q = euler_zyx_to_quaternion_xyzw([0.0, 0.0, 0.4])
    state = {"x": np.array([0.5, 0.0, 1.0]), "v": np.zeros(3), "q": q, "w": np.zeros(3)}
    flat = {**{k: np.zeros(3) for k in ("x_dot", "x_ddot", "x_dddot", "x_ddddot")}, "x": np.array([0.5, 0.0, 1.0]),
            "yaw": 0.4, "yaw_dot": 0.0, "yaw_ddot": 0.0}
    out = adapter.update(0.0, state, flat)
    m, g, kf = 0.5, 9.81, 5.57e-06  # RotorPy's hummingbird: mass 0.5 kg, k_eta 5.57e-6 N/(rad/s)^2
    # THEN cmd_thrust is the weight (to rounding: zero error leaves only m g), the moment zero, each rotor
    # a quarter of it (sqrt(m g / 4 k_F), 469.2 rad/s), and cmd_q the held attitude (yaw 0.4 rad)
    assert out["cmd_thrust"] == pytest.approx(m * g, rel=1e-12)
    np.testing.assert_allclose(out["cmd_moment"], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["cmd_motor_speeds"], math.sqrt(m * g / 4 / kf), rtol=1e-9)
    np.testing.assert_allclose(out["cmd_motor_thrusts"], m * g / 4, rtol=1e-9)
    np.testing.assert_allclose(out["cmd_q"], q, atol=1e-12)
    assert set(out) == {"cmd_motor_speeds", "cmd_motor_thrusts", "cmd_thrust", "cmd_moment", "cmd_q"}


def test_cmd_q_is_the_zyx_rotation_scalar_last():
    rng = np.random.default_rng(3)
    for phi, theta, psi in rng.uniform([-1.4, -1.4, -3.1], [1.4, 1.4, 3.1], size=(50, 3)):
        x, y, z, w = euler_zyx_to_quaternion_xyzw([phi, theta, psi])
        # R = Rz(psi) Ry(theta) Rx(phi) built independently, against the rotation of the quaternion
        cx, sx, cy, sy, cz, sz = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
        R = (np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
             @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]))
        Rq = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                       [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                       [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(Rq, R, atol=1e-14)  # a few ulps of the trigonometry
        assert w >= 0 and math.isclose(x * x + y * y + z * z + w * w, 1.0, rel_tol=1e-14)


def test_wrench_mode_gives_thrust_and_moment_only():
    s = quadtrack.load_scenario({"reference": {"type": "hover"}, "controller": {"type": "underactuated_hinf"}},
                                require_reference=False)
    adapter = quadtrack.RotorPyController(s)
    assert adapter.rotor_order is None
    flat = {**{k: np.zeros(3) for k in ("x_dot", "x_ddot", "x_dddot", "x_ddddot")}, "x": np.zeros(3),
            "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0}
    out = adapter.update(0.0, {"x": np.zeros(3), "v": np.zeros(3), "q": [0, 0, 0, 1], "w": np.zeros(3)}, flat)
    assert out["cmd_motor_speeds"] is None and out["cmd_motor_thrusts"] is None
    assert out["cmd_thrust"] > 0


# --- rotor order ------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset,azimuth,directions", [
    ("hummingbird", ROTORPY_QUAD_X_AZIMUTH_DEG, ROTORPY_QUAD_X_DIRECTIONS),
    ("crazyflie2", ROTORPY_QUAD_X_AZIMUTH_DEG, ROTORPY_QUAD_X_DIRECTIONS),
    ("quad450", ROTORPY_PX4_AZIMUTH_DEG, ROTORPY_PX4_DIRECTIONS)])
def test_rotorpy_presets_keep_their_sources_order_at_its_positions_and_spins(preset, azimuth, directions):
    s = scenario(preset=preset)
    adapter = quadtrack.RotorPyController(s)
    assert adapter.rotor_order == [0, 1, 2, 3]
    pos, direction, _ = adapter.controller._core.rotor_table()
    # each RotorPy rotor k sits where RotorPy's file puts r_k (azimuth to 1e-9 deg) and spins as it says
    for k in range(4):
        assert math.degrees(math.atan2(pos[k][1], pos[k][0])) == pytest.approx(azimuth[k], abs=1e-9)
    assert adapter.rotor_directions.tolist() == directions == list(direction)
    # and matching to the RotorPy vehicle's own dict gives the same order, its spins agreeing
    assert quadtrack.RotorPyController(s, quad_params=quad_params(0.1, azimuth, directions)).rotor_order == [0, 1, 2, 3]


def test_other_tables_are_ordered_by_position_clockwise_from_front_left():
    # the rotor on the front-left diagonal itself comes first, then clockwise seen from above
    assert order_by_position([[1, 1, 0], [-1, 1, 0], [-1, -1, 0], [1, -1, 0]]) == [0, 3, 2, 1]
    assert order_by_position([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]) == [2, 1, 0, 3]
    # a plus layout: front (0 deg) is the first met clockwise from 45 deg, then right, back, left
    assert order_by_position([[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]) == [0, 3, 2, 1]
    # just either side of the diagonal: +45.001 deg is the last, +44.999 deg the first
    a, b = math.radians(45.001), math.radians(44.999)
    assert order_by_position([[math.cos(a), math.sin(a), 0], [1, -1, 0], [-1, -1, 0], [-1, 1, 0]])[-1] == 0
    assert order_by_position([[math.cos(b), math.sin(b), 0], [1, -1, 0], [-1, -1, 0], [-1, 1, 0]])[0] == 0
    with pytest.raises(ValueError, match="same azimuth"):
        order_by_position([[1, 1, 0], [2, 2, 0], [-1, -1, 0], [1, -1, 0]])


def test_an_edited_rotorpy_preset_table_is_ordered_by_position():
    # quad450's table in its RotorPy (PX4) order, then the same rotors listed in another order: no longer
    # the preset's table, so by position (front-left, front-right, back-right, back-left)
    rotors = quadtrack.RotorPyController(scenario(preset="quad450")).controller._core.rotor_table()
    table = [{"position_m": p, "direction": d, "thrust_coefficient_n_s2": kf, "moment_coefficient_nm_s2": 1e-07}
             for p, d, kf in zip(*rotors)]
    s = scenario(preset="quad450", **{"plant.actuator.rotors": table[::-1]})
    adapter = quadtrack.RotorPyController(s)
    pos = adapter.controller._core.rotor_table()[0]
    assert [math.degrees(math.atan2(pos[i][1], pos[i][0])) for i in adapter.rotor_order] == pytest.approx(
        ROTORPY_QUAD_X_AZIMUTH_DEG, abs=1e-9)


def test_quad_params_with_other_spins_or_positions_are_refused():
    s = scenario(preset="hummingbird")
    # RotorPy's quad-x positions with every spin flipped (as quadtrack's `layout: x` spins differ)
    with pytest.raises(ValueError, match=r"spins \+1 in the scenario's table .* -1 in quad_params .*yaw torque"):
        quadtrack.RotorPyController(s, quad_params=quad_params(0.17, ROTORPY_QUAD_X_AZIMUTH_DEG, [-1, 1, -1, 1]))
    # a plus vehicle's positions: no table rotor within 1 deg
    with pytest.raises(ValueError, match="azimuth 0 deg; no rotor"):
        quadtrack.RotorPyController(s, quad_params=quad_params(0.17, [0, -90, 180, 90], ROTORPY_QUAD_X_DIRECTIONS))
    with pytest.raises(ValueError, match="rotor_pos"):
        quadtrack.RotorPyController(s, quad_params={"rotor_directions": [1, -1, 1, -1]})


# --- rate -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("controller,advice", [
    ("underactuated_hinf", "set controller.inner.rate_hz: 100"),
    ("geometric_se3", "set controller.geometric_se3.rate_hz: 100"),
    ("cascade_pid", "set controller.cascade_pid.rate_hz: 100, controller.cascade_pid.attitude_rate_hz: 100")])
def test_a_caller_at_another_rate_is_told_the_key_to_set(controller, advice):
    s = scenario(controller=controller)  # each at its default 1 kHz
    with pytest.raises(ValueError, match=advice + " in the scenario"):
        quadtrack.RotorPyController(s, rate_hz=100)
    # without rate_hz: the first call resets, the second (RotorPy's sim_rate 100 Hz) is refused alike
    adapter = quadtrack.RotorPyController(s)
    flat = circle_with_yaw_swing(0.0)
    state = {"x": flat["x"], "v": np.zeros(3), "q": [0, 0, 0, 1], "w": np.zeros(3)}
    adapter.update(0.0, state, flat)
    with pytest.raises(ValueError, match=advice):
        adapter.update(0.01, state, circle_with_yaw_swing(0.01))


def advised(message):
    """The keys and values of a refusal's ``set K: V, K: V in the scenario``."""
    text = re.search(r"set (.*?) in the scenario", message).group(1)
    return {k: float(v) for k, v in (item.split(": ") for item in text.split(", "))}


# Rates whose advice must change more than the rate: a slower loop (cascade_pid's attitude loop at 250 Hz
# does not divide 100, 400 or 700 Hz; 700/3 Hz is no short decimal), the plant step against the 100 Hz log
# (70, 150 and 333 Hz are no whole number of 1 ms steps, nor is 1/100 s of their steps), the MPC's 0.1 s
# step (no whole number of 1/125 or 1/333 s periods).
@pytest.mark.parametrize("controller,rate_hz", [("cascade_pid", 100), ("cascade_pid", 400), ("geometric_se3", 250),
                                                ("underactuated_hinf", 200), ("cascade_pid", 70), ("cascade_pid", 700),
                                                ("geometric_se3", 150), ("underactuated_hinf", 125),
                                                ("underactuated_hinf", 333)])
def test_the_advice_loads_and_the_controller_then_runs_at_the_callers_rate(controller, rate_hz):
    # Following the advice is one step: the scenario with what it says loads (never a second refusal).
    with pytest.raises(ValueError) as refused:
        quadtrack.RotorPyController(scenario(controller=controller), rate_hz=rate_hz)
    assert "refused" not in str(refused.value)
    keys = advised(str(refused.value))
    # 400 Hz: cascade_pid's attitude loop (250 Hz) must divide the rate, the advice gives the fastest that
    # does (200 Hz), and quadtrack's plant step (1 ms) one that divides 2.5 ms
    if (controller, rate_hz) == ("cascade_pid", 400):
        assert keys == {"controller.cascade_pid.rate_hz": 400, "controller.cascade_pid.attitude_rate_hz": 200,
                        "simulation.dt_s": pytest.approx(0.0025 / 3, rel=1e-11)}
    if (controller, rate_hz) == ("underactuated_hinf", 125):  # the MPC step: 12 periods of 8 ms, nearest 0.1 s
        assert keys == {"controller.inner.rate_hz": 125, "controller.outer.dt_s": pytest.approx(0.096, rel=1e-12)}
    if (controller, rate_hz) == ("cascade_pid", 70):  # 1/1400 s divides both 1/70 s and the log's 1/100 s
        assert keys["simulation.dt_s"] == pytest.approx(1 / 1400, rel=1e-11)
    adapter = quadtrack.RotorPyController(scenario(controller=controller, **keys), rate_hz=rate_hz)
    assert adapter.period_s == pytest.approx(1.0 / rate_hz, rel=1e-12)


@pytest.mark.parametrize("controller", ["geometric_se3", "underactuated_hinf", "cascade_pid"])
@pytest.mark.parametrize("rate_hz", [33.3333333, 322.58064516, 1234.5678])
def test_a_rate_no_short_step_and_the_log_share_is_advised_keys_that_load(controller, rate_hz):
    # Periods that no short decimal step and the 10 ms log period divide to the loader's 1e-9 (the exact
    # common step of 1/1234.5678 s and 0.01 s is about 1.6e-9 s): the advice never names a step the loader
    # refuses (it advised ~3e-11 s). It either moves the log period and the duration to whole numbers of
    # the step that divides the period, and following it loads and runs at the caller's rate, or it says
    # plainly that no setting exists and names rates that need none.
    with pytest.raises(ValueError) as refused:
        quadtrack.RotorPyController(scenario(controller=controller), rate_hz=rate_hz)
    message = str(refused.value)
    if message.count("no setting of quadtrack's own keys"):
        assert re.search(r"e\.g\. [0-9.e+-]+ Hz", message), message
        return
    keys = advised(message)
    assert keys.get("simulation.dt_s", 1e-3) >= 1e-6, message  # never the 3e-11 s step
    adapter = quadtrack.RotorPyController(scenario(controller=controller, **keys), rate_hz=rate_hz)
    assert adapter.period_s == pytest.approx(1.0 / rate_hz, rel=1e-11)
    # The plant step divides the period: a whole number of steps per controller update (to the loader's 1e-9).
    dt = adapter.scenario.to_dict()["simulation"]["dt_s"]
    assert adapter.period_s / dt == pytest.approx(round(adapter.period_s / dt), rel=1e-9)


def test_the_edges_of_the_rate_tolerance_and_bad_rates():
    # 1 % of the period either way is the Controller's own tolerance: 0.9 % passes, 1.1 % is refused
    quadtrack.RotorPyController(scenario(), rate_hz=1000 * 1.009)
    with pytest.raises(ValueError, match="geometric_se3.rate_hz: 1011"):
        quadtrack.RotorPyController(scenario(), rate_hz=1000 * 1.011)
    # a rate the paper's MPC period (0.1 s) is no whole number of: the advice moves the MPC step to the
    # nearest whole number of periods (and says so by its key)
    with pytest.raises(ValueError, match=r"inner.rate_hz: 125, controller.outer.dt_s: 0.096 in the scenario"):
        quadtrack.RotorPyController(scenario(controller="underactuated_hinf"), rate_hz=125)
    for bad in (0, -5, float("nan"), True, "100"):
        with pytest.raises(ValueError, match="rate_hz"):
            quadtrack.RotorPyController(scenario(), rate_hz=bad)


def test_bad_dicts_and_time_name_the_entry():
    adapter = quadtrack.RotorPyController(scenario())
    flat = circle_with_yaw_swing(0.0)
    state = {"x": flat["x"], "v": np.zeros(3), "q": [0, 0, 0, 1], "w": np.zeros(3)}
    with pytest.raises(ValueError, match="flat_output: yaw_ddot missing"):
        adapter.update(0.0, state, {k: v for k, v in flat.items() if k != "yaw_ddot"})
    with pytest.raises(ValueError, match="state: q is missing"):
        adapter.update(0.0, {k: v for k, v in state.items() if k != "q"}, flat)
    with pytest.raises(ValueError, match=r"state: q \(\[x, y, z, w\]\): got shape \(3,\)"):
        adapter.update(0.0, {**state, "q": [0, 0, 1]}, flat)
    adapter.update(0.0, state, flat)
    with pytest.raises(ValueError, match="time must advance"):
        adapter.update(0.0, state, flat)
    adapter.reset()  # a new start: the same time is fine again
    adapter.update(0.0, state, flat)


def test_times_rates_quaternions_and_rotor_vectors_outside_their_edges_are_refused_by_name():
    # Just outside each edge: a caller period beyond what a rate can be advised for (a step of 1e308 s or an
    # infinite time, a rate of 1e-320 Hz) is a ValueError naming it, not an OverflowError from the advice;
    # a q off unit norm by more than 1e-3 (a scaled or zero q, or NaN) is refused, 1e-4 off is RotorPy's
    # integration drift and taken; to_table_order takes exactly four finite numbers.
    flat = circle_with_yaw_swing(0.0)
    state = {"x": flat["x"], "v": np.zeros(3), "q": [0, 0, 0, 1], "w": np.zeros(3)}
    for t_next in (1e308, float("inf")):
        adapter = quadtrack.RotorPyController(scenario())
        adapter.update(0.0, state, flat)
        with pytest.raises(ValueError, match=r"the caller steps every .* s, outside \[1e-06, 1000\] s"):
            adapter.update(t_next, state, flat)
    with pytest.raises(ValueError, match=r"rate_hz = 1e-320: expected a rate in Hz in \[0.001, 1e\+06\]"):
        quadtrack.RotorPyController(scenario(), rate_hz=1e-320)
    adapter = quadtrack.RotorPyController(scenario())
    for q in ([0, 0, 0, 2], [0, 0, 0, 1.0011], [0, 0, 0, 0], [0, 0, 0, float("nan")]):
        with pytest.raises(ValueError, match=r"state: q = .* not 1 \(within 0.001\)"):
            adapter.update(0.0, {**state, "q": q}, flat)
    adapter.update(0.0, {**state, "q": [0, 0, 0, 1.0001]}, flat)  # within the drift RotorPy leaves
    for bad in ([5.0], [1, 2, 3], [1, 2, 3, float("nan")]):
        with pytest.raises(ValueError, match="to_table_order"):
            adapter.to_table_order(bad)
    assert adapter.to_table_order([1, 2, 3, 4]).shape == (4,)
