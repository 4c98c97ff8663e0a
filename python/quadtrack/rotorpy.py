"""A quadtrack controller behind RotorPy's controller interface.

RotorPy (github.com/spencerfolk/rotorpy) calls a controller as ``control = controller.update(t, state,
flat_output)`` once per simulation step (its ``Environment`` at ``sim_rate``), with its own dicts:

* ``state``: ``x`` position [m], ``v`` velocity [m/s] (inertial), ``q`` the attitude as a unit
  quaternion **[x, y, z, w]** (scalar last, body to inertial), ``w`` body rates [rad/s]; other keys
  (``wind``, ``rotor_speeds``) are ignored.
* ``flat_output``: ``x``, ``x_dot``, ``x_ddot``, ``x_dddot``, ``x_ddddot`` (position [m] and its first four
  derivatives), ``yaw`` [rad], ``yaw_dot`` [rad/s], ``yaw_ddot`` [rad/s^2]: every RotorPy trajectory gives
  all eight, and so must the caller here (a missing one is an error, never a zero feed-forward).

:class:`RotorPyController` answers with RotorPy's control dict, so a RotorPy ``Multirotor`` flies it
under any of the abstractions the dict serves:

* ``cmd_motor_speeds`` [rad/s] and ``cmd_motor_thrusts`` [N]: the scenario allocator's rotor commands
  (quadtrack's priority allocation: yaw gives way before roll and pitch), in **RotorPy's rotor order**
  (below). ``cmd_motor_speeds`` is None without the speed model (a table without thrust
  coefficients), both are None in wrench mode.
* ``cmd_thrust`` [N]: the controller's collective thrust request U1 (before the allocator).
* ``cmd_moment`` [N m]: the controller's body torque request tau_B (before the allocator).
* ``cmd_q``: the attitude setpoint the controller gave its attitude loop, [phi_d theta_d psi_d] as ZYX
  Euler angles (docs/conventions.md) turned into a unit quaternion **[x, y, z, w]** with w >= 0.

Rotor order. For a scenario whose rotor table is, rotor for rotor, the table of a vehicle preset taken
from RotorPy (its source names RotorPy: crazyflie2, hummingbird and quad450 today), the table already
lists the rotors in the order of RotorPy's parameter file, so the commands keep it. Any other table
(paper_rotors, the ``layout: x|plus`` shorthand, a table of your own) is ordered **by position**, as
RotorPy's quad-x files number theirs: rotor 1 is the first rotor met turning clockwise (seen from above)
from the front-left diagonal (azimuth +45 deg, itself included), then on clockwise. Given ``quad_params``
(the RotorPy vehicle's parameter dict), the rotors are instead matched to its ``rotor_pos`` by azimuth,
and its ``rotor_directions`` must then equal the table's spins rotor for rotor (a rotor spinning the
other way would reverse the yaw torque): a mismatch raises ``ValueError``. :attr:`rotor_order` gives
the table index behind each RotorPy rotor.

Rate. The controller runs at its scenario's rate only (its integrators and slower loops are scheduled
by that period). The caller's rate is ``rate_hz`` when given (checked at construction), else read from
the first two calls' times, and every later step is checked too; a rate other than the controller's
(beyond 1 % of its period) raises ``ValueError`` naming the scenario key to set, e.g. ``set
controller.inner.rate_hz: 100`` (with every key that must change with it: cascade_pid's
``attitude_rate_hz`` and ``position_rate_hz``, the MPC step ``controller.outer.dt_s``, and quadtrack's own
plant step ``simulation.dt_s``, which must divide the new period, the log period and the sensors' delay),
checked by loading the scenario with them, so that following the advice is one step, not a second refusal.
"""
from __future__ import annotations

import functools
import math
from fractions import Fraction
import numbers
from typing import Any, Mapping, Optional

import numpy as np

from . import _core

#: RotorPy's flat-output keys and the quadtrack setpoint key each becomes.
FLAT_OUTPUT_KEYS: tuple[tuple[str, str], ...] = (
    ("x", "position_m"), ("x_dot", "velocity_mps"), ("x_ddot", "acceleration_mps2"), ("x_dddot", "jerk_mps3"),
    ("x_ddddot", "snap_mps4"), ("yaw", "yaw_rad"), ("yaw_dot", "yaw_rate_radps"),
    ("yaw_ddot", "yaw_acceleration_radps2"))
