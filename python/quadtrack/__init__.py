"""quadtrack from Python: load scenarios, fly them, sweep them, and use their controllers in your own loop.

The functions here call the same C++ library as the ``quadtrack`` command line tool, so a result
obtained here is the CLI's result: ``run()`` gives the rows of trajectory.csv and the dict of
metrics.json, ``sweep()`` the tables of runs.csv and summary.json.

Units are SI throughout: metres, seconds, radians, newtons, newton-metres. Angles are ZYX Euler angles
[phi, theta, psi] (roll, pitch, yaw) unless a name says quaternion.

    import quadtrack
    s = quadtrack.load_scenario("scenarios/paper_helix.yaml", overrides={"plant.mass_scale": 1.4})
    r = quadtrack.run(s)
    print(r.status, r.metrics["ise"]["z"])
    r.trajectory["t"], r.trajectory["x"], r.trajectory["x_ref"]   # 1-D float64 numpy arrays
"""
from __future__ import annotations

import csv
import io
import json
import math
import numbers
import os
import threading
from typing import Any, Callable, Mapping, Optional

import numpy as np

from . import _core

__all__ = [
    "ConfigError", "Scenario", "Result", "Controller", "Env", "VectorEnv", "load_scenario", "run", "sweep",
    "make_controller", "controllers", "TRAJECTORY_COLUMNS", "COMMAND_COLUMNS", "STATE_COLUMNS",
]

#: The build's git description (git describe's long form: ``0.2.0-12-gabc1234``, ``-dirty`` when tracked
#: files differed from the commit; ``0.2.0-unknown`` when built outside git) and its commit.
describe = _core.describe
build_commit = _core.build_commit
#: The release with the git description as a PEP 440 local label: ``0.2.0+12.gabc1234.dirty``.
__version__ = _core.version + "+" + describe[len(_core.version) + 1:].replace("-", ".")

#: A scenario that cannot be loaded or run as given. A ``ValueError``; its message is the CLI's:
#: ``file:line:column: dotted.key: got VALUE, expected ...``.
ConfigError = _core.ConfigError

#: The columns of trajectory.csv, in order (the keys of ``Result.trajectory``).
TRAJECTORY_COLUMNS: tuple[str, ...] = tuple(_core.trajectory_columns.split(","))
#: The controller's command columns (what ``Controller.update`` returns): U1 [N], the generalised
#: torques tau_eta [N m] and the body torques tau_B [N m].
COMMAND_COLUMNS: tuple[str, ...] = tuple(c for c in TRAJECTORY_COLUMNS if c.endswith("_cmd"))
#: The 12 state columns, in order: position [m], Euler angles [rad], velocity [m/s], Euler rates [rad/s].
STATE_COLUMNS: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz",
                                  "phi_dot", "theta_dot", "psi_dot")
#: A quaternion attitude (a state dict's, the RotorPy adapter's ``q``) off unit norm by more than this is
#: refused, naming its key and norm; within it, it is normalised.
QUATERNION_NORM_TOLERANCE: float = _core.quaternion_norm_tolerance


# ---------------------------------------------------------------------------------------------------
# Scenarios