#: RotorPy's state keys the controller reads (others are ignored).
STATE_KEYS: tuple[str, ...] = ("x", "v", "q", "w")

# The same tolerance on the caller's step as quadtrack's Controller allows (1 % of the period).
_PERIOD_TOLERANCE = 0.01
# The caller rates a controller can be advised about (a period of 1 µs to 1000 s); outside, the rate is
# refused as it is.
_MIN_RATE_HZ, _MAX_RATE_HZ = 1e-3, 1e6
# RotorPy integrates q and renormalises it: the module's one rule for a quaternion (refused off unit norm
# by more than this, normalised within) takes its drift and refuses a q that is not unit at all.
_QUATERNION_NORM_TOLERANCE = _core.quaternion_norm_tolerance
# Matching a quad_params rotor to a table rotor by azimuth: within 1 deg (a RotorPy file and a quadtrack
# table of the same vehicle agree to rounding; a 90 deg layout difference is far outside).
_AZIMUTH_TOLERANCE_RAD = math.radians(1.0)


def euler_zyx_to_quaternion_xyzw(euler_rad) -> np.ndarray:
    """[phi, theta, psi] (ZYX Euler: R = Rz(psi) Ry(theta) Rx(phi), body to inertial) as the unit
    quaternion [x, y, z, w] of the same rotation, w >= 0."""
    phi, theta, psi = (0.5 * float(a) for a in euler_rad)
    cr, sr, cp, sp, cy, sy = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    q = np.array([sr * cp * cy - cr * sp * sy,
                  cr * sp * cy + sr * cp * sy,
                  cr * cp * sy - sr * sp * cy,
                  cr * cp * cy + sr * sp * sy])
    return -q if q[3] < 0 else q


def _azimuth(xy) -> float:
    return math.atan2(float(xy[1]), float(xy[0]))


def _clockwise_from_front_left(azimuth: float) -> float:
    """The angle [0, 2 pi) turned clockwise (seen from above, z up) from azimuth +45 deg to ``azimuth``."""
    return (math.pi / 4 - azimuth) % (2 * math.pi)


def order_by_position(positions_m) -> list[int]:
    """Table indices in RotorPy's quad-x numbering by position: the rotor at or first clockwise from the
    front-left diagonal, then on clockwise (seen from above; body x forward, y left, z up)."""
    keys = [_clockwise_from_front_left(_azimuth(p)) for p in positions_m]
    order = sorted(range(len(keys)), key=lambda i: keys[i])
    for a, b in zip(order, order[1:]):
        if abs(keys[a] - keys[b]) < 1e-12:
            raise ValueError(f"RotorPyController: rotors {a + 1} and {b + 1} of the table sit at the same azimuth "
                             f"({math.degrees(_azimuth(positions_m[a])):.6g} deg): no position order exists")
    return order


@functools.lru_cache(maxsize=None)
def _rotorpy_presets_tables() -> tuple[tuple[str, list, list], ...]:
    """(name, positions, directions) of every preset whose source is RotorPy, as a scenario loads it."""
    from . import Controller, load_scenario

    out = []
    for name, source in _core.preset_sources():
        if "github.com/spencerfolk/rotorpy" not in source:
            continue
        s = load_scenario({"vehicle": {"preset": name}}, require_reference=False)
        pos, direction, _ = Controller(s)._core.rotor_table()
        out.append((name, pos, direction))
    return tuple(out)