def _yaml_value(value: Any) -> str:
    """A Python value as the YAML text of a ``--set KEY=VALUE`` override."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)  # the shortest text that reads back to the same double
    return json.dumps(value, default=_json_default)  # strings quoted, lists and maps as flow YAML


def _scenario_from_yaml(text: str, source: str, has_reference: bool) -> "Scenario":
    """A pickled Scenario back (Scenario.__reduce__)."""
    return Scenario(_core.load_text(text, source, [], not has_reference))


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot put a {type(value).__name__} into a scenario")


def _overrides(overrides: Optional[Mapping[str, Any]]) -> list[str]:
    if not overrides:
        return []
    return [f"{key}={_yaml_value(value)}" for key, value in overrides.items()]


class Scenario:
    """A validated scenario: vehicle, plant, reference, controller, disturbances, sensors, simulation.

    Build one with :func:`load_scenario`, or from a dict with the YAML schema (docs/scenario.md): ``Scenario({"name": "hover", "reference": {"type": "hover"}, ...})``. Keys left out take
    their defaults, exactly as in a file. An invalid scenario raises :class:`ConfigError`.
    """

    def __init__(self, source: Mapping[str, Any] | "Scenario" | Any, overrides: Optional[Mapping[str, Any]] = None,
                 require_reference: bool = True):
        if isinstance(source, Scenario):
            self._core = source._core if not overrides else _core.load_text(
                source.to_yaml(), source.source, _overrides(overrides), not source.has_reference)
        elif isinstance(source, Mapping):
            text = json.dumps(dict(source), default=_json_default)  # JSON is YAML
            self._core = _core.load_text(text, "<dict>", _overrides(overrides), not require_reference)
        elif isinstance(source, _core.Scenario):
            self._core = source
        else:
            raise TypeError("Scenario(): expected a dict with the scenario schema (or use load_scenario for a file "
                            f"or YAML text), got {type(source).__name__}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], overrides: Optional[Mapping[str, Any]] = None) -> "Scenario":
        """The scenario a dict with the YAML schema describes."""
        return cls(data, overrides)

    def to_yaml(self) -> str:
        """The resolved scenario (every key, defaults filled in) as YAML: the scenario.yaml of a run."""
        return self._core.yaml()

    def __reduce__(self):
        # Pickled as its resolved YAML (which loads back to the same scenario, key for key), so that
        # ``multiprocessing.Pool().map(quadtrack.run, scenarios)`` works.
        return (_scenario_from_yaml, (self.to_yaml(), self.source, self.has_reference))

    def to_dict(self) -> dict:
        """The resolved scenario as a dict with the YAML schema (``Scenario(s.to_dict())`` is ``s``; for a
        scenario without a reference, ``Scenario(s.to_dict(), require_reference=False)``)."""
        import yaml  # python3-yaml; only needed here

        return yaml.safe_load(self.to_yaml())

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Scenario":
        """A copy with dotted keys set, as ``--set KEY=VALUE`` does: ``{"plant.mass_scale": 1.4}``."""
        return Scenario(self, overrides)

    @property
    def name(self) -> str:
        return self._core.name

    @property
    def controller(self) -> str:
        """``controller.type``: a name in :func:`controllers`."""
        return self._core.controller

    @property
    def duration_s(self) -> float:
        return self._core.duration_s

    @property
    def source(self) -> str:
        """The file (or ``<text>``, ``<dict>``) the scenario came from, as error messages name it."""
        return self._core.source

    @property
    def has_reference(self) -> bool:
        """False for a scenario loaded with ``require_reference=False`` and no ``reference``:
        :func:`make_controller` takes it (every update then brings its setpoint), and :class:`Env` and
        :class:`VectorEnv` fly its plant open loop; runs and sweeps refuse it."""
        return self._core.reference_given

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, controller={self.controller!r}, duration_s={self.duration_s})"


def load_scenario(path_or_yaml_text: str | os.PathLike | Mapping[str, Any] | Scenario,
                  overrides: Optional[Mapping[str, Any]] = None, require_reference: bool = True) -> Scenario:
    """Loads and validates a scenario, as the CLI does.

    ``path_or_yaml_text`` is a file path, the YAML text itself (anything with a newline or a
    ``key: value``), a dict with the schema, or a Scenario. ``overrides`` maps dotted keys to values,
    like ``--set``: ``{"plant.mass_scale": 1.4, "controller.type": "baseline"}``.
    With ``require_reference=False`` the scenario may leave out ``reference``: a controller for your own
    loop whose every update brings its setpoint (:func:`make_controller`), or a plant flown open loop
    (:class:`Env`, :class:`VectorEnv`); runs and sweeps refuse such a scenario.
    Raises :class:`ConfigError` naming the file, line, key and value of the first problem.
    """
    optional = not require_reference
    if isinstance(path_or_yaml_text, (Scenario, Mapping)):
        return Scenario(path_or_yaml_text, overrides, require_reference)
    if isinstance(path_or_yaml_text, os.PathLike):
        return Scenario(_core.load_file(os.fspath(path_or_yaml_text), _overrides(overrides), optional))
    if not isinstance(path_or_yaml_text, str):
        raise TypeError(f"load_scenario(): expected a path, YAML text or a dict, got {type(path_or_yaml_text).__name__}")
    text = path_or_yaml_text
    # A one-line string naming a .yaml/.yml file is a path, whether or not it exists (a missing file is
    # an error naming it, never YAML text by accident); otherwise text is YAML when it looks like YAML.
    looks_like_path = "\n" not in text and text.rstrip().lower().endswith((".yaml", ".yml"))
    if not looks_like_path and not os.path.exists(text) and ("\n" in text or ": " in text or text.lstrip().startswith("{")):
        return Scenario(_core.load_text(text, "<text>", _overrides(overrides), optional))
    return Scenario(_core.load_file(text, _overrides(overrides), optional))


def _scenario(s: Any, require_reference: bool = True) -> Scenario:
    return s if isinstance(s, Scenario) else load_scenario(s, require_reference=require_reference)


# ---------------------------------------------------------------------------------------------------
# Runs and sweeps


class Result:
    """One finished run.

    Attributes:
        status: ``"ok"``, ``"diverged"`` or ``"controller_failed"`` (the controller rejected more than
            1 % of its updates); a failed run is a result, not an error.
        status_reason: why it did not end ok ("" when ok).
        outcome: the run's outcome in the words every page uses (docs/conventions.md, "Outcomes"):
            ``"settled"``, ``"bounded, not settled (max error X m)"``, ``"settling not observed"``, or
            the failure status. ``status == "ok"`` says only that the run ended, not that it tracked.
        metrics: the dict of metrics.json (ISE, IAE, RMSE, max |error| per state over the metrics
            window, saturated fraction, the plant flown, ``wall_time_s``).
        trajectory: the rows of trajectory.csv as a dict of 1-D float64 arrays keyed by
            :data:`TRAJECTORY_COLUMNS` (at ``simulation.log_rate_hz``, and the last row); ``None`` when
            the run was made with ``log=False``.
        scenario: the scenario flown.
    """

    def __init__(self, scenario: Scenario, metrics: dict, trajectory: Optional[dict]):
        self.scenario = scenario
        self.metrics = metrics
        self.trajectory = trajectory
        self.status: str = metrics["status"]
        self.status_reason: str = metrics["status_reason"]
        self.outcome: str = metrics["outcome"]

    def to_pandas(self):
        """The trajectory as a pandas DataFrame (needs pandas: ``apt-get install python3-pandas``)."""
        import pandas as pd

        if self.trajectory is None:
            raise ValueError("this run was made with log=False: it has no trajectory")
        return pd.DataFrame(self.trajectory)

    def __repr__(self) -> str:
        return f"Result(scenario={self.scenario.name!r}, outcome={self.outcome!r})"


def run(scenario: Scenario | str | os.PathLike | Mapping[str, Any], log: bool = True) -> Result:
    """Flies a scenario and returns its :class:`Result` (what ``quadtrack run`` writes).

    The simulation runs in C++ with the GIL released, so runs in several Python threads proceed in
    parallel. ``log=False`` keeps no trajectory (memory independent of the duration); the metrics are
    the same either way.
    """
    s = _scenario(scenario)
    metrics_text, rows = _core.run(s._core, bool(log))
    trajectory = {name: np.ascontiguousarray(rows[:, i]) for i, name in enumerate(TRAJECTORY_COLUMNS)} if log else None
    return Result(s, json.loads(metrics_text), trajectory)


def _runs_table(text: str) -> dict[str, np.ndarray]:
    reader = csv.reader(io.StringIO(text))
    header = next(reader)
    columns: list[list[str]] = [[] for _ in header]
    for row in reader:
        for i, field in enumerate(row):
            columns[i].append(field)
    table: dict[str, np.ndarray] = {}
    for name, values in zip(header, columns):
        if name == "index":
            table[name] = np.array([int(v) for v in values], dtype=np.int64)
        elif name in ("status", "status_reason"):
            table[name] = np.array(values, dtype=str)
        else:  # an empty cell is a run that was not flown (invalid_config): NaN
            table[name] = np.array([float(v) if v != "" else math.nan for v in values], dtype=np.float64)
    return table


def sweep(scenario: Scenario | str | os.PathLike | Mapping[str, Any], samples: Optional[int] = None,
          sampling: Optional[str] = None, seed: Optional[int] = None, threads: int = 2):
    """Runs the scenario's uncertainty campaign (its ``uncertainty`` section), as ``quadtrack sweep``.

    ``samples``, ``sampling`` (``"vertices"``, ``"lhs"``, ``"monte_carlo"``) and ``seed`` override the
    scenario's plan. Returns ``(runs, summary)``: ``runs`` is runs.csv as a dict of arrays (``index``,
    one column per sampled factor, ``status``, ``settled`` (1.0 when the run ended ok and its final
    window settled, 0.0 when not, NaN when that window held no row), ``settle_max_error_m``, ``ise_x`` … ``rmse_psi``, ``status_reason``; NaN for
    samples not flown), ``summary`` is the dict of summary.json. Bit-identical for any ``threads``.
    """
    s = _scenario(scenario)
    # The CLI's checks (--samples, --seed), from the same declarations: never a silent fallback.
    if samples is not None:
        _core.check_value("samples", "uncertainty.samples", samples)
    if seed is not None:
        _core.check_value("seed", "uncertainty.seed", seed)
    if sampling is not None and sampling not in ("vertices", "lhs", "monte_carlo"):
        raise ConfigError(f"sampling: got {sampling!r}, expected one of vertices|lhs|monte_carlo")
    # As the CLI's --threads: an integer in [1, 256] (a bool is not one, nor 2.0).
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, numbers.Integral) or not 1 <= threads <= 256:
        raise ConfigError(f"threads: got {threads!r}, expected an integer in [1, 256]")
    runs_text, summary_text = _core.sweep(s._core, -1 if samples is None else int(samples), sampling or "",
                                          -1 if seed is None else int(seed), int(threads))
    return _runs_table(runs_text), json.loads(summary_text)


def controllers() -> list[dict]:
    """The registered controllers (``quadtrack controllers --json``): name, summary, parameters."""
    return json.loads(_core.controllers_json())


# ---------------------------------------------------------------------------------------------------
# Controllers in your own loop


def _time(t: Any, what: str) -> float:
    """A time argument: a real number (not a bool, not a string that looks like one)."""
    import numbers
    if isinstance(t, bool) or not isinstance(t, numbers.Real):
        raise ValueError(f"{what}: t = {t!r}: expected a finite time in seconds (a number)")
    try:
        return float(t)
    except OverflowError:
        raise ValueError(f"{what}: t = {str(t)[:20]}...: expected a finite time in seconds") from None


def _numbers(value: Any, n: int, what: str) -> list[float]:
    """Exactly ``n`` real numbers, as the CLI takes them: a flat list or tuple of ints and floats (numpy
    scalars included) or a 1-D numeric array of length ``n`` (a single number where ``n`` is 1). Strings
    ("0", "1e3"), bools and other shapes (a (2, 6) array for 12 numbers) are refused with a ValueError
    that names ``what``; finiteness is checked where the numbers are used."""
    def refuse(why: str):
        raise ValueError(f"{what}: {why}: expected {n} number{'s' if n > 1 else ''}")
    if isinstance(value, (str, bytes)):
        refuse(f"got the string {value!r}")
    if isinstance(value, (list, tuple)):
        for i, x in enumerate(value):
            if isinstance(x, (bool, np.bool_, str, bytes)):
                refuse(f"entry {i} is {x!r}, not a number")
    try:
        a = np.asarray(value)
    except ValueError:  # a ragged nesting
        refuse("got a nested sequence of uneven lengths")
    if a.dtype.kind not in "iuf":
        refuse(f"got {a.dtype} values ({a.dtype.kind!r}), not numbers" if a.dtype != object
               else "got values that are not numbers")
    if not (a.shape == (n,) or (n == 1 and a.shape == ())):
        refuse(f"got shape {a.shape}")
    return a.astype(np.float64).reshape(-1).tolist()


def _vec(d: Mapping[str, Any], key: str, n: int = 3) -> list[float]:
    if key not in d:
        raise ValueError(f"state: {key} is missing (a state dict has {', '.join(sorted(d))})")
    return _numbers(d[key], n, f"state: {key}")


_EULER_KEYS = {"position_m", "velocity_mps", "euler_rad", "euler_rate_radps"}
_QUATERNION_KEYS = {"position_m", "velocity_mps", "quaternion_wxyz", "body_rate_radps"}
#: The quaternion's two accepted names: the order is in the name (RotorPy's ``q`` is scalar last, xyzw).
_QUATERNION_NAMES = ("quaternion_xyzw", "quaternion_wxyz")
#: Names that say "quaternion" without its order: refused, never guessed.
_UNORDERED_QUATERNION_NAMES = {"q", "quat", "quaternion", "attitude", "orientation", "rotation"}


def _length(value: Any) -> Optional[int]:
    """How many entries a list, tuple or 1-D array has (None for anything else)."""
    if isinstance(value, (list, tuple)):
        return len(value)
    if isinstance(value, np.ndarray) and value.ndim == 1:
        return int(value.shape[0])
    return None


def _refuse_unordered_quaternion(key: str, why: str):
    raise ValueError(f"state: {key}: {why}; a quaternion's order is not guessed: give it as quaternion_xyzw "
                     "(scalar last, RotorPy's state['q']) or quaternion_wxyz (scalar first), with body_rate_radps")


def _state12(state: Any) -> list[float]:
    """A state dict (Euler or quaternion form), or 12 numbers in STATE_COLUMNS order."""
    if isinstance(state, Mapping):
        # A 4-vector under a name that does not give its order (q, quaternion, ... or a 4-long euler_rad)
        # is refused naming the key: read in the wrong order it would be a wrong attitude without a word.
        for key in state:
            if key in _QUATERNION_NAMES:
                continue
            if key in _UNORDERED_QUATERNION_NAMES or "quat" in str(key).lower():
                _refuse_unordered_quaternion(key, "a quaternion under a name that does not say its order")
            if key == "euler_rad" and _length(state[key]) == 4:
                _refuse_unordered_quaternion(key, "4 numbers, not the 3 Euler angles [phi, theta, psi]")
        given = [name for name in _QUATERNION_NAMES if name in state]
        if len(given) == 2:
            raise ValueError("state: quaternion_xyzw and quaternion_wxyz both given: expected one of them")
        keys = set(state)
        if given == ["quaternion_xyzw"]:
            keys = (keys - {"quaternion_xyzw"}) | {"quaternion_wxyz"}
        if keys != _EULER_KEYS and keys != _QUATERNION_KEYS:
            raise ValueError(f"state: got the keys {sorted(state)}; expected either {sorted(_EULER_KEYS)} or "
                             f"{sorted(_QUATERNION_KEYS - {'quaternion_wxyz'})} with one of quaternion_xyzw "
                             "(RotorPy's order) or quaternion_wxyz")
        if "euler_rad" in state:
            return (_vec(state, "position_m") + _vec(state, "euler_rad") + _vec(state, "velocity_mps")
                    + _vec(state, "euler_rate_radps"))
        key = given[0] if given else "quaternion_wxyz"
        if key == "quaternion_xyzw":
            x, y, z, w = _vec(state, "quaternion_xyzw", 4)
            q_wxyz = [w, x, y, z]
        else:
            q_wxyz = _vec(state, "quaternion_wxyz", 4)
        # Refused off unit norm by more than QUATERNION_NORM_TOLERANCE (naming the key given and the norm),
        # normalised within it: the module's one rule, in _core.
        return _core.state_from_quaternion(_vec(state, "position_m"), _vec(state, "velocity_mps"), q_wxyz,
                                           _vec(state, "body_rate_radps"), key)
    return _numbers(state, 12, f"state (a dict, or 12 numbers: {', '.join(STATE_COLUMNS)})")


_SETPOINT_KEYS = (("position_m", 3), ("velocity_mps", 3), ("acceleration_mps2", 3), ("jerk_mps3", 3),
                  ("snap_mps4", 3), ("yaw_rad", 1), ("yaw_rate_radps", 1), ("yaw_acceleration_radps2", 1))


def _setpoint18(setpoint: Mapping[str, Any]) -> list[float]:
    unknown = set(setpoint) - {key for key, _ in _SETPOINT_KEYS}
    if unknown:  # a misspelt key would be a zero feed-forward without a word
        raise ValueError(f"setpoint: unknown key{'s' if len(unknown) > 1 else ''} {sorted(unknown)}; expected "
                         f"{', '.join(key for key, _ in _SETPOINT_KEYS)}")
    out: list[float] = []
    for key, n in _SETPOINT_KEYS:
        if key not in setpoint:
            if key == "position_m":
                raise ValueError("setpoint: position_m is required")
            out += [0.0] * n
        else:
            out += _numbers(setpoint[key], n, f"setpoint: {key}")
    return out


def _setpoint_dict(v: list[float]) -> dict:
    d: dict[str, Any] = {}
    i = 0
    for key, n in _SETPOINT_KEYS:
        d[key] = np.array(v[i:i + n]) if n > 1 else v[i]
        i += n
    return d


class Controller:
    """A scenario's controller, to call from your own simulator (e.g. RotorPy's).

    Call :meth:`reset` once, then :meth:`update` every :attr:`period_s` seconds with the estimated
    state. The controller owns its integral states and schedules its slower loops (the MPC) by time,
    so an update that comes more than 1 % of the period early or late (or with time going backwards)
    raises ``ValueError`` naming both periods; the first update after :meth:`reset` may come at the
    reset's time or one period later. With ``allocate=True`` (the default) each command also goes
    through the scenario's allocator at the estimated attitude, and what it had to give up is reported
    back to the controller (its anti-windup), as in quadtrack's own runs; :meth:`last_allocation` gives
    the rotor thrusts and speeds in the rotor table's order.
    """

    def __init__(self, scenario: Scenario, allocate: bool = True):
        self.scenario = scenario
        self._core = _core.Controller(scenario._core, bool(allocate))
        #: Non-None when the law cannot continue from the last estimate (e.g. |theta| reached pi/2).
        self.law_failure: Optional[str] = None
        #: True when the last update was rejected (a non-finite estimate, setpoint or result, e.g. a setpoint
        #: that needs no upward thrust): its command is the last good one, held (metrics.json's rejected_updates).
        self.input_rejected: bool = False

    @property
    def period_s(self) -> float:
        """The update period [s]."""
        return self._core.period_s

    @property
    def name(self) -> str:
        return self._core.name

    def reset(self, state: Any, t: float = 0.0) -> None:
        """Starts from ``state`` at time ``t`` [s] (integral states zeroed, slower loops due)."""
        self._core.reset(_state12(state), _time(t, "reset"))
        self.law_failure = None
        self.input_rejected = False

    def update(self, state: Any, t: float, setpoint: Optional[Mapping[str, Any]] = None) -> dict:
        """One control update at time ``t`` [s].

        ``state``: a dict with ``position_m``, ``velocity_mps`` and ``euler_rad`` + ``euler_rate_radps``
        (or a quaternion + ``body_rate_radps``), 3-arrays in SI units (inertial position and velocity,
        ZYX Euler angles, body rates). The quaternion (body to inertial) is named by its order:
        ``quaternion_xyzw`` (scalar last, RotorPy's ``state["q"]``) or ``quaternion_wxyz`` (scalar first);
        any other 4-vector (``q``, ``quaternion``, a 4-long ``euler_rad``) raises ValueError naming it. ``setpoint``: None to track the scenario's reference, or
        a dict with ``position_m`` [m] and optionally ``velocity_mps``, ``acceleration_mps2``,
        ``jerk_mps3``, ``snap_mps4``, ``yaw_rad``, ``yaw_rate_radps``, ``yaw_acceleration_radps2``
        (missing ones are 0; a predicting controller extrapolates them over its horizon).

        Returns a dict with the :data:`COMMAND_COLUMNS` (U1_cmd [N], tau_phi/theta/psi_cmd [N m]
        generalised torques, tau_body_x/y/z_cmd [N m]) and ``setpoint``, the setpoint used. When the
        controller rejects the update, the command is the last good one held and :attr:`input_rejected` is True.
        """
        cmd, sp, failure, rejected = self._core.update(_state12(state), _time(t, "update"),
                                                       None if setpoint is None else _setpoint18(setpoint))
        self.law_failure = failure or None
        self.input_rejected = bool(rejected)
        out: dict[str, Any] = dict(zip(COMMAND_COLUMNS, cmd))
        out["setpoint"] = _setpoint_dict(sp)
        return out

    def last_allocation(self) -> dict:
        """The last allocation (``allocate=True``), in the rotor table's order (``quadtrack presets
        --json``; docs/ROTOR_FLIGHT.md, "Rotor tables"): ``rotor_thrust_cmd_n`` [N] (rotors mode), ``rotor_speed_cmd_radps``
        [rad/s] (the speed model, else None: f_i = k_F,i w_i^2), ``rotor_direction`` (+1: the rotor's
        drag torque on the body along +z_B, spinning clockwise seen from above, as RotorPy's
        ``rotor_directions``), ``rotor_position_m`` (body frame, x forward, y left, z up), and the flags
        ``saturated``, ``thrust_limited``, ``roll_pitch_limited``, ``yaw_limited``. In wrench mode the rotor
        entries are None. Raises ``ValueError`` before the first update after :meth:`reset` (or with
        ``allocate=False``): there is nothing allocated to report."""
        f, saturated, thrust, roll_pitch, yaw = self._core.last_allocation()
        flags = {"saturated": saturated, "thrust_limited": thrust, "roll_pitch_limited": roll_pitch, "yaw_limited": yaw}
        if not self._core.rotors:  # wrench mode: no rotors to report
            return {"rotor_thrust_cmd_n": None, "rotor_speed_cmd_radps": None, "rotor_direction": None,
                    "rotor_position_m": None, **flags}
        pos, direction, kf = self._core.rotor_table()
        speeds = (np.sqrt(np.maximum(np.array(f), 0.0) / np.array(kf)) if all(k > 0 for k in kf) else None)
        return {"rotor_thrust_cmd_n": np.array(f), "rotor_speed_cmd_radps": speeds,
                "rotor_direction": np.array(direction), "rotor_position_m": np.array(pos), **flags}


def make_controller(scenario: Scenario | str | os.PathLike | Mapping[str, Any], allocate: bool = True) -> Controller:
    """The scenario's controller (its type, nominal model and parameters) for your own loop. The
    scenario may leave out ``reference`` when every :meth:`Controller.update` brings its setpoint."""
    return Controller(_scenario(scenario, require_reference=False), allocate)


# ---------------------------------------------------------------------------------------------------
# A stepping simulator with the Gymnasium API shape


def _position_reward(obs: np.ndarray, info: dict) -> float:
    """-|xi - xi_d|^2 * period: summed over an episode, minus the position ISE (rectangle rule). NaN
    (unavailable, never a made-up reference) for a scenario without a reference."""
    if info["position_ref"] is None:
        return math.nan
    e = obs[0:3] - info["position_ref"]
    return -float(e @ e) * info["period_s"]


try:  # registered as a gymnasium.Env when gymnasium is installed; plain otherwise (Debian has none)
    import gymnasium as _gym
    _EnvBase: type = _gym.Env
except ImportError:  # pragma: no cover - depends on the machine
    _gym = None
    _EnvBase = object


class Env(_EnvBase):
    """The scenario's plant as a stepping simulator: ``reset()`` and ``step(action)``, Gymnasium-style.

    One step applies ``action`` for one controller period (the scenario's controller period,
    :attr:`period_s`), integrating the plant with its disturbances, wind and actuator exactly as
    quadtrack's runs do, so stepping with :meth:`controller_action` reproduces :func:`run`.

    ``action``: wrench mode ``[U1, tau_Bx, tau_By, tau_Bz]`` [N, N m] (a request to the paper's
    clamping actuator: U1 and each tau_eta clamped to the scenario's limits, as in a run); rotors mode the
    four rotor thrust commands [N] in the rotor table's order, or with ``action="rotor_speeds"`` (the speed
    model) the four rotor speeds [rad/s], its spin direction the table's. A rotor action outside its
    rotor's range (:meth:`action_range`: thrust ``rotor_thrust_min_n .. rotor_thrust_max_n``, or the speed
    model's ``k_F w^2``; speeds ``rotor_speed_min_radps .. rotor_speed_max_radps``) raises ``ValueError``
    naming the entry, the value and the range, and nothing is stepped; with ``clip_actions=True`` it is
    clipped to the range instead, a negative speed to the lowest (RotorPy clips its rotor speed commands
    so), and ``info["saturated"]`` says so. :meth:`state` gives the plant's state.
    ``obs``: the true state, ``info["obs_layout"]`` names its entries (the 12 of :data:`STATE_COLUMNS`,
    then the acting rotor thrusts in rotors mode). ``reward(obs, info)`` defaults to the negative
    squared position error times the period. ``terminated`` means the run diverged, or that the
    controller of :meth:`controller_action` rejected more of its updates than a run allows (1 % of the
    planned ones, and at least one: what ends :func:`run` ``controller_failed``; the reason is in
    ``info["reason"]``), ``truncated`` that the scenario's duration was reached.

    **Open loop.** A scenario without ``reference`` (``load_scenario(..., require_reference=False)``, or a
    dict or file that has none) gives an Env all the same: the plant under your actions, ending only on a
    blown-up state or at the duration (there is no reference to be far from). What needs a reference is
    unavailable, never made up: ``info["position_ref"]`` and ``info["yaw_ref"]`` are None, the default
    reward is NaN (pass ``reward=`` for your own), and :meth:`controller_action` raises ValueError.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: Scenario | str | os.PathLike | Mapping[str, Any],
                 reward: Optional[Callable[[np.ndarray, dict], float]] = None, action: str = "rotor_thrusts",
                 clip_actions: bool = False):
        self.scenario = _scenario(scenario, require_reference=False)
        if action not in ("rotor_thrusts", "rotor_speeds"):
            raise ValueError(f"Env: action={action!r}: expected 'rotor_thrusts' (the default; in wrench mode "
                             "[U1, tau_B]) or 'rotor_speeds'")
        if not isinstance(clip_actions, (bool, np.bool_)):
            raise ValueError(f"Env: clip_actions={clip_actions!r}: expected True or False")
        self.action = action
        self.clip_actions = bool(clip_actions)
        self._core = _core.EnvCore(self.scenario._core, action == "rotor_speeds", self.clip_actions)
        self.reward_fn = reward or _position_reward
        self.obs_layout = list(STATE_COLUMNS) + (["rotor_1", "rotor_2", "rotor_3", "rotor_4"] if self._core.rotors else [])
        self.action_layout = (["rotor_1_speed_radps", "rotor_2_speed_radps", "rotor_3_speed_radps",
                               "rotor_4_speed_radps"] if action == "rotor_speeds"
                              else ["rotor_1", "rotor_2", "rotor_3", "rotor_4"] if self._core.rotors
                              else ["U1", "tau_body_x", "tau_body_y", "tau_body_z"])
        if _gym is not None:
            from gymnasium import spaces

            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(len(self.obs_layout),), dtype=np.float64)
            self.action_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
        self._reason = ""

    @property
    def period_s(self) -> float:
        """One step's duration [s] (the scenario controller's period)."""
        return self._core.period_s

    @property
    def time_s(self) -> float:
        return self._core.time_s

    def _info(self) -> dict:
        ref = self._core.reference_now() if self._core.has_reference else None
        return {"t": self._core.time_s, "period_s": self._core.period_s,
                "position_ref": None if ref is None else np.array(ref[:3]), "yaw_ref": None if ref is None else ref[3],
                "disturbance": np.array(self._core.disturbance_now()),
                "saturated": self._core.saturated, "reason": self._reason, "obs_layout": self.obs_layout,
                "action_layout": self.action_layout}

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        """A new episode from the scenario's initial state; ``seed`` reseeds the sensor noise
        (``sensors.seed``). Returns ``(obs, info)``."""
        self._check_open()
        if seed is not None:
            _core.check_value("seed", "sensors.seed", seed)
        self._core.reset(None if seed is None else int(seed))
        self._reason = ""
        return np.array(self._core.observation()), self._info()

    def state(self) -> dict:
        """The plant's true state now: ``position_m``, ``velocity_mps`` (inertial), ``quaternion_wxyz``
        (body to inertial), ``body_rate_radps``, ``rotor_thrust_n`` (None in wrench mode) and
        ``rotor_speed_radps`` (the speed model's motor states; None without it), rotors in the rotor
        table's order."""
        p, v, q, w, f, speed = self._core.state()
        return {"position_m": np.array(p), "velocity_mps": np.array(v), "quaternion_wxyz": np.array(q),
                "body_rate_radps": np.array(w), "rotor_thrust_n": np.array(f) if self._core.rotors else None,
                "rotor_speed_radps": np.array(speed) if speed else None}

    def controller_action(self) -> np.ndarray:
        """The scenario controller's action now, from the sensors' measurement (noise and delay as
        configured). It advances the controller, once per step: asked twice, it answers the same."""
        return np.array(self._core.controller_action())

    def close(self) -> None:
        """Ends the environment (Gymnasium's ``close``): it holds no file, process or window, so this only
        marks it closed; ``reset`` and ``step`` then raise ValueError."""
        self._closed = True

    def _check_open(self) -> None:
        if getattr(self, "_closed", False):
            raise ValueError("Env: this environment is closed")

    @property
    def has_reference(self) -> bool:
        """Whether the scenario has a reference (False: the plant flies open loop, see the class docs)."""
        return self._core.has_reference

    def action_range(self) -> np.ndarray:
        """The accepted interval of each action entry, shape (4, 2): ``[lo, hi]`` per rotor (rotors mode,
        [N] or [rad/s] as :attr:`action` says); ``[-inf, inf]`` in wrench mode (clamped, not refused)."""
        return np.array([self._core.action_range(i) for i in range(4)])

    def step(self, action):
        """Applies ``action`` for one period; returns ``(obs, reward, terminated, truncated, info)``."""
        self._check_open()
        a = _numbers(action, 4, f"action ({', '.join(self.action_layout)})")
        problem = None if self._core.ended else self._core.action_problem(a)  # an ended episode says so first
        if problem is not None:
            entry, why = problem
            raise ValueError(f"action[{entry}] ({self.action_layout[entry]}) {why}; nothing was stepped")
        terminated, truncated, reason = self._core.step(a)
        self._reason = reason
        obs = np.array(self._core.observation())
        info = self._info()
        return obs, float(self.reward_fn(obs, info)), bool(terminated), bool(truncated), info