class RotorPyController:
    """A scenario's quadtrack controller with RotorPy's ``update(t, state, flat_output)``.

    ``scenario``: a :class:`quadtrack.Scenario`, a path, YAML text or a dict (its ``reference`` may be
    left out: RotorPy's trajectory brings the setpoints). ``rate_hz``: the rate RotorPy calls at (its
    ``Environment``'s ``sim_rate``), checked now; None reads it from the first two calls. ``quad_params``:
    the RotorPy vehicle's parameter dict, to order the rotors as its ``rotor_pos`` and check its spins
    (see the module's docstring). Raises ``ValueError`` for a rate the controller does not run at or rotors
    that do not match ``quad_params``; :class:`quadtrack.ConfigError` for an invalid scenario.

    The first update resets the controller at the state and time it is given (RotorPy starts at t = 0);
    :meth:`reset` makes the next update start again. Attributes: :attr:`controller` (the
    :class:`quadtrack.Controller` it drives), :attr:`rotor_order`, :attr:`rotor_directions`,
    :attr:`law_failure`.
    """

    def __init__(self, scenario: Any, rate_hz: Optional[float] = None, quad_params: Optional[Mapping[str, Any]] = None):
        from . import make_controller

        self.controller = make_controller(scenario)
        self.scenario = self.controller.scenario
        self.period_s: float = self.controller.period_s
        self.rotor_order: Optional[list[int]] = None
        self.rotor_order_rule = "wrench mode: no rotors"
        self.rotor_directions: Optional[np.ndarray] = None
        if self.controller._core.rotors:
            self._order_rotors(quad_params)
        elif quad_params is not None:
            raise ValueError("RotorPyController: quad_params given, but the scenario flies in wrench mode "
                             "(plant.actuator.mode: wrench): it has no rotors to match; set plant.actuator.mode: rotors")
        if rate_hz is not None:
            if (isinstance(rate_hz, bool) or not isinstance(rate_hz, numbers.Real) or not math.isfinite(rate_hz)
                    or not _MIN_RATE_HZ <= rate_hz <= _MAX_RATE_HZ):
                raise ValueError(f"RotorPyController: rate_hz = {rate_hz!r}: expected a rate in Hz in "
                                 f"[{_MIN_RATE_HZ:g}, {_MAX_RATE_HZ:g}]")
            self._check_period(1.0 / float(rate_hz), f"rate_hz = {rate_hz!r}")
        self.law_failure: Optional[str] = None
        self._t_last: Optional[float] = None

    # -- rotors ---------------------------------------------------------------------------------------

    def _order_rotors(self, quad_params: Optional[Mapping[str, Any]]) -> None:
        pos, direction, _ = self.controller._core.rotor_table()
        if quad_params is not None:
            self.rotor_order = self._order_by_quad_params(pos, direction, quad_params)
            self.rotor_order_rule = "matched by azimuth to quad_params['rotor_pos']"
        else:
            same = [name for name, p, d in _rotorpy_presets_tables() if p == pos and d == direction]
            if same:
                self.rotor_order = list(range(len(pos)))
                self.rotor_order_rule = f"the table of the {same[0]} preset, in its RotorPy source's order"
            else:
                self.rotor_order = order_by_position(pos)
                self.rotor_order_rule = "by position, clockwise from the front-left diagonal"
        self.rotor_directions = np.array([direction[i] for i in self.rotor_order])

    @staticmethod
    def _order_by_quad_params(pos, direction, quad_params: Mapping[str, Any]) -> list[int]:
        try:
            rotorpy_pos = [np.asarray(v, float) for v in dict(quad_params["rotor_pos"]).values()]
            rotorpy_dir = [int(d) for d in np.asarray(quad_params["rotor_directions"]).reshape(-1)]
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError("RotorPyController: quad_params: expected RotorPy's vehicle dict with rotor_pos "
                             f"(a dict of 3-vectors) and rotor_directions ({e})") from None
        if len(rotorpy_pos) != len(pos) or len(rotorpy_dir) != len(pos):
            raise ValueError(f"RotorPyController: quad_params has {len(rotorpy_pos)} rotor_pos and {len(rotorpy_dir)} "
                             f"rotor_directions; the scenario's table has {len(pos)} rotors")
        order = []
        for k, p in enumerate(rotorpy_pos):
            gaps = [abs(math.remainder(_azimuth(p) - _azimuth(q), 2 * math.pi)) for q in pos]
            i = int(np.argmin(gaps))
            if gaps[i] > _AZIMUTH_TOLERANCE_RAD or i in order:
                raise ValueError(f"RotorPyController: quad_params rotor_pos entry {k + 1} {p.tolist()} is at azimuth "
                                 f"{math.degrees(_azimuth(p)):.6g} deg; no rotor of the scenario's table is there "
                                 f"(table positions {pos}): a different layout")
            if direction[i] != rotorpy_dir[k]:
                raise ValueError(f"RotorPyController: the rotor at {pos[i]} spins {direction[i]:+d} in the scenario's "
                                 f"table (rotor {i + 1}) but {rotorpy_dir[k]:+d} in quad_params rotor_directions entry "
                                 f"{k + 1}: the yaw torque would be reversed (layout: x numbers and spins its rotors "
                                 "unlike RotorPy's quad-x files; give the vehicle's own table as plant.actuator.rotors)")
            order.append(i)
        return order

    # -- rate -----------------------------------------------------------------------------------------

    def _rate_advice(self, caller_period_s: float) -> str:
        """``set KEY: VALUE`` (and any key that must change with it) for the controller to run at the
        caller's period, checked by loading the scenario with them."""
        from . import ConfigError, controllers

        rate = 1.0 / caller_period_s
        shown = f"{rate:.12g}"  # as every value of the advice: 12 digits (322.58064516 Hz whole)
        entry = next((c for c in controllers() if c["name"] == self.scenario.controller), None)
        parameters = [p["key"] for p in (entry or {}).get("parameters", [])]
        keys = [k for k in parameters if k.endswith("rate_hz")]
        values = self.scenario.to_dict()

        def value(key):
            v: Any = values
            for part in key.split("."):
                v = v.get(part) if isinstance(v, dict) else None
            return v

        main = [k for k in keys if value(k) is not None and abs(1.0 / float(value(k)) - self.period_s) <= 1e-12 * self.period_s]
        if not main:
            return ("set the scenario controller's update rate to " + shown + " Hz (controller.type: "
                    + self.scenario.controller + ")")
        overrides = {main[0]: float(shown)}
        # A value written to 12 digits, as the advice prints it (a loop rate of 700/3 Hz divides 700 Hz to
        # 1e-12, well inside the loader's 1e-9).
        def twelve(x: float) -> float:
            return float(f"{x:.12g}")

        # A slower loop that must divide the rate (cascade_pid's attitude and position loops): the fastest
        # rate at most its present one that divides the new rate.
        for k in keys:
            if k != main[0] and k.endswith("_rate_hz") and value(k) is not None:
                ratio = rate / float(value(k))
                if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
                    overrides[k] = twelve(rate / math.ceil(ratio))
        # A slower loop set by its period that must be a whole number of the new periods (the MPC step
        # controller.outer.dt_s of the H-infinity cascades): the nearest whole number of them, at least one.
        for k in parameters:
            if k.endswith(".dt_s") and value(k) is not None:
                ratio = float(value(k)) / caller_period_s
                if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
                    overrides[k] = twelve(max(1, round(ratio)) * caller_period_s)
        # quadtrack's own plant step (its runs and Env; not RotorPy's) must divide the new period, and the log
        # period, the sensors' delay and the duration must be whole numbers of it, each as the loader checks
        # it (to 1e-9 of the ratio; here to 1e-10, so that the 12 digits printed keep it inside). The longest
        # step at most the present one that does is advised; where none does within 64 times more steps (a
        # rate such as 1234.5678 Hz, whose period no short step and the 10 ms log period share), the step
        # that divides the period is kept and the log period, the delay and the duration are moved to the
        # nearest whole number of steps, each said by its key.
        dt = value("simulation.dt_s")
        if dt is not None:
            overrides.update(self._plant_step_advice(float(shown), float(dt), value))
        text = ", ".join(f"{k}: {v:.12g}" for k, v in overrides.items())
        try:
            self.scenario.with_overrides(overrides)
        except ConfigError as e:
            if dt is None:
                return f"set {text} (the scenario with that alone is refused: {e})"
            return (f"no setting of quadtrack's own keys this adapter knows makes {shown} Hz load (the scenario with "
                    f"{text} is refused: {e}); rates whose period is a whole number of simulation.dt_s = "
                    f"{float(dt):.12g} s that divides the log period, e.g. "
                    f"{self._nearby_rates(caller_period_s, float(dt), value)}, need no other key: set the rate")
        return f"set {text}"

    @staticmethod
    def _plant_step_advice(rate_hz: float, dt: float, value) -> dict:
        """The simulation keys to set for the controller period 1/rate_hz (empty when none must change)."""
        period = 1.0 / rate_hz
        log = 1.0 / float(value("simulation.log_rate_hz"))
        delay = float(value("sensors.delay_s") or 0.0)
        duration = float(value("duration_s"))

        def whole(x: float) -> bool:
            return round(x) >= 1 and abs(x - round(x)) <= 1e-10 * max(1.0, x)

        def fits(step: float) -> bool:
            return (whole(period / step) and whole(log / step) and (delay == 0 or whole(delay / step))
                    and whole(duration / step) and duration / step <= 1e8 and delay / step <= 1e6)

        if fits(dt):
            return {}
        # The longest step at most the present one (to 1e-6 of it: 1/33.3333333 s in 30 steps of 1 ms).
        first = max(1, math.ceil(period / dt - 1e-6))
        for k in range(first, first + min(64 * first, 4096)):
            if fits(period / k):
                return {"simulation.dt_s": float(f"{period / k:.12g}")}
        step = period / first
        out = {} if whole(step / dt) and round(step / dt) == 1 else {"simulation.dt_s": float(f"{step:.12g}")}
        if not whole(log / step):
            out["simulation.log_rate_hz"] = float(f"{1.0 / (max(1, round(log / step)) * step):.12g}")
        if delay and not whole(delay / step):
            out["sensors.delay_s"] = float(f"{max(1, round(delay / step)) * step:.12g}")
        if not whole(duration / step):
            out["duration_s"] = float(f"{max(1, round(duration / step)) * step:.12g}")
        return out

    def _nearby_rates(self, caller_period_s: float, dt: float, value) -> str:
        """The rates next to the caller's whose period is a whole number of the plant step `dt` and divides
        the log period (so that they need no simulation key), as text."""
        log = 1.0 / float(value("simulation.log_rate_hz"))
        n = caller_period_s / dt
        rates = []
        for m in sorted({max(1, math.floor(n)), max(1, math.ceil(n))}):
            # the nearest whole number of steps up and down whose multiple is the log period
            for k in range(m, 0, -1) if m <= n else range(m, m + 1000):
                ratio = log / (k * dt)
                if abs(ratio - round(ratio)) <= 1e-10 * max(1.0, ratio) and round(ratio) >= 1:
                    rates.append(1.0 / (k * dt))
                    break
        return " or ".join(f"{r:.12g} Hz" for r in sorted(set(rates))) or f"{1.0 / log:.12g} Hz (the log rate)"

    def _check_period(self, caller_period_s: float, what: str) -> None:
        if not 1.0 / _MAX_RATE_HZ <= caller_period_s <= 1.0 / _MIN_RATE_HZ:  # no rate to advise: say what it is
            raise ValueError(f"RotorPyController: {what}: the caller steps every {caller_period_s:.9g} s, outside "
                             f"[{1.0 / _MAX_RATE_HZ:g}, {1.0 / _MIN_RATE_HZ:g}] s; the {self.scenario.controller} "
                             f"controller runs every {self.period_s:.9g} s and only at that rate")
        if abs(caller_period_s - self.period_s) > _PERIOD_TOLERANCE * self.period_s:
            raise ValueError(
                f"RotorPyController: {what}: the caller steps every {caller_period_s:.9g} s "
                f"({1.0 / caller_period_s:.9g} Hz), but the {self.scenario.controller} controller runs every "
                f"{self.period_s:.9g} s ({1.0 / self.period_s:.9g} Hz) and only at that rate: "
                f"{self._rate_advice(caller_period_s)} in the scenario (or step RotorPy at "
                f"sim_rate={1.0 / self.period_s:.9g})")

    # -- the interface --------------------------------------------------------------------------------

    def reset(self) -> None:
        """The next :meth:`update` starts the controller again (integral states zeroed) at its state and time."""
        self._t_last = None

    def update(self, t: float, state: Mapping[str, Any], flat_output: Mapping[str, Any]) -> dict:
        """RotorPy's controller update: the control dict for ``state`` at time ``t`` [s] tracking
        ``flat_output`` (the module's docstring gives every key and unit)."""
        from . import _numbers, _time

        t = _time(t, "RotorPyController.update")
        if not isinstance(state, Mapping) or not isinstance(flat_output, Mapping):
            raise ValueError("RotorPyController.update(t, state, flat_output): state and flat_output are dicts "
                             f"(got {type(state).__name__} and {type(flat_output).__name__})")
        for key in STATE_KEYS:
            if key not in state:
                raise ValueError(f"RotorPyController.update: state: {key} is missing (RotorPy's state has x, v, q as "
                                 f"[x, y, z, w], w; got {', '.join(sorted(map(str, state)))})")
        q = _numbers(state["q"], 4, "RotorPyController.update: state: q ([x, y, z, w])")
        norm = math.sqrt(sum(float(c) * float(c) for c in q))
        if not abs(norm - 1.0) <= _QUATERNION_NORM_TOLERANCE:  # NaN fails this too
            raise ValueError(f"RotorPyController.update: state: q = {list(map(float, q))} has norm {norm!r}, not 1 "
                             f"(within {_QUATERNION_NORM_TOLERANCE!r}): a unit quaternion [x, y, z, w] is expected")
        estimate = {"position_m": state["x"], "velocity_mps": state["v"],
                    "quaternion_wxyz": [q[3], q[0], q[1], q[2]],  # RotorPy's scalar-last to quadtrack's scalar-first
                    "body_rate_radps": state["w"]}
        missing = [k for k, _ in FLAT_OUTPUT_KEYS if k not in flat_output]
        if missing:
            raise ValueError(f"RotorPyController.update: flat_output: {', '.join(missing)} missing (RotorPy's flat "
                             f"output has {', '.join(k for k, _ in FLAT_OUTPUT_KEYS)})")
        setpoint = {ours: flat_output[theirs] for theirs, ours in FLAT_OUTPUT_KEYS}
        if self._t_last is None:
            self.controller.reset(estimate, t)
        else:
            step = t - self._t_last
            if step <= 0:
                raise ValueError(f"RotorPyController.update: t = {t!r} s does not come after the previous update's "
                                 f"{self._t_last!r} s: time must advance (call reset() to start again)")
            self._check_period(step, f"t = {t:.9g} s after {self._t_last:.9g} s")
        out = self.controller.update(estimate, t, setpoint)
        self._t_last = t
        self.law_failure = self.controller.law_failure
        control: dict[str, Any] = {
            "cmd_motor_speeds": None, "cmd_motor_thrusts": None,
            "cmd_thrust": float(out["U1_cmd"]),
            "cmd_moment": np.array([out["tau_body_x_cmd"], out["tau_body_y_cmd"], out["tau_body_z_cmd"]]),
            "cmd_q": euler_zyx_to_quaternion_xyzw(self.controller._core.euler_ref),
        }
        if self.rotor_order is not None:
            a = self.controller.last_allocation()
            control["cmd_motor_thrusts"] = a["rotor_thrust_cmd_n"][self.rotor_order]
            if a["rotor_speed_cmd_radps"] is not None:
                control["cmd_motor_speeds"] = a["rotor_speed_cmd_radps"][self.rotor_order]
        return control

    def to_table_order(self, rotorpy_ordered) -> np.ndarray:
        """Four rotor values in RotorPy's order back in the rotor table's (what :class:`quadtrack.Env`'s
        actions take)."""
        if self.rotor_order is None:
            raise ValueError("RotorPyController.to_table_order: the scenario flies in wrench mode: it has no rotors")
        from . import _numbers

        v = np.asarray(_numbers(rotorpy_ordered, len(self.rotor_order), "RotorPyController.to_table_order"), float)
        if not np.all(np.isfinite(v)):
            raise ValueError(f"RotorPyController.to_table_order: {v.tolist()}: expected finite numbers")
        out = np.empty(len(self.rotor_order))
        out[self.rotor_order] = v
        return out