try:  # a gymnasium.vector.VectorEnv when gymnasium is installed; plain otherwise
    from gymnasium.vector import VectorEnv as _VectorEnvBase
    from gymnasium.vector import AutoresetMode as _AutoresetMode
    _AUTORESET = _AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - depends on the machine
    _VectorEnvBase = object
    _AUTORESET = "next_step"


class VectorEnv(_VectorEnvBase):
    """``num_envs`` independent copies of the scenario's plant, stepped in one call: Gymnasium's vector API
    (a ``gymnasium.vector.VectorEnv`` where gymnasium is installed).

    ``reset(seed=None, options=None)`` gives ``(obs, infos)``; ``step(actions)`` gives ``(obs, rewards,
    terminated, truncated, infos)`` with ``obs`` of shape ``(num_envs, k)`` and ``actions`` of shape
    ``(num_envs, 4)``, each row what :class:`Env` takes (``action`` as there: rotor thrusts, rotor speeds,
    or ``[U1, tau_B]`` in wrench mode). One step is one controller period (:attr:`period_s`). The copies
    run in C++ (no Python per copy), split into fixed contiguous chunks over ``num_threads`` threads with
    the GIL released; the results are bit-identical for any ``num_threads``.

    **Copies.** Copy ``i`` flies the scenario as sample ``i`` of ``quadtrack sweep`` does: its Dryden and
    sensor seeds offset by ``i`` (7919 i and 104729 i), and, when the scenario has an ``uncertainty``
    section, its plant scaled by sample ``i`` of the sweep's own draw with ``samples = num_envs`` (the
    factors are in :attr:`factors`, named by :attr:`parameter_names`; vertices repeat every 2^P copies).
    ``reset(seed=s)`` reseeds copy ``i``'s sensor noise ``s + i``: copy ``i`` then steps exactly as
    ``Env(scenario)`` reset with ``seed=s + i`` (with the same Dryden seeds, i.e. for ``i = 0`` or a
    scenario without Dryden turbulence, and without uncertainty). With ``redraw="reset"`` each new
    episode of a copy draws its plant again: episode ``e`` (counted per copy from construction or the
    last seeded reset, :meth:`episodes`) flies sample ``i`` of the same plan seeded
    ``uncertainty.seed + 1000003 e``; episode 0 is the sweep's draw.

    **Autoreset** (Gymnasium's default, ``metadata["autoreset_mode"]`` next-step): when a copy's episode
    ends (``terminated``: it diverged, or the controller of :meth:`controller_action` rejected past its
    budget, as :class:`Env`; ``truncated``: the scenario's duration), that step returns its final
    observation; the copy's next step ignores its action, resets it and returns its first observation
    with reward 0 (NaN without a reference, as every reward then: nothing is made up) and both flags
    False. :meth:`reasons` gives each copy's last end reason.

    **Results in place.** ``obs``, ``rewards``, the flags and the arrays of ``infos`` (``t``,
    ``position_ref``, ``yaw_ref``, ``saturated``) are made once and overwritten by the next call (as Gymnasium's vector
    envs with ``copy=False``): keep a copy (``obs.copy()``) of what you store, or make the env with
    ``copy=True`` to get fresh arrays from every call. The reward is minus the squared position error
    times the period (:class:`Env`'s default), computed in C++.

    **Threads.** Calls from several Python threads are taken one at a time (a lock; the waiting thread
    releases the GIL); two threads stepping one env interleave whole steps.

    **Bad input.** ``actions`` must be a ``(num_envs, 4)`` array (or nested list) of real numbers; a wrong
    shape or dtype, a non-finite entry, or a rotor action outside its rotor's range (as :class:`Env`;
    ``clip_actions=True`` clips it instead, per copy) raises ``ValueError`` naming the copy, the entry, the
    value and the range, and nothing is stepped.

    **Open loop.** A scenario without ``reference`` flies every copy open loop, as :class:`Env`: the
    rewards (an autoreset step's too) and ``infos["position_ref"]`` and ``infos["yaw_ref"]`` are NaN
    (unavailable; :class:`Env` gives None for the infos), :meth:`controller_action` raises. A ``num_envs`` whose copies would not fit in the memory the
    process can still take is refused (:class:`ConfigError`, a ValueError) before anything is built.
    """

    metadata = {"autoreset_mode": _AUTORESET, "render_modes": []}

    def __init__(self, scenario: Scenario | str | os.PathLike | Mapping[str, Any], num_envs: int,
                 action: str = "rotor_thrusts", num_threads: int = 1, redraw: str = "never", copy: bool = False,
                 clip_actions: bool = False):
        self.scenario = _scenario(scenario, require_reference=False)
        if action not in ("rotor_thrusts", "rotor_speeds"):
            raise ValueError(f"VectorEnv: action={action!r}: expected 'rotor_thrusts' (the default; in wrench mode "
                             "[U1, tau_B]) or 'rotor_speeds'")
        if redraw not in ("never", "reset"):
            raise ValueError(f"VectorEnv: redraw={redraw!r}: expected 'never' (each copy keeps its drawn plant) or "
                             "'reset' (each new episode draws it again)")
        for name, value in (("num_envs", num_envs), ("num_threads", num_threads)):
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
                raise ValueError(f"VectorEnv: {name}={value!r}: expected a whole number")
        if not 1 <= num_threads <= 256:
            raise ValueError(f"VectorEnv: num_threads={num_threads}: expected 1..256")
        if not 1 <= num_envs <= 2**31 - 1:
            raise ValueError(f"VectorEnv: num_envs={num_envs}: expected an integer in [1, {2**31 - 1}]")
        if not isinstance(clip_actions, (bool, np.bool_)):
            raise ValueError(f"VectorEnv: clip_actions={clip_actions!r}: expected True or False")
        self.action = action
        self.copy = bool(copy)
        self.clip_actions = bool(clip_actions)
        self._core = _core.VectorEnvCore(self.scenario._core, int(num_envs), action == "rotor_speeds",
                                         redraw == "reset", int(num_threads), self.clip_actions)
        self.num_envs = int(num_envs)
        self.num_threads = int(num_threads)
        self.redraw = redraw
        self.obs_layout = list(STATE_COLUMNS) + (["rotor_1", "rotor_2", "rotor_3", "rotor_4"] if self._core.rotors else [])
        self.action_layout = (["rotor_1_speed_radps", "rotor_2_speed_radps", "rotor_3_speed_radps",
                               "rotor_4_speed_radps"] if action == "rotor_speeds"
                              else ["rotor_1", "rotor_2", "rotor_3", "rotor_4"] if self._core.rotors
                              else ["U1", "tau_body_x", "tau_body_y", "tau_body_z"])
        self._actions = np.zeros((self.num_envs, 4))  # where actions of another dtype or layout are converted
        self._infos = {"t": self._core.time_s, "position_ref": self._core.position_ref, "yaw_ref": self._core.yaw_ref,
                       "saturated": self._core.saturated, "period_s": self._core.period_s,
                       "obs_layout": self.obs_layout, "action_layout": self.action_layout}
        self._closed = False
        # One call at a time: the copies, the result arrays and the thread pool are shared by every call,
        # so a second Python thread's call waits here (with the GIL released) until the first has ended.
        self._lock = threading.Lock()
        if _VectorEnvBase is not object:  # pragma: no cover - depends on the machine
            from gymnasium import spaces

            k = len(self.obs_layout)
            self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(k,), dtype=np.float64)
            self.single_action_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float64)
            self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.num_envs, k), dtype=np.float64)
            self.action_space = spaces.Box(-np.inf, np.inf, shape=(self.num_envs, 4), dtype=np.float64)

    @property
    def period_s(self) -> float:
        """One step's duration [s] (the scenario controller's period)."""
        return self._core.period_s

    @property
    def parameter_names(self) -> list[str]:
        """The uncertain parameters (the scenario's ``uncertainty.parameters``, in file order)."""
        return list(self._core.parameter_names)

    @property
    def factors(self) -> np.ndarray:
        """Each copy's plant factors this episode, ``(num_envs, len(parameter_names))``, as runs.csv
        of ``quadtrack sweep`` lists them (overwritten when ``redraw="reset"`` draws again)."""
        return self._core.factors

    @property
    def bytes_per_copy(self) -> float:
        """The heap one copy takes (its plant, controller, sensors; measured by building one) [bytes]: what
        the memory check before construction multiplies by ``num_envs`` (with the result arrays)."""
        return _core.VectorEnvCore.copy_bytes(self.scenario._core, self.action == "rotor_speeds")

    @property
    def has_reference(self) -> bool:
        """Whether the scenario has a reference (False: every copy flies open loop)."""
        return self._core.has_reference

    def episodes(self) -> np.ndarray:
        """Each copy's episode count since construction or the last seeded reset (0 first)."""
        with self._lock:
            return np.array(self._core.episodes())

    def reasons(self) -> list[str]:
        """Why each copy's episode ended ("" while it runs, and when it reached its duration)."""
        with self._lock:
            return self._core.reasons()

    def state(self, i: int) -> dict:
        """Copy ``i``'s plant state, as :meth:`Env.state` gives it."""
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, numbers.Integral):
            raise ValueError(f"state: copy {i!r}: expected a whole number")
        with self._lock:
            p, v, q, w, f, speed = self._core.state(int(i))
        return {"position_m": np.array(p), "velocity_mps": np.array(v), "quaternion_wxyz": np.array(q),
                "body_rate_radps": np.array(w), "rotor_thrust_n": np.array(f) if self._core.rotors else None,
                "rotor_speed_radps": np.array(speed) if speed else None}

    def _out(self, *arrays):
        if not self.copy:
            return arrays
        return tuple(a.copy() if isinstance(a, np.ndarray) else
                     {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in a.items()} for a in arrays)

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        """Every copy starts a new episode; ``seed`` reseeds copy ``i``'s sensor noise ``seed + i`` and
        restarts the episode count (with ``redraw="reset"``, the plants of episode 0 again). Returns
        ``(obs, infos)``."""
        self._check_open()
        if options:
            raise ValueError(f"VectorEnv.reset: options {sorted(options)}: this environment takes none")
        if seed is not None:
            _core.check_value("seed", "sensors.seed", seed)
        with self._lock:
            self._core.reset(None if seed is None else int(seed))
            return self._out(self._core.obs, self._infos)

    def _actions_array(self, actions) -> np.ndarray:
        what = f"actions (num_envs = {self.num_envs} rows of {', '.join(self.action_layout)})"
        if isinstance(actions, (str, bytes)):
            raise ValueError(f"{what}: got the string {actions!r}: expected numbers")
        if not isinstance(actions, np.ndarray):
            try:
                actions = np.asarray(actions)
            except ValueError:  # a ragged nesting
                raise ValueError(f"{what}: got a nested sequence of uneven lengths") from None
        if actions.dtype.kind not in "iuf":
            raise ValueError(f"{what}: got {actions.dtype} values, not real numbers (bool, complex, strings and "
                             "objects are refused)")
        if actions.shape != (self.num_envs, 4):
            raise ValueError(f"{what}: got shape {actions.shape}, expected ({self.num_envs}, 4)")
        if actions.dtype == np.float64 and actions.flags.c_contiguous:
            return actions
        np.copyto(self._actions, actions)
        return self._actions

    def step(self, actions):
        """One period of every copy (a reset for those whose episode ended on the step before); returns
        ``(obs, rewards, terminated, truncated, infos)``."""
        self._check_open()
        with self._lock:
            problem = self._core.step(self._actions_array(actions))
            if problem is not None:
                copy, entry, why = problem
                raise ValueError(f"actions[{copy}, {entry}]: copy {copy}, entry {entry} "
                                 f"({self.action_layout[entry]}) {why}; nothing was stepped")
            return self._out(self._core.obs, self._core.reward, self._core.terminated, self._core.truncated,
                             self._infos)

    def controller_action(self) -> np.ndarray:
        """Every copy's scenario-controller action now, ``(num_envs, 4)``, as :meth:`Env.controller_action`
        gives it for one (from each copy's sensors; it advances the controllers, once per step); zeros for
        the copies whose next step is a reset (their action is ignored). ``env.step(env.controller_action())``
        is the batched closed loop: the scenario's controller on every copy's plant. The array is
        overwritten by the next call (a fresh one with ``copy=True``)."""
        self._check_open()
        with self._lock:
            self._core.controller_actions()
            return self._core.actions.copy() if self.copy else self._core.actions

    def close(self, **kwargs) -> None:
        """Ends the environment: ``reset`` and ``step`` then raise ValueError."""
        self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError("VectorEnv: this environment is closed")

    def __repr__(self) -> str:
        return f"VectorEnv(scenario={self.scenario.name!r}, num_envs={self.num_envs}, num_threads={self.num_threads})"


if _gym is not None:  # pragma: no cover - depends on the machine
    try:
        _gym.register(id="quadtrack/Tracking-v0", entry_point="quadtrack:Env")
    except Exception:  # already registered (module reloaded)
        pass

# RotorPy's controller interface (python/quadtrack/rotorpy.py), built on the names above.
from .rotorpy import RotorPyController  # noqa: E402
__all__.append("RotorPyController")
