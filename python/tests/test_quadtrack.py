"""Tests of `import quadtrack` against the CLI it must agree with (run from ctest: Python.pytest).

QUADTRACK_BIN names the CLI binary, QUADTRACK_SOURCE_DIR the source tree (ctest sets both)."""
import csv
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import quadtrack

SOURCE = Path(os.environ.get("QUADTRACK_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BIN = os.environ.get("QUADTRACK_BIN", str(SOURCE / "build" / "bin" / "quadtrack"))
HELIX = SOURCE / "scenarios" / "paper_helix.yaml"
SWEEP = SOURCE / "scenarios" / "circle_uncertainty.yaml"
CIRCLE_UNCERTAINTY = SWEEP
HOVER = SOURCE / "scenarios" / "hover_steps.yaml"


def cli(*args):
    return subprocess.run([BIN, *map(str, args)], check=True, capture_output=True, text=True)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[i] for r in body] for i, name in enumerate(header)}


@pytest.fixture(scope="module")
def helix_cli(tmp_path_factory):
    """The CLI's run of a 6 s helix (short, so the module's tests stay quick)."""
    out = tmp_path_factory.mktemp("cli") / "helix"
    cli("run", HELIX, "--set", "duration_s=6", "--out", out, "--no-figures")
    return out


def test_run_arrays_equal_the_cli_csv_and_metrics_json(helix_cli):
    r = quadtrack.run(quadtrack.load_scenario(HELIX, overrides={"duration_s": 6}))
    assert r.status == "ok"
    logged = read_csv(helix_cli / "trajectory.csv")
    assert list(r.trajectory) == list(logged) == list(quadtrack.TRAJECTORY_COLUMNS)
    for name, text in logged.items():
        ours = r.trajectory[name]
        assert ours.dtype == np.float64 and ours.ndim == 1 and len(ours) == len(text)
        theirs = np.array([float(v) for v in text])
        # The CSV holds 9 significant digits (t: 6 decimals): equal to within its last digit.
        tol = 5e-9 * np.maximum(np.abs(theirs), 1e-300) + (5e-7 if name == "t" else 0.0)
        assert np.all(np.abs(ours - theirs) <= tol), name
    # metrics.json holds the same doubles (JSON round-trips them exactly); only the wall time differs.
    metrics = json.loads((helix_cli / "metrics.json").read_text())
    for key in metrics:
        if key != "wall_time_s":
            assert r.metrics[key] == metrics[key], key


def test_metrics_do_not_depend_on_the_log():
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 4})
    with_log, without = quadtrack.run(s), quadtrack.run(s, log=False)
    assert without.trajectory is None
    assert with_log.metrics["ise"] == without.metrics["ise"]


def test_replay_of_logged_states_reproduces_the_logged_commands():
    """The binding's controller is the run's controller, not a copy: fed a run's states in order from
    reset, it returns the run's commands. The run logs every control step (log rate = control rate)
    at full double precision, so the commands must agree to rounding (1e-9)."""
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 3, "simulation.log_rate_hz": 1000})
    r = quadtrack.run(s)
    c = quadtrack.make_controller(s)
    assert math.isclose(c.period_s, 0.001)
    tr = r.trajectory
    n = len(tr["t"])
    assert n == 3001
    for i in range(n):
        state = {"position_m": [tr["x"][i], tr["y"][i], tr["z"][i]],
                 "euler_rad": [tr["phi"][i], tr["theta"][i], tr["psi"][i]],
                 "velocity_mps": [tr["vx"][i], tr["vy"][i], tr["vz"][i]],
                 "euler_rate_radps": [tr["phi_dot"][i], tr["theta_dot"][i], tr["psi_dot"][i]]}
        if i == 0:
            c.reset(state, 0.0)
        out = c.update(state, tr["t"][i])
        for col in quadtrack.COMMAND_COLUMNS:
            assert abs(out[col] - tr[col][i]) <= 1e-9 * max(1.0, abs(tr[col][i])), (col, i)
    assert set(out) == set(quadtrack.COMMAND_COLUMNS) | {"setpoint"}
    np.testing.assert_allclose(out["setpoint"]["position_m"], [tr["x_ref"][-1], tr["y_ref"][-1], tr["z_ref"][-1]],
                               rtol=0, atol=1e-12)


def test_quaternion_state_gives_the_euler_state():
    s = quadtrack.load_scenario(HELIX)
    euler = np.array([0.1, -0.2, 0.3])
    rates = np.array([0.05, 0.02, -0.1])
    cr, sr = math.cos(euler[0] / 2), math.sin(euler[0] / 2)
    cp, sp = math.cos(euler[1] / 2), math.sin(euler[1] / 2)
    cy, sy = math.cos(euler[2] / 2), math.sin(euler[2] / 2)
    q = [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]
    # ZYX: body rates w_B = W(eta) eta_dot, W = [[1, 0, -s th], [0, c ph, s ph c th], [0, -s ph, c ph c th]]
    ph, th = euler[0], euler[1]
    W = np.array([[1, 0, -math.sin(th)], [0, math.cos(ph), math.sin(ph) * math.cos(th)],
                  [0, -math.sin(ph), math.cos(ph) * math.cos(th)]])
    a, b = quadtrack.make_controller(s), quadtrack.make_controller(s)
    st_e = {"position_m": [0, 0, 0.5], "velocity_mps": [0.1, 0, 0], "euler_rad": euler, "euler_rate_radps": rates}
    st_q = {"position_m": [0, 0, 0.5], "velocity_mps": [0.1, 0, 0], "quaternion_wxyz": q, "body_rate_radps": W @ rates}
    a.reset(st_e)
    b.reset(st_q)
    ua, ub = a.update(st_e, 0.0), b.update(st_q, 0.0)
    for col in quadtrack.COMMAND_COLUMNS:  # the same state up to the rounding of two conversions
        assert ua[col] == pytest.approx(ub[col], rel=1e-9, abs=1e-9), col


def test_a_quaternion_is_taken_in_the_order_its_name_gives_and_an_unnamed_one_is_refused():
    # RotorPy's state["q"] is scalar last: a level vehicle yawed 0.3 rad is [0, 0, sin 0.15, cos 0.15].
    # GIVEN it as quaternion_xyzw, or reordered as quaternion_wxyz THEN both are yaw 0.3, roll and pitch 0
    # (1e-15: the half-angle's sine and cosine and one atan2, to rounding).
    h = 0.15
    xyzw = [0.0, 0.0, math.sin(h), math.cos(h)]
    base = {"position_m": [0, 0, 1], "velocity_mps": [0, 0, 0], "body_rate_radps": [0.1, -0.2, 0.3]}
    for name, q in (("quaternion_xyzw", xyzw), ("quaternion_wxyz", [xyzw[3], *xyzw[:3]])):
        st = quadtrack._state12({**base, name: q})
        phi, theta, psi = st[3:6]
        assert psi == pytest.approx(0.3, abs=1e-15), name
        assert abs(phi) < 1e-15 and abs(theta) < 1e-15, name
        # Level, the Euler rates are the body rates (W = I): 1e-15.
        assert st[9:12] == pytest.approx([0.1, -0.2, 0.3], abs=1e-15), name
    # Just outside: RotorPy's xyzw read as wxyz is another attitude altogether (half a turn about an axis
    # near z_B tilted by 0.15 rad: roll or pitch far from 0), which is why an unnamed order is refused.
    wrong = quadtrack._state12({**base, "quaternion_wxyz": xyzw})
    assert max(abs(wrong[3]), abs(wrong[4])) > 0.1
    c = quadtrack.make_controller(HELIX)
    for key, value in (("q", xyzw), ("quaternion", xyzw), ("quat_xyzw", xyzw), ("euler_rad", xyzw)):
        st = {**base, key: value}
        with pytest.raises(ValueError, match=rf"state: {key}: .*quaternion_xyzw .*quaternion_wxyz"):
            c.reset(st)
    with pytest.raises(ValueError, match="quaternion_xyzw and quaternion_wxyz both given"):
        c.reset({**base, "quaternion_xyzw": xyzw, "quaternion_wxyz": [xyzw[3], *xyzw[:3]]})
    with pytest.raises(ValueError, match=r"state: quaternion_xyzw = \[0, 0, 0, 0\] has norm 0, not 1 \(within 0.001\)"):
        c.reset({**base, "quaternion_xyzw": [0, 0, 0, 0]})
    # The Euler form is unchanged: the same state, the same command, as the xyzw form (1e-9: two conversions).
    euler = {"position_m": [0, 0, 1], "velocity_mps": [0, 0, 0], "euler_rad": [0, 0, 0.3],
             "euler_rate_radps": [0.1, -0.2, 0.3]}
    a, b = quadtrack.make_controller(HELIX), quadtrack.make_controller(HELIX)
    a.reset(euler)
    b.reset({**base, "quaternion_xyzw": xyzw})
    ua, ub = a.update(euler, 0.0), b.update({**base, "quaternion_xyzw": xyzw}, 0.0)
    for col in quadtrack.COMMAND_COLUMNS:
        assert ua[col] == pytest.approx(ub[col], rel=1e-9, abs=1e-9), col


def test_a_quaternion_off_unit_norm_is_refused_naming_its_key_and_norm_and_normalised_within():
    # One rule for a state dict and the RotorPy adapter's q: |‖q‖ − 1| > 1e-3 is refused (naming the key
    # the caller gave, its entries in that order, and the norm), within it q is normalised: the state is
    # the unit quaternion's (1e-15: one division). Both sides of the edge, for both keys and both signs.
    h = 0.15
    xyzw = [0.0, 0.0, math.sin(h), math.cos(h)]
    base = {"position_m": [0, 0, 1], "velocity_mps": [0, 0, 0], "body_rate_radps": [0.1, -0.2, 0.3]}
    unit = quadtrack._state12({**base, "quaternion_xyzw": xyzw})
    adapter = quadtrack.RotorPyController(HELIX)
    flat = {"x": [0, 0, 1], "x_dot": [0, 0, 0], "x_ddot": [0, 0, 0], "x_dddot": [0, 0, 0], "x_ddddot": [0, 0, 0],
            "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0}
    assert quadtrack.QUATERNION_NORM_TOLERANCE == 1e-3
    for scale in (1.0011, 0.9989, 1.0009, 0.9991):
        inside = abs(scale - 1) < 1e-3
        for key, q in (("quaternion_xyzw", [scale * c for c in xyzw]),
                       ("quaternion_wxyz", [scale * c for c in (xyzw[3], *xyzw[:3])])):
            if inside:
                np.testing.assert_allclose(quadtrack._state12({**base, key: q}), unit, rtol=0, atol=1e-15)
            else:
                with pytest.raises(ValueError) as refused:
                    quadtrack._state12({**base, key: q})
                m = str(refused.value)
                first = "0" if key == "quaternion_xyzw" else repr(q[0])  # its entries in the key's order
                assert m.startswith(f"state: {key} = [{first}, "), m
                norm = float(re.search(r"has norm (\S+), not 1 \(within 0.001\)", m).group(1))
                assert norm == pytest.approx(scale, rel=1e-12), m
                other = "quaternion_wxyz" if key == "quaternion_xyzw" else "quaternion_xyzw"
                assert other not in m, m  # the key given, never the other name
        # The adapter's q (xyzw) by the same rule: refused and taken alike.
        q = [scale * c for c in xyzw]
        rotorpy_state = {"x": [0, 0, 1], "v": [0, 0, 0], "q": q, "w": [0, 0, 0]}
        adapter.reset()
        if inside:
            adapter.update(0.0, rotorpy_state, flat)
        else:
            with pytest.raises(ValueError, match=r"state: q = .* not 1 \(within 0.001\)"):
                adapter.update(0.0, rotorpy_state, flat)
    # The key given is named for a non-finite entry too.
    with pytest.raises(ValueError, match=r"^state: quaternion_xyzw = \[0, 0, nan, 1\] has norm nan"):
        quadtrack._state12({**base, "quaternion_xyzw": [0, 0, float("nan"), 1]})


def test_with_overrides_keeps_body_rates_and_converts_them_at_the_new_attitude():
    # GIVEN body rates at a tilt WHEN with_overrides sets another key, or the attitude, THEN the plant starts
    # with those body rates (1e-14: W and its inverse to rounding), not with the Euler rates of the old
    # attitude (which at the new one are other body rates: > 0.1 rad/s off).
    s = quadtrack.Scenario({"name": "b", "duration_s": 1, "reference": {"type": "hover"},
                            "initial_state": {"euler_rad": [0.4, -0.6, 1.2], "body_rate_radps": [0.5, -1.0, 2.0]}})
    assert s.to_dict()["initial_state"]["body_rate_radps"] == [0.5, -1.0, 2.0]
    assert "euler_rate_radps" not in s.to_dict()["initial_state"]
    for overrides in ({"plant.mass_scale": 1.1}, {"initial_state.euler_rad": [-0.3, 0.5, 0.0]}):
        env = quadtrack.Env(s.with_overrides(overrides))
        env.reset()
        np.testing.assert_allclose(env.state()["body_rate_radps"], [0.5, -1.0, 2.0], rtol=0, atol=1e-14)
    # Just outside: the old attitude's Euler rates flown at the new attitude are other body rates.
    euler = quadtrack.Scenario({"name": "b", "duration_s": 1, "reference": {"type": "hover"},
                                "initial_state": {"euler_rad": [-0.3, 0.5, 0.0],
                                                  "euler_rate_radps": quadtrack.Env(s).reset()[0][9:12].tolist()}})
    env = quadtrack.Env(euler)
    env.reset()
    assert np.abs(env.state()["body_rate_radps"] - [0.5, -1.0, 2.0]).max() > 0.1
    # A --set of the Euler rates over them replaces them.
    env = quadtrack.Env(s.with_overrides({"initial_state.euler_rate_radps": [0.0, 0.0, 0.0]}))
    env.reset()
    np.testing.assert_array_equal(env.state()["body_rate_radps"], [0.0, 0.0, 0.0])


def test_own_setpoint_is_used():
    s = quadtrack.load_scenario(HELIX)
    c = quadtrack.make_controller(s)
    st = {"position_m": [0, 0, 1.0], "velocity_mps": [0, 0, 0], "euler_rad": [0, 0, 0], "euler_rate_radps": [0, 0, 0]}
    c.reset(st)
    out = c.update(st, 0.0, setpoint={"position_m": [0.0, 0.0, 1.0]})
    assert list(out["setpoint"]["position_m"]) == [0.0, 0.0, 1.0]
    mass = s.to_dict()["vehicle"]["mass_kg"]
    # At the setpoint, at rest and level, the thrust request is the weight m g (no error to act on).
    assert out["U1_cmd"] == pytest.approx(mass * 9.81, rel=1e-3)


def test_env_stepped_with_the_controller_reproduces_run():
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 2, "simulation.log_rate_hz": 1000})
    r = quadtrack.run(s)
    env = quadtrack.Env(s)
    obs, info = env.reset()
    assert info["obs_layout"] == list(quadtrack.STATE_COLUMNS)
    states = [obs]
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(env.controller_action())
        states.append(obs)
        total += reward
        assert not terminated
        if truncated:
            break
    states = np.array(states)
    assert len(states) == len(r.trajectory["t"])
    for j, name in enumerate(quadtrack.STATE_COLUMNS):  # the same arithmetic in the same order: to the bit
        np.testing.assert_array_equal(states[:, j], r.trajectory[name], err_msg=name)
    # The default reward sums to minus the position ISE by the rectangle rule (the run's metric is
    # trapezoidal: they differ by half the end terms, ~1e-3 relative here).
    ise = sum(r.metrics["ise"][k] for k in ("x", "y", "z"))
    assert -total == pytest.approx(ise, rel=0.02)


def test_env_resets_with_a_seed_give_the_same_episode():
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 0.5, "sensors.position_noise_m": 0.01})
    env = quadtrack.Env(s)

    def episode(seed):
        env.reset(seed=seed)
        out = []
        done = False
        while not done:
            obs, _, term, trunc, _ = env.step(env.controller_action())
            out.append(obs)
            done = term or trunc
        return np.array(out)

    a, b, c = episode(7), episode(7), episode(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)  # the seed reaches the sensor noise


def test_env_user_actions_and_reward():
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 1})
    env = quadtrack.Env(s, reward=lambda obs, info: 1.0)
    obs, info = env.reset()
    mass = s.to_dict()["vehicle"]["mass_kg"]
    _, reward, *_ = env.step([0.0, 0.0, 0.0, 0.0])  # no thrust: it falls
    assert reward == 1.0
    for _ in range(99):
        obs, *_ = env.step([0.0, 0.0, 0.0, 0.0])
    # Free fall for 0.1 s under the scenario's disturbance force is close to g t (disturbances are
    # small against the weight: within 20 %).
    assert obs[8] == pytest.approx(-9.81 * 0.1, rel=0.2)
    with pytest.raises(ValueError):
        env.step([1.0, 2.0])


def test_bad_input_raises_config_error_with_the_file_line_message(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration_s: -3\n")
    with pytest.raises(quadtrack.ConfigError) as e:
        quadtrack.load_scenario(bad)
    assert isinstance(e.value, ValueError)
    message = str(e.value)
    assert message.startswith(f"{bad}:2:") and "duration_s" in message and "-3" in message
    proc = subprocess.run([BIN, "validate", bad], capture_output=True, text=True)
    assert proc.returncode != 0 and message in proc.stderr  # the CLI's message, word for word
    with pytest.raises(quadtrack.ConfigError, match=r"plant\.mass_scale"):
        quadtrack.load_scenario(HELIX, overrides={"plant.mass_scale": -1.0})
    with pytest.raises(quadtrack.ConfigError, match="duration_s"):
        quadtrack.Scenario({"duration_s": "long"})
    with pytest.raises(quadtrack.ConfigError, match="no_such_file"):
        quadtrack.load_scenario("no_such_file.yaml")


def test_scenario_dict_and_yaml_round_trip():
    s = quadtrack.load_scenario(HELIX)
    d = s.to_dict()
    again = quadtrack.Scenario(d)
    assert again.to_yaml() == s.to_yaml()
    text = quadtrack.load_scenario(s.to_yaml())
    assert text.to_yaml() == s.to_yaml()
    heavier = s.with_overrides({"plant.mass_scale": 1.4})
    assert heavier.to_dict()["plant"]["mass_scale"] == 1.4


def test_sweep_equals_the_cli(tmp_path):
    out = tmp_path / "sweep"
    cli("sweep", SWEEP, "--samples", 6, "--seed", 3, "--threads", 2, "--set", "duration_s=3", "--out", out, "--no-figures")
    runs, summary = quadtrack.sweep(quadtrack.load_scenario(SWEEP, overrides={"duration_s": 3}), samples=6, seed=3,
                                    threads=2)
    logged = read_csv(out / "runs.csv")
    assert list(runs) == list(logged)
    for name, text in logged.items():
        if name in ("status", "status_reason"):
            assert list(runs[name]) == text
        else:  # written with 17 significant digits: exact
            assert [float(v) if v else math.nan for v in text] == pytest.approx(list(runs[name]), rel=0, abs=0, nan_ok=True)
    assert summary == json.loads((out / "summary.json").read_text())


def test_controllers_lists_the_registry():
    names = [c["name"] for c in quadtrack.controllers()]
    assert json.loads(cli("controllers", "--json").stdout) == quadtrack.controllers()
    assert "underactuated_hinf" in names and "fully_actuated_hinf_mpcxyz" in names


def test_run_releases_the_gil():
    """While one thread is inside run(), another runs Python code: it records times inside the middle
    half of the run. With the GIL held it could record none there (no bytecode runs)."""
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 40})
    span = {}
    ticks = []
    done = threading.Event()

    def fly():
        span["start"] = time.monotonic()
        quadtrack.run(s, log=False)
        span["end"] = time.monotonic()
        done.set()

    def tick():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.0005)

    a, b = threading.Thread(target=fly), threading.Thread(target=tick)
    b.start()
    a.start()
    a.join()
    b.join()
    lo = span["start"] + 0.25 * (span["end"] - span["start"])
    hi = span["start"] + 0.75 * (span["end"] - span["start"])
    assert sum(lo <= t <= hi for t in ticks) > 0


def test_to_pandas():
    pd = pytest.importorskip("pandas")  # python3-pandas is optional
    r = quadtrack.run(quadtrack.load_scenario(HELIX, overrides={"duration_s": 1}))
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(quadtrack.TRAJECTORY_COLUMNS)


def code_block(text, heading, language):
    """The first ```language block after `heading` in a Markdown text."""
    section = text[text.index(heading):]
    start = section.index("```" + language + "\n") + len("```" + language + "\n")
    return section[start:section.index("```\n", start)]


@pytest.mark.parametrize("page,heading", [("README.md", "## From Python"), ("docs/python.md", "# From Python")])
def test_the_documented_python_examples_run_as_written(page, heading, monkeypatch):
    code = code_block((SOURCE / page).read_text(), heading, "python")
    monkeypatch.chdir(SOURCE)  # its paths are relative to the repository root, as the page says
    exec(compile(code, f"{page} ({heading.lstrip('# ')})", "exec"), {})


def test_the_readme_scenario_flies_as_the_readme_says():
    # The README's five-line scenario, as written: it loads with every other key at its default, and the
    # outcome the README prints for it ("settled") is the run's.
    text = code_block((SOURCE / "README.md").read_text(), "## A scenario of your own", "yaml")
    assert len(text.strip().splitlines()) == 5, "the README calls it five lines"
    r = quadtrack.run(quadtrack.load_scenario(text))
    assert r.metrics["outcome"] == "settled", r.metrics["outcome"]


@pytest.mark.parametrize("example,args", [("fly_helix.py", ["--out", "helix.png"]), ("own_loop.py", []),
                                          ("sweep_mass.py", ["--samples", "6", "--out", "sweep.png"])])
def test_examples_run(example, args, tmp_path):
    if example == "sweep_mass.py":
        pytest.importorskip("pandas")
    env = dict(os.environ, PYTHONPATH=str(Path(quadtrack.__file__).absolute().parent.parent))  # the package tested
    proc = subprocess.run([sys.executable, str(SOURCE / "python" / "examples" / example), *args], cwd=tmp_path,
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    for a in args:
        if a.endswith(".png"):
            assert (tmp_path / a).stat().st_size > 10000  # a drawn figure, not an empty canvas


def test_sweep_and_compare_take_the_constrained_outer_loop(tmp_path):
    """controller.outer.tilt_handling is a key like any other for the campaign commands: the runs they make
    carry it (their resolved scenarios say constrained) and the Python sweep agrees with the CLI's."""
    sets = ["--set", "controller.outer.tilt_handling=constrained", "--set", "duration_s=4"]
    cli("sweep", SWEEP, "--samples", 3, "--seed", 2, *sets, "--out", tmp_path / "sweep", "--no-figures")
    assert "tilt_handling: constrained" in (tmp_path / "sweep" / "sweep.yaml").read_text()
    runs, _ = quadtrack.sweep(quadtrack.load_scenario(SWEEP, overrides={"controller.outer.tilt_handling": "constrained",
                                                                      "duration_s": 4}), samples=3, seed=2)
    # A sample that is not flown (invalid_config: no rigid body) has an empty cell in runs.csv and NaN here.
    assert list(runs["ise_x"]) == pytest.approx([float(v) if v else math.nan for v in read_csv(tmp_path / "sweep" / "runs.csv")["ise_x"]],
                                                rel=0, abs=0, nan_ok=True)
    cli("compare", SOURCE / "scenarios" / "aggressive_circle.yaml", "--controllers", "underactuated_hinf,cascade_pid",
        *sets, "--no-tune", "--no-vertices", "--no-figures", "--out", tmp_path / "compare")
    written = list((tmp_path / "compare").rglob("scenario.yaml"))
    assert written and any("tilt_handling: constrained" in p.read_text() for p in written)
    # The baseline's 9-state MPC takes it too, with the actuator's thrust range as its bounds.
    cli("compare", SOURCE / "scenarios" / "aggressive_circle.yaml", "--controllers", "fully_actuated_hinf_mpcxyz",
        *sets, "--no-tune", "--no-vertices", "--no-figures", "--out", tmp_path / "baseline")
    text = next((tmp_path / "baseline").rglob("scenario.yaml")).read_text()
    outer_z = text[text.index("R_z:"):]  # the baseline's z block, written right after R_z
    assert "tilt_handling: constrained" in text and "thrust_min_n: 0" in outer_z and "thrust_max_n: 20" in outer_z


def test_the_python_layer_is_as_strict_as_the_cli(tmp_path):
    """Each bad argument raises with the CLI's message (from the same schema
    declaration), never a silent fallback to the scenario's own value."""
    s = quadtrack.load_scenario(SWEEP, overrides={"duration_s": 1})
    for kwargs, option, cli_args in [({"samples": 0}, "samples", ["--samples", "0"]),
                                     ({"seed": -1}, "seed", None),
                                     ({"seed": 2**31}, "seed", ["--seed", str(2**31)]),
                                     ({"samples": 2.5}, "samples", None),
                                     ({"samples": True}, "samples", None)]:
        with pytest.raises(quadtrack.ConfigError) as e:
            quadtrack.sweep(s, **kwargs)
        message = str(e.value)
        assert message.startswith(f"{option}: got ") and "expected" in message, message
        if cli_args:  # the CLI's message is the same but for the option's spelling (--samples)
            proc = subprocess.run([BIN, "sweep", SWEEP, *cli_args, "--out", tmp_path / "x"], capture_output=True, text=True)
            assert proc.returncode == 2 and "--" + message in proc.stderr, proc.stderr
    with pytest.raises(quadtrack.ConfigError, match="sampling"):
        quadtrack.sweep(s, sampling="latin")
    env = quadtrack.Env(quadtrack.load_scenario(HELIX, overrides={"duration_s": 1}))
    for bad in (-1, 2**31):
        with pytest.raises(quadtrack.ConfigError, match=r"^seed: got"):
            env.reset(seed=bad)
    env.reset(seed=2**31 - 1)  # just inside


def test_a_controller_refuses_non_finite_or_backward_time():
    c = quadtrack.make_controller(HELIX)
    state = {"position_m": [0, 0, 0.5], "velocity_mps": [0, 0, 0], "euler_rad": [0, 0, 0.5], "euler_rate_radps": [0, 0, 0]}
    P = c.period_s
    c.reset(state, 0.0)
    c.update(state, 0.0)
    c.update(state, P)
    for t in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match="finite time"):
            c.update(state, t)
    with pytest.raises(ValueError, match="before the previous update"):
        c.update(state, P / 2)
    with pytest.raises(ValueError, match="period"):  # the same time again is not the next period
        c.update(state, P)
    with pytest.raises(ValueError, match="finite time"):
        c.reset(state, math.nan)
    c.reset(state, 0.0)  # reset starts the clock again
    c.update(state, 0.0)
    with pytest.raises(ValueError, match="a number"):
        c.update(state, "2")
    # A non-finite estimate or setpoint raises instead of coming back as a zero command (motors off).
    for bad in ({**state, "position_m": [math.nan, 0, 0.5]}, {**state, "velocity_mps": [1e308 * 10, 0, 0]}):
        with pytest.raises(ValueError, match="not finite"):
            c.update(bad, P)
    with pytest.raises(ValueError, match="setpoint entry"):
        c.update(state, P, {"position_m": [math.nan, 0, 1]})


def test_a_path_that_names_no_file_is_an_error_not_yaml_text(tmp_path):
    missing = str(tmp_path / "results" / "my: run.yaml")  # ": " in it, as in YAML text
    with pytest.raises(quadtrack.ConfigError, match="my: run.yaml"):
        quadtrack.load_scenario(missing)
    with pytest.raises(quadtrack.ConfigError, match="nope.yml"):
        quadtrack.load_scenario("nope.yml")
    # One-line YAML text still reads as text.
    assert quadtrack.load_scenario("{name: t, reference: {type: hover}}").name == "t"


def test_schema_declarations_are_the_cli_s(tmp_path):
    """The Python layer reads the same declarations as the CLI: `quadtrack schema --json`."""
    from quadtrack import _core
    mine = json.loads(_core.schema_json())
    theirs = json.loads(cli("schema", "--json").stdout)
    assert mine == theirs
    keys = {f["key"] for f in mine["fields"]}
    assert {"vehicle.mass_kg", "uncertainty.samples", "controller.outer.horizon_N2"} <= keys


# ---------------------------------------------------------------------------------------------------
# Controllers in any simulator: the period contract, no reference, the rotor table's order


def _level(z=1.0):
    return {"position_m": [0, 0, z], "velocity_mps": [0, 0, 0], "euler_rad": [0, 0, 0], "euler_rate_radps": [0, 0, 0]}


def test_a_controller_refuses_updates_off_its_period_naming_both():
    c = quadtrack.make_controller(HELIX)
    P = c.period_s
    st = _level(0.5)
    c.reset(st, 0.0)
    c.update(st, 0.0)  # the first update may come at the reset's time
    c.update(st, P * 1.009)  # just inside the 1 % tolerance
    t = P * 1.009
    for off in (10 * P, 2 * P, P * 1.011, P * 0.989, 0.0):  # ten times slower, twice, just outside, early, again
        with pytest.raises(ValueError, match=rf"controller's period is {P:.9g} s") as e:
            c.update(st, t + off)
        assert f"{off:.9g} s after" in str(e.value)
    c.update(st, t + P)  # refused updates leave the clock where it was
    c2 = quadtrack.make_controller(HELIX)
    with pytest.raises(ValueError, match="reset"):
        c2.update(st, 0.0)
    c2.reset(st, 0.0)
    c2.update(st, P)  # or one period after it
    with pytest.raises(ValueError, match="before the previous update"):
        c2.update(st, 0.0)


def test_make_controller_takes_a_scenario_without_a_reference_when_setpoints_come_with_every_update():
    text = "name: bare\nvehicle: {preset: hummingbird}\n"
    c = quadtrack.make_controller(text)
    st = _level(1.0)
    c.reset(st, 0.0)
    out = c.update(st, 0.0, setpoint={"position_m": [0, 0, 1.0]})
    assert out["U1_cmd"] == pytest.approx(0.5 * 9.81, rel=1e-3)  # at the setpoint, at rest: the weight
    with pytest.raises(ValueError, match="no reference"):
        c.update(st, c.period_s)
    # Everything that flies the scenario's own path refuses it, naming the missing key.
    with pytest.raises(quadtrack.ConfigError, match="reference"):
        quadtrack.load_scenario(text)
    bare = quadtrack.load_scenario(text, require_reference=False)
    # No reference section is written (a key of another section may name the reference: reference_thrust).
    assert not bare.has_reference and not re.search(r"^reference:", bare.to_yaml(), re.M)
    # A run flies the scenario's path: refused, naming the missing key (an Env flies it open loop: below).
    with pytest.raises(quadtrack.ConfigError, match="reference: nothing"):
        quadtrack.run(bare)
    assert not bare.with_overrides({"plant.mass_scale": 1.1}).has_reference


def test_an_update_the_controller_rejects_is_reported_not_flown_silently():
    # GIVEN the paper's cascade with eq. 35's feedforward at every inner step (reference_thrust: tilted)
    s = quadtrack.load_scenario("name: bare\nvehicle: {preset: hummingbird}\n"
                                "controller: {outer: {attitude_update: inner_feedforward, reference_thrust: tilted}}\n",
                                require_reference=False)
    c = quadtrack.make_controller(s)
    st = _level(1.0)
    c.reset(st, 0.0)
    # WHEN a setpoint accelerates sideways in free fall (a_z = -g: no upward thrust gives it, no direction u_d)
    fall = {"position_m": [0, 0, 1.0], "acceleration_mps2": [2.0, 0.0, -9.81]}
    out = c.update(st, 0.0, setpoint=fall)
    # THEN the command is the held one (the weight, level) and the update says it was rejected
    assert c.input_rejected and out["U1_cmd"] == pytest.approx(0.5 * 9.81, rel=1e-3)
    # AND a setpoint it can serve is not flagged (the flag is the last update's)
    c.update(st, c.period_s, setpoint={"position_m": [0, 0, 1.0], "acceleration_mps2": [2.0, 0.0, 0.0]})
    assert not c.input_rejected
    c.reset(st, 0.0)
    assert not c.input_rejected


def test_last_allocation_and_env_state_are_in_the_rotor_tables_order_and_spin():
    s = {"name": "hb", "duration_s": 0.2, "vehicle": {"preset": "hummingbird"}, "reference": {"type": "hover", "position_m": [0, 0, 1]}}
    presets = {p["name"]: p for p in json.loads(cli("presets", "--json").stdout)}
    table = presets["hummingbird"]["actuator"]["rotors"]
    c = quadtrack.make_controller(s)
    st = _level(1.0)
    c.reset(st, 0.0)
    c.update(st, 0.0, setpoint={"position_m": [0, 0, 1.0], "yaw_rad": 0.2})  # a yaw step: a yaw torque
    a = c.last_allocation()
    assert list(a["rotor_direction"]) == [r["direction"] for r in table] == [1, -1, 1, -1]  # RotorPy's
    assert np.allclose(a["rotor_position_m"], [r["position_m"] for r in table], rtol=0, atol=1e-15)
    kf = presets["hummingbird"]["actuator"]["thrust_coefficient_n_s2"]
    assert np.allclose(kf * a["rotor_speed_cmd_radps"] ** 2, a["rotor_thrust_cmd_n"], rtol=1e-12)
    # A positive yaw torque needs more drag torque along +z_B: the +1 rotors speed up.
    f = a["rotor_thrust_cmd_n"]
    assert f[0] + f[2] > f[1] + f[3]
    # The Env takes rotor speeds with an option, and reports its state as a dict in the same order.
    env = quadtrack.Env(s, action="rotor_speeds")
    env.reset()
    w = env.controller_action()
    assert w.shape == (4,) and np.all(w > 100)  # rad/s, not newtons
    env.step(w)
    state = env.state()
    assert set(state) == {"position_m", "velocity_mps", "quaternion_wxyz", "body_rate_radps", "rotor_thrust_n",
                          "rotor_speed_radps"}
    assert np.allclose(kf * state["rotor_speed_radps"] ** 2, state["rotor_thrust_n"], rtol=1e-12)
    assert abs(np.linalg.norm(state["quaternion_wxyz"]) - 1) < 1e-12
    thrusts = quadtrack.Env(s)  # the default action stays rotor thrusts
    thrusts.reset()
    assert np.allclose(kf * w ** 2, thrusts.controller_action(), rtol=1e-12)
    with pytest.raises(ValueError, match=r"action\[0\] \(rotor_1_speed_radps\) is -1 rad/s, outside rotor 1's speed "
                                         r"range \[0, 1500\] rad/s \(a speed is >= 0"):
        env.step([-1.0, 400, 400, 400])
    with pytest.raises(quadtrack.ConfigError, match="speed model"):
        quadtrack.Env({**s, "vehicle": {"preset": "paper_rotors"}}, action="rotor_speeds")
    with pytest.raises(ValueError, match="rotor_thrusts"):
        quadtrack.Env(s, action="speeds")
    wrench = quadtrack.Env(HELIX)
    assert wrench.state()["rotor_speed_radps"] is None and wrench.state()["rotor_thrust_n"] is None


def test_a_written_rotor_table_loads_in_python_as_in_the_cli_and_its_neighbourhood_is_refused(tmp_path):
    # A user-written table (no arm length: derived from the hubs), with per-rotor coefficients and a z offset.
    table = [{"position_m": [0.12, 0.12, 0.01], "direction": 1, "thrust_coefficient_n_s2": 5.6e-6},
             {"position_m": [0.12, -0.12, 0.01], "direction": -1.0},  # 1.0 as a float array writes it
             {"position_m": [-0.12, -0.12, 0.01], "direction": 1},
             {"position_m": [-0.12, 0.12, 0.01], "direction": -1}]
    s = quadtrack.Scenario({"name": "t", "duration_s": 1, "vehicle": {"preset": "hummingbird"},
                            "plant": {"actuator": {"rotors": table}}, "reference": {"type": "hover"}})
    d = s.to_dict()
    assert "arm_length_m" not in d["vehicle"]  # the table's hub distance, derived again on loading
    with pytest.raises(quadtrack.ConfigError, match="hub distance 0.169705627"):  # a written one must agree
        s.with_overrides({"vehicle.arm_length_m": 0.2})
    s.with_overrides({"vehicle.arm_length_m": 0.12 * math.sqrt(2)})
    path = tmp_path / "t.yaml"
    path.write_text(s.to_yaml())
    cli("validate", path)  # what Python writes, the CLI reads
    assert quadtrack.Scenario(d).to_yaml() == s.to_yaml()  # and it round-trips
    # Just outside: a weak rotor (k_F and k_M both 14 times smaller: the same drag-to-thrust ratio, so still
    # a quarter of the zero-torque thrust) cannot carry its share of the weight: refused by the mixer's
    # zero-torque ceiling, 4 x 0.9 N < 4.9 N, though the four maxima sum to 38 N. Hubs the arm length's
    # range refuses are refused too.
    weak = [dict(table[0], thrust_coefficient_n_s2=4e-7, moment_coefficient_nm_s2=9.77e-9)] + table[1:]
    with pytest.raises(quadtrack.ConfigError, match="with no torque, not more than the plant weight"):
        s.with_overrides({"plant.actuator.rotors": weak})
    tiny = [dict(r, position_m=[x * 1e-3 for x in r["position_m"]]) for r in table]
    with pytest.raises(quadtrack.ConfigError, match="vehicle.arm_length_m admits"):
        s.with_overrides({"plant.actuator.rotors": tiny})
    for bad in ("1", 0.5, 2):  # a quoted word, a fraction, a number that is not a spin
        with pytest.raises(quadtrack.ConfigError, match=r"direction: got .*expected \+1"):
            s.with_overrides({"plant.actuator.rotors": [dict(table[0], direction=bad)] + table[1:]})


def test_the_first_update_comes_at_the_reset_or_one_period_later_and_nothing_is_allocated_before_it():
    c = quadtrack.make_controller(HELIX)
    P, st = c.period_s, _level(0.5)
    for first in (0.3 * P, 0.5 * P, 1.5 * P):
        c.reset(st, 0.0)
        with pytest.raises(ValueError, match="period"):
            c.update(st, first)
    c.reset(st, 0.0)
    with pytest.raises(ValueError, match="nothing allocated yet"):
        c.last_allocation()
    c.update(st, P)
    a = c.last_allocation()  # wrench mode: the flags, no rotors
    assert a["rotor_thrust_cmd_n"] is None and a["rotor_direction"] is None and a["saturated"] in (True, False)
    c2 = quadtrack.make_controller(HELIX, allocate=False)
    c2.reset(st, 0.0)
    c2.update(st, 0.0)
    with pytest.raises(ValueError, match="allocate=False"):
        c2.last_allocation()
    assert quadtrack.Env(HELIX).state()["rotor_thrust_n"] is None


# --- as strict as the CLI: interrupts, number types, shapes, dict keys ------------------------------

def test_number_arguments_are_numbers_as_the_cli_reads_them():
    s = quadtrack.load_scenario(CIRCLE_UNCERTAINTY, overrides={"duration_s": 1})
    # numpy integers are integers: the same campaign as Python ints, to the bit
    a, sa = quadtrack.sweep(s, samples=np.int64(2), sampling="lhs", seed=np.int32(3))
    b, sb = quadtrack.sweep(s, samples=2, sampling="lhs", seed=3)
    assert np.array_equal(a["ise_x"], b["ise_x"], equal_nan=True) and sa == sb  # NaN: a sample not flown
    # a float is not a sample count or a seed, a bool or a string is no number, and an int beyond any
    # double is out of range: each the CLI's ConfigError, naming the argument
    for kwargs, name in (({"samples": 2.0}, "samples"), ({"seed": 3.0}, "seed"), ({"seed": True}, "seed"),
                         ({"seed": np.bool_(True)}, "seed"), ({"seed": "3"}, "seed"), ({"seed": 10**400}, "seed"),
                         ({"threads": True}, "threads"), ({"threads": 2.0}, "threads"), ({"threads": 0}, "threads")):
        with pytest.raises(quadtrack.ConfigError, match=name):
            quadtrack.sweep(s, **dict({"samples": 2, "sampling": "lhs"}, **kwargs))
    env = quadtrack.Env(quadtrack.load_scenario(HOVER))
    env.reset(seed=np.int64(4))  # a numpy seed
    with pytest.raises(quadtrack.ConfigError, match="seed"):
        env.reset(seed=4.0)


def test_a_scenario_pickles_and_runs_in_a_process_pool():
    import multiprocessing
    import pickle

    s = quadtrack.load_scenario(HOVER, overrides={"duration_s": 1, "plant.mass_scale": 1.2})
    back = pickle.loads(pickle.dumps(s))
    assert back.to_yaml() == s.to_yaml() and back.source == s.source
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        results = pool.map(quadtrack.run, [s, s])
    direct = quadtrack.run(s)
    for r in results:
        assert r.metrics["ise"] == direct.metrics["ise"] and r.outcome == direct.outcome


def test_env_close_ends_the_environment():
    env = quadtrack.Env(quadtrack.load_scenario(HOVER))
    env.reset()
    env.close()
    with pytest.raises(ValueError, match="closed"):
        env.step([1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="closed"):
        env.reset()


def test_the_schedule_is_held_as_a_whole_not_step_by_step():
    # Each step 0.9 % long is within the per-step 1 %, but the third update is then 1.8 % of a period
    # from its due time: refused, naming the drift and the schedule.
    c = quadtrack.make_controller(HELIX)
    P = c.period_s
    st = _level(0.5)
    c.reset(st, 0.0)
    c.update(st, 0.0)
    c.update(st, 1.009 * P)
    with pytest.raises(ValueError, match=r"from the controller's schedule.*update 2 after the first") as e:
        c.update(st, 2 * 1.009 * P)
    assert "add up" in str(e.value)
    # On schedule, 2,000 updates of a clock that adds P each time (its rounding stays far below 1 %).
    c.reset(st, 0.0)
    t = 0.0
    for _ in range(2000):
        c.update(st, t)
        t += P
    # A reset starts a new schedule.
    c.reset(st, t + 0.3 * P)
    c.update(st, t + 0.3 * P)
    c.update(st, t + 1.3 * P)


def test_state_vectors_and_actions_are_numbers_of_the_right_shape():
    c = quadtrack.make_controller(HELIX)
    good = _level(0.5)
    flat = np.array([0, 0, 0.5, 0, 0, 0, 0, 0, 0, 0, 0, 0], dtype=np.float64)
    for bad, words in ((["0"] * 12, "entry 0 is '0'"), ([True] + [0.0] * 11, "entry 0 is True"),
                       (flat.reshape(2, 6), r"shape \(2, 6\)"), (np.array(["1e3"] * 12), "not numbers"),
                       ("0" * 12, "string"), (np.zeros(12, dtype=bool), "not numbers"), (flat[:11], r"shape \(11,\)")):
        with pytest.raises(ValueError, match=words):
            c.reset(bad, 0.0)
    c.reset(flat.astype(np.float32), 0.0)  # numeric arrays of any float or integer type are numbers
    c.reset(list(flat.astype(np.int64)), 0.0)
    c.reset(good, 0.0)
    with pytest.raises(ValueError, match="setpoint: position_m"):
        c.update(good, 0.0, {"position_m": ["0", "0", "1"]})
    env = quadtrack.Env(HELIX)
    env.reset()
    with pytest.raises(ValueError, match=r"action.*shape \(2, 2\)"):
        env.step(np.ones((2, 2)))
    with pytest.raises(ValueError, match="entry 1 is False"):
        env.step([1.0, False, 0.0, 0.0])


INTERRUPT = r"""
import os, signal, sys, threading, time
import quadtrack
which, path = sys.argv[1], sys.argv[2]
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
start = time.monotonic()
try:
    if which == "run":
        quadtrack.run(quadtrack.load_scenario(path, {"duration_s": 1e5}), log=False)
    else:
        quadtrack.sweep(quadtrack.load_scenario(path, {"duration_s": 1e4}), samples=64, threads=2)
    print("finished", time.monotonic() - start)
except KeyboardInterrupt:
    print("interrupted", time.monotonic() - start)
    # The module runs again after an interrupt (its stop flag was cleared).
    r = quadtrack.run(quadtrack.load_scenario(path, {"duration_s": 1}), log=False)
    print("then", r.status)
"""


@pytest.mark.parametrize("which,path", [("run", HOVER), ("sweep", SWEEP)])
def test_ctrl_c_stops_a_long_run_or_sweep_within_a_second(which, path):
    r = subprocess.run([sys.executable, "-c", INTERRUPT, which, str(path)], capture_output=True, text=True, timeout=120,
                       env={**os.environ})
    assert r.returncode == 0, r.stderr
    words = r.stdout.split()
    assert words[0] == "interrupted", r.stdout
    # The signal comes at 1.0 s; the run stops at its next poll (256 steps, well under a millisecond) and
    # the module looks every 50 ms. 1 s of margin for a loaded 2-core machine.
    assert float(words[1]) < 2.0, r.stdout
    assert "then ok" in r.stdout, r.stdout


def test_a_setpoint_or_state_dict_with_keys_it_does_not_read_is_refused():
    c = quadtrack.make_controller(HELIX)
    st = _level(0.5)
    c.reset(st, 0.0)
    with pytest.raises(ValueError, match=r"setpoint: unknown key \['velocity'\]"):
        c.update(st, 0.0, {"position_m": [0, 0, 1], "velocity": [1, 0, 0]})  # velocity_mps misspelt
    with pytest.raises(ValueError, match="state: got the keys"):
        c.update({**st, "quaternion_wxyz": [1, 0, 0, 0]}, 0.0)  # both forms: which one would be flown?
    with pytest.raises(ValueError, match="state: got the keys"):
        c.update({k: v for k, v in st.items() if k != "velocity_mps"}, 0.0)


OTHER_THREAD = r"""
import os, signal, sys, threading
import quadtrack
hover, sweep = sys.argv[1], sys.argv[2]
seen = []
def worker():
    try:
        quadtrack.sweep(quadtrack.load_scenario(sweep, {"duration_s": 1e4}), samples=16, threads=1)
        seen.append("finished")
    except KeyboardInterrupt:
        seen.append("interrupted")
t = threading.Thread(target=worker)
t.start()
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
try:
    quadtrack.run(quadtrack.load_scenario(hover, {"duration_s": 1e5}), log=False)
except KeyboardInterrupt:
    pass
t.join()
print(seen[0])
"""


def test_a_ctrl_c_reaches_a_long_call_in_another_thread_as_keyboard_interrupt():
    # The stop reaches every call in flight: the other thread's sweep raises too, never a short campaign.
    r = subprocess.run([sys.executable, "-c", OTHER_THREAD, str(HOVER), str(SWEEP)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["interrupted"], r.stdout + r.stderr


# ---------------------------------------------------------------------------------------------------
# VectorEnv: many copies in one call


def _noisy_hover(duration_s, **more):
    """A short hover with sensor noise (so the seeds show); `more` sets further keys."""
    return quadtrack.load_scenario(HOVER, overrides={"duration_s": duration_s, "sensors.position_noise_m": 0.01,
                                                     "sensors.euler_noise_rad": 0.002, **more})


def test_vector_env_copies_step_as_single_envs_seeded_seed_plus_i_through_an_end_and_its_autoreset():
    # GIVEN 5 copies of a noisy hover on 2 threads, and 5 single Envs reset with seeds 11 + i; a tight
    # divergence bound (5 cm) so that a copy let fall ends within the test
    s = _noisy_hover(0.2, **{"simulation.max_position_error_m": 0.05})
    n, falling = 5, 3
    vec = quadtrack.VectorEnv(s, num_envs=n, num_threads=2)
    envs = [quadtrack.Env(s) for _ in range(n)]
    obs, infos = vec.reset(seed=11)
    for i, e in enumerate(envs):
        o, info = e.reset(seed=11 + i)
        np.testing.assert_array_equal(obs[i], o)
    assert infos["t"].shape == (n,) and not infos["t"].any()
    # WHEN every copy flies its scenario controller, but copy 3 gets no thrust (it falls 5 cm in ~0.1 s:
    # terminated), and the whole batch runs past the 0.2 s duration (truncated, then autoreset)
    ended = [False] * n
    saw = {"terminated": False, "truncated": False, "autoreset": False}
    for step in range(260):
        actions = vec.controller_action().copy()
        for i, e in enumerate(envs):
            if ended[i]:
                assert not actions[i].any()  # a copy about to be reset is given zeros (ignored)
                continue
            # THEN each copy's controller is the single Env's: the same arithmetic, to 1e-12 (in fact exact)
            np.testing.assert_allclose(actions[i], e.controller_action(), rtol=0, atol=1e-12)
        actions[falling] = 0.0
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, e in enumerate(envs):
            if ended[i]:  # next-step autoreset: the first observation, reward 0, no flags
                o, info = e.reset()  # keeps its seed, as the copy does
                np.testing.assert_array_equal(obs[i], o)
                assert rewards[i] == 0.0 and not terminated[i] and not truncated[i] and infos["t"][i] == 0.0
                ended[i] = False
                saw["autoreset"] = True
                continue
            o, r, term, trunc, info = e.step(actions[i])
            # AND the observations, rewards, flags and infos are the single Env's to 1e-12
            np.testing.assert_allclose(obs[i], o, rtol=0, atol=1e-12, err_msg=f"copy {i}, step {step}")
            assert rewards[i] == pytest.approx(r, rel=0, abs=1e-12)
            assert (terminated[i], truncated[i]) == (term, trunc)
            assert infos["t"][i] == pytest.approx(info["t"], abs=1e-12)
            np.testing.assert_allclose(infos["position_ref"][i], info["position_ref"], rtol=0, atol=1e-12)
            if term or trunc:
                assert vec.reasons()[i] == info["reason"]
                ended[i] = True
                saw["terminated" if term else "truncated"] = True
    assert saw == {"terminated": True, "truncated": True, "autoreset": True}
    assert vec.episodes()[falling] > vec.episodes()[0]  # the falling copy restarted more often


def test_vector_env_closed_loop_of_copy_0_reproduces_run():
    # Copy 0's seeds are the scenario's own: stepped with its controller it is quadtrack.run, to the bit.
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 0.5, "simulation.log_rate_hz": 1000})
    r = quadtrack.run(s)
    vec = quadtrack.VectorEnv(s, num_envs=3, num_threads=2)
    obs, _ = vec.reset()
    states = [obs[0].copy()]
    for _ in range(len(r.trajectory["t"]) - 1):
        obs, _, terminated, truncated, _ = vec.step(vec.controller_action())
        states.append(obs[0].copy())
    assert truncated.all() and not terminated.any()
    states = np.array(states)
    for j, name in enumerate(quadtrack.STATE_COLUMNS):
        np.testing.assert_array_equal(states[:, j], r.trajectory[name], err_msg=name)


# circle_uncertainty's ±40 % on all three principal inertias draws some plants that fail validation (no
# rigid body's inertia, which a sweep counts invalid_config); scaling Ixx and Iyy only up keeps them valid.
VALID_BOX = {"uncertainty.parameters": {"mass": [0.6, 1.4], "Ixx": [1.0, 1.4], "Iyy": [1.0, 1.4]}}


def _uncertain(**overrides):
    return quadtrack.load_scenario(CIRCLE_UNCERTAINTY, overrides={**VALID_BOX, **overrides})


def _flown(vec, steps, seed):
    obs, _ = vec.reset(seed=seed)
    out = [obs.copy()]
    for _ in range(steps):
        obs, rewards, terminated, truncated, infos = vec.step(vec.controller_action())
        out += [obs.copy(), rewards.copy(), terminated.copy(), truncated.copy(), infos["t"].copy()]
    return out + [vec.factors.copy(), vec.episodes()]


def test_vector_env_results_do_not_depend_on_the_thread_count():
    # Each copy is stepped whole by one thread, in fixed chunks: 1, 2 and 3 threads give the same bits,
    # through ends and autoresets (0.15 s episodes) and with each episode's plant redrawn.
    # 200 copies: a call splits them into min(threads, 4) chunks (at least 64 copies each), so 1, 2 and 3
    # threads each split them differently.
    s = _uncertain(duration_s=0.15, **{"sensors.position_noise_m": 0.01})
    runs = [_flown(quadtrack.VectorEnv(s, num_envs=200, num_threads=t, redraw="reset"), 400, seed=5) for t in (1, 2, 3)]
    for other in runs[1:]:
        assert len(other) == len(runs[0])
        for a, b in zip(runs[0], other):
            assert a.dtype == b.dtype and np.array_equal(a, b)
    assert runs[0][-1].min() >= 2  # every copy went through at least two autoresets


TWO_THREADS_ONE_ENV = r"""
import sys, threading
import numpy as np
import quadtrack
vec = quadtrack.VectorEnv(quadtrack.load_scenario(sys.argv[1], {"duration_s": 100}), num_envs=256, num_threads=2)
vec.reset(seed=1)
hover = np.zeros((256, 4))
hover[:, 0] = 0.74 * 9.81  # [U1, tau_B] in wrench mode; every step the same action: only the count of steps matters
def worker():
    for _ in range(200):
        vec.step(hover)
threads = [threading.Thread(target=worker) for _ in range(2)]
for t in threads: t.start()
for t in threads: t.join()
both = vec.state(7)["position_m"].copy()
vec.reset(seed=1)
for _ in range(400):
    vec.step(hover)
print(int(np.array_equal(both, vec.state(7)["position_m"])))
"""


def test_vector_env_calls_from_two_threads_are_taken_one_at_a_time():
    # Two Python threads stepping one env: each step is whole (the copies, arrays and pool are shared), so
    # 2 x 200 steps end where 400 steps of one thread do. Without the lock this deadlocked the pool (2
    # threads) or mixed the steps. In a child with a timeout, so that a deadlock fails instead of hanging.
    r = subprocess.run([sys.executable, "-c", TWO_THREADS_ONE_ENV, str(HOVER)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["1"], r.stdout + r.stderr


def test_vector_env_plants_are_the_sweep_s_draws_and_fly_as_the_sweep_s_samples():
    s = _uncertain(duration_s=0.3, **{"uncertainty.seed": 3, "sensors.position_noise_m": 0.01})
    n = 6
    vec = quadtrack.VectorEnv(s, num_envs=n)
    runs, _ = quadtrack.sweep(s, samples=n, threads=1)
    assert vec.parameter_names == ["mass", "Ixx", "Iyy"]
    # The sweep's runs.csv writes the factors with 17 significant digits: they read back exactly.
    np.testing.assert_array_equal(vec.factors, np.column_stack([runs[p] for p in vec.parameter_names]))
    # Copy i is the sweep's sample i: its factors on the plant and its sensor seed offset by 104729 i.
    vec.reset()
    base_seed = s.to_dict()["sensors"]["seed"]
    for i in (0, 4):
        f = vec.factors[i]
        sample = s.with_overrides({"plant.mass_scale": float(f[0]), "plant.inertia_scale": [float(f[1]), float(f[2]), 1.0],
                                   "sensors.seed": base_seed + 104729 * i})
        env = quadtrack.Env(sample)
        env.reset()
        vec.reset()
        for _ in range(50):
            a = vec.controller_action()
            np.testing.assert_array_equal(a[i], env.controller_action())
            obs, *_ = vec.step(a)
            o, *_ = env.step(a[i])
            np.testing.assert_array_equal(obs[i], o)


def test_vector_env_redraws_each_episode_s_plant_from_the_same_plan_reseeded():
    s = _uncertain(duration_s=0.05, **{"uncertainty.seed": 3})
    n = 4
    vec = quadtrack.VectorEnv(s, num_envs=n, redraw="reset")
    first = vec.factors.copy()
    vec.reset()  # not stepped since construction: still episode 0
    np.testing.assert_array_equal(vec.factors, first)
    vec.step(vec.controller_action())
    vec.reset()  # a new episode: drawn again, as the plan seeded 3 + 1000003 would be by the sweep
    assert (vec.episodes() == 1).all()
    runs, _ = quadtrack.sweep(s, samples=n, seed=3 + 1000003, threads=1)
    np.testing.assert_array_equal(vec.factors, np.column_stack([runs[p] for p in vec.parameter_names]))
    vec.reset(seed=0)  # a seeded reset restarts the count: the construction's draw again
    np.testing.assert_array_equal(vec.factors, first)
    # Without redraw a new episode keeps the plant.
    fixed = quadtrack.VectorEnv(s, num_envs=n)
    fixed.step(fixed.controller_action())
    fixed.reset()
    np.testing.assert_array_equal(fixed.factors, first)
    with pytest.raises(ValueError, match="uncertainty section"):
        quadtrack.VectorEnv(HELIX, num_envs=2, redraw="reset")
    with pytest.raises(ValueError, match="vertices"):
        quadtrack.VectorEnv(s.with_overrides({"uncertainty.sampling": "vertices"}), num_envs=2, redraw="reset")


def test_vector_env_refuses_a_draw_with_plants_that_fail_validation_naming_the_first_and_the_count():
    # The shipped box draws some inertias that are no rigid body's: a copy cannot skip its flight as a
    # sweep's sample does, so the batch is refused, naming the first such copy and how many there are.
    with pytest.raises(ValueError, match=r"copy \d+( \(and \d+ more of the 50\))?: its drawn plant \(uncertainty "
                                         r"sample \d+\): .*inertia.*narrow uncertainty.parameters"):
        quadtrack.VectorEnv(CIRCLE_UNCERTAINTY, num_envs=50, num_threads=2)
    quadtrack.VectorEnv(_uncertain(), num_envs=50, num_threads=2)  # the valid box: taken


def test_vector_env_refuses_bad_actions_naming_copy_and_entry_and_steps_nothing():
    s = quadtrack.load_scenario(HELIX, overrides={"duration_s": 1})
    n = 6
    vec = quadtrack.VectorEnv(s, num_envs=n, num_threads=2)
    vec.reset(seed=1)
    for _ in range(3):
        vec.step(vec.controller_action())
    before = [vec.state(i) for i in range(n)]
    obs_before, t_before = vec._core.obs.copy(), vec._core.time_s.copy()
    good = vec.controller_action().copy()
    bad_values = []
    for value in (math.nan, math.inf, -math.inf):
        a = good.copy()
        a[3, 2] = value
        bad_values.append(a)
    for a in bad_values:
        with pytest.raises(ValueError, match=r"copy 3, entry 2 \(tau_body_y\) is (nan|inf|-inf), not a finite number"):
            vec.step(a)
    shapes = [good[:, :3], good[:-1], good.reshape(-1), good[None], [[1.0, 2.0]] * n]
    for a in shapes:
        with pytest.raises(ValueError, match=r"shape|uneven"):
            vec.step(a)
    for a in (good > 0, good.astype(complex), good.astype(str), good.astype(object), "1"):
        with pytest.raises(ValueError, match="not real numbers|string"):
            vec.step(a)
    # THEN nothing moved: every copy's plant state, time and observation are as before the refusals
    for i in range(n):
        for key, value in vec.state(i).items():
            np.testing.assert_array_equal(value, before[i][key], err_msg=f"copy {i} {key}")
    np.testing.assert_array_equal(vec._core.obs, obs_before)
    np.testing.assert_array_equal(vec._core.time_s, t_before)
    # AND the neighbours are taken: float32 and integer actions, non-contiguous float64 (converted exactly)
    vec.step(good.astype(np.float32))
    vec.step(np.asfortranarray(good))
    vec.step(np.zeros((n, 4), dtype=np.int64))


def test_vector_env_rotor_speeds_refuse_a_negative_speed_by_copy_and_entry():
    s = {"name": "hb", "duration_s": 0.1, "vehicle": {"preset": "hummingbird"}, "reference": {"type": "hover", "position_m": [0, 0, 1]}}
    vec = quadtrack.VectorEnv(s, num_envs=4, action="rotor_speeds", num_threads=2)
    assert vec.obs_layout[-4:] == ["rotor_1", "rotor_2", "rotor_3", "rotor_4"]
    obs, _ = vec.reset()
    assert obs.shape == (4, 16)
    a = vec.controller_action().copy()
    assert (a > 0).all()
    a[1, 0] = -1.0
    with pytest.raises(ValueError, match=r"copy 1, entry 0 \(rotor_1_speed_radps\) is -1 rad/s, outside rotor 1's speed "
                                         r"range \[0, 1500\] rad/s"):
        vec.step(a)
    a[1, 0] = 0.0  # the edge: a stopped rotor is a speed
    vec.step(a)
    with pytest.raises(quadtrack.ConfigError, match="rotor_speeds' needs the speed model"):
        quadtrack.VectorEnv(HELIX, num_envs=2, action="rotor_speeds")


def test_vector_env_refuses_a_num_envs_beyond_memory_before_building_it():
    # 2^31 - 1 copies need terabytes: refused at once with the numbers, nothing allocated.
    t = time.perf_counter()
    with pytest.raises(quadtrack.ConfigError, match=r"num_envs: 2147483647 copies need about .* MiB .* use num_envs \d+ or fewer"):
        quadtrack.VectorEnv(HELIX, num_envs=2**31 - 1)
    assert time.perf_counter() - t < 5  # refused from one copy's measured size, not by trying
    for bad in (0, -1, 2**31, True, 2.0):
        with pytest.raises(ValueError, match="num_envs"):
            quadtrack.VectorEnv(HELIX, num_envs=bad)
    with pytest.raises(ValueError, match="num_threads"):
        quadtrack.VectorEnv(HELIX, num_envs=2, num_threads=0)


def test_vector_env_under_an_address_space_limit_takes_what_fits_and_refuses_what_does_not():
    # In a child with RLIMIT_AS = what it maps now + 400 MiB: 100 copies fit, 10 million do not, and the
    # refusal names the limit and a count that would fit.
    code = f"""
import resource, sys
sys.path[:0] = {sys.path!r}
import quadtrack
s = quadtrack.load_scenario({str(HELIX)!r}, overrides={{"duration_s": 1}})
used = int(open("/proc/self/statm").read().split()[0]) * resource.getpagesize()
resource.setrlimit(resource.RLIMIT_AS, (used + 400 * 2**20, resource.RLIM_INFINITY))
quadtrack.VectorEnv(s, num_envs=100).step(__import__("numpy").zeros((100, 4)))
try:
    quadtrack.VectorEnv(s, num_envs=10_000_000)
except quadtrack.ConfigError as e:
    print(e)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "RLIMIT_AS" in out.stdout and "use num_envs" in out.stdout, out.stdout


# --- open loop and the actuator's range ----------------------------------------------------------------

HB_OPEN = {"name": "hb_open", "duration_s": 0.5, "vehicle": {"preset": "hummingbird"},
           "initial_state": {"position_m": [100.0, 0.0, 0.0]}}
HB_KF = 5.57e-6  # the hummingbird preset's k_F [N/(rad/s)^2] (RotorPy's hummingbird_params.py)


def test_an_env_without_a_reference_flies_its_plant_open_loop_and_makes_up_no_reference():
    # GIVEN the hummingbird with no reference, 100 m from the origin WHEN stepped at hover speed for the
    # whole duration THEN every step works and the episode ends truncated at the duration, not terminated:
    # there is no reference to be 10 m (simulation.max_position_error_m) away from.
    env = quadtrack.Env(HB_OPEN, action="rotor_speeds")
    assert not env.has_reference and not env.scenario.has_reference
    obs, info = env.reset()
    assert info["position_ref"] is None and info["yaw_ref"] is None
    hover = math.sqrt(0.5 * 9.81 / (4 * HB_KF))  # m g = 4 k_F w^2 (469 rad/s)
    steps, ended = 0, None
    while ended is None:
        obs, reward, terminated, truncated, info = env.step([hover] * 4)
        steps += 1
        assert math.isnan(reward)  # the default reward needs a reference: unavailable, not 0
        if terminated or truncated:
            ended = (terminated, truncated, info["reason"])
    assert ended == (False, True, "")
    assert steps * env.period_s == pytest.approx(0.5, rel=1e-12)
    # Held at hover speed from rest (the motors spun up at t = 0), it stays put: 1e-3 m over 0.5 s is
    # what the speed's rounding from sqrt and the 5 ms motor lag leave.
    assert abs(obs[0] - 100.0) < 1e-9 and abs(obs[2]) < 1e-3
    env.reset()
    with pytest.raises(ValueError, match="no reference"):
        env.controller_action()
    # A reward of one's own works as with a reference.
    own = quadtrack.Env(HB_OPEN, action="rotor_speeds", reward=lambda o, i: -abs(o[2]))
    own.reset()
    assert own.step([hover] * 4)[1] <= 0.0
    # Just outside: the same vehicle with a reference at the origin ends on the first step, 100 m from it.
    anchored = quadtrack.Env({**HB_OPEN, "reference": {"type": "hover", "position_m": [0, 0, 0]}}, action="rotor_speeds")
    anchored.reset()
    _, reward, terminated, _, info = anchored.step([hover] * 4)
    assert terminated and "position error exceeded 10 m" in info["reason"] and reward < -1.0


def test_a_vector_env_without_a_reference_flies_every_copy_open_loop():
    vec = quadtrack.VectorEnv(HB_OPEN, num_envs=3, action="rotor_speeds", num_threads=2)
    assert not vec.has_reference
    obs, infos = vec.reset()
    assert np.isnan(infos["position_ref"]).all()
    hover = math.sqrt(0.5 * 9.81 / (4 * HB_KF))
    obs, rewards, terminated, truncated, infos = vec.step(np.full((3, 4), hover))
    assert np.isnan(rewards).all() and not terminated.any() and not truncated.any()
    assert np.isnan(infos["position_ref"]).all()
    assert np.allclose(obs[:, 0], 100.0, rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="no reference"):
        vec.controller_action()


def test_an_autoreset_step_gives_the_reward_and_infos_env_gives():
    # GIVEN episodes two periods long WHEN a copy ends and its next step autoresets THEN that step's reward is
    # 0 with a reference (nothing was flown) and NaN without one, as every reward of an open-loop Env is;
    # infos carry yaw_ref as Env's info does (NaN where Env gives None).
    hover = math.sqrt(0.5 * 9.81 / (4 * HB_KF))
    for scenario in (HB_OPEN, {**HB_OPEN, "initial_state": {"position_m": [0, 0, 0]},
                               "reference": {"type": "hover", "position_m": [0, 0, 0], "yaw_rad": 0.25}}):
        env = quadtrack.Env(scenario, action="rotor_speeds")
        scenario = {**scenario, "duration_s": 2 * env.period_s, "simulation": {"log_rate_hz": 1 / env.period_s}}
        env = quadtrack.Env(scenario, action="rotor_speeds")
        vec = quadtrack.VectorEnv(scenario, num_envs=2, action="rotor_speeds", copy=True)
        _, info = env.reset()
        _, infos = vec.reset()
        rewards_env, rewards_vec, yaw_vec = [], [], []
        for _ in range(2):
            _, r, _, truncated, info = env.step([hover] * 4)
            _, rv, _, tv, infos = vec.step(np.full((2, 4), hover))
            rewards_env.append(r)
            rewards_vec.append(rv[0])
            yaw_vec.append(infos["yaw_ref"][0])
            if info["yaw_ref"] is None:
                assert math.isnan(infos["yaw_ref"][0])
            else:
                assert infos["yaw_ref"][0] == info["yaw_ref"] == 0.25
        assert truncated and tv.all()
        # the same plant and sums (1e-12: Python's and C++'s sum of three squares may round apart; NaN == NaN)
        np.testing.assert_allclose(rewards_vec, rewards_env, rtol=1e-12, atol=0, equal_nan=True)
        _, reset_reward, terminated, truncated, infos = vec.step(np.full((2, 4), hover))  # the autoreset
        assert not terminated.any() and not truncated.any() and infos["t"][0] == 0.0
        if env.has_reference:
            assert (reset_reward == 0.0).all() and infos["yaw_ref"][0] == 0.25
        else:
            assert np.isnan(reset_reward).all() and np.isnan(infos["yaw_ref"]).all()


def test_env_and_vector_env_messages_name_the_argument_not_the_dict():
    # A scenario given as a dict is "<dict>" to the loader: a message about an argument names the argument.
    cases = [(lambda: quadtrack.VectorEnv({"name": "v", "reference": {"type": "hover"}}, num_envs=2, redraw="reset"),
              "redraw='reset'"),
             (lambda: quadtrack.Env({"name": "v"}, action="rotor_speeds"), "action='rotor_speeds'"),
             (lambda: quadtrack.VectorEnv({"name": "v"}, num_envs=2, action="rotor_speeds"), "action='rotor_speeds'"),
             (lambda: quadtrack.VectorEnv(HB_OPEN, num_envs=2).controller_action(), "controller_action")]
    for make, lead in cases:
        with pytest.raises(ValueError) as refused:
            make()
        m = str(refused.value)
        assert m.startswith(lead) and "<dict>" not in m, m


def test_a_rotor_action_just_outside_its_range_is_shown_apart_from_the_limit():
    # The next double past the top thrust: the message shows both exactly (shortest round trip), so they
    # differ on the page as they do in the check; 9 digits would print the same number twice.
    env = quadtrack.Env({**HB_OPEN, "initial_state": {"position_m": [0, 0, 1]}})
    env.reset()
    top = env.action_range()[0, 1]
    over = float(np.nextafter(top, math.inf))
    with pytest.raises(ValueError) as refused:
        env.step([over, 1.0, 1.0, 1.0])
    m = str(refused.value)
    assert f"is {over!r} N, outside rotor 1's thrust range [0, {top!r}] N" in m, m
    assert repr(over) != repr(top)


def test_an_action_outside_the_rotors_range_is_refused_unless_clipping_is_asked_for():
    s = {**HB_OPEN, "initial_state": {"position_m": [0, 0, 1]}}
    thrusts = quadtrack.Env(s)
    # 12.53 N, the thrust of the top speed (to rounding: the edge itself is the Env's own number)
    f_max = thrusts.action_range()[1, 1]
    assert np.allclose(thrusts.action_range(), [[0.0, HB_KF * 1500.0 ** 2]] * 4, rtol=1e-15, atol=0)
    thrusts.reset()
    # A rotor speed sent as a thrust (470 "N"): refused naming the entry, the value and the range.
    # The limit is printed exactly: k_F 1500^2 is 12.532499999999999 in doubles, so an action of 12.5325
    # is outside it, and a message saying "12.5325" would hide why.
    with pytest.raises(ValueError, match=r"action\[2\] \(rotor_3\) is 470 N, outside rotor 3's thrust range "
                                         r"\[0, 12.532499999999999\] N; pass clip_actions=True"):
        thrusts.step([1.2, 1.2, 470.0, 1.2])
    assert thrusts.time_s == 0.0  # nothing was stepped
    # Each edge is inside; just beyond it is not.
    thrusts.step([0.0, f_max, 1.2, 1.2])
    for bad in (-1e-9, f_max * (1 + 1e-12)):
        with pytest.raises(ValueError, match=r"action\[1\]"):
            thrusts.step([1.2, bad, 1.2, 1.2])
    speeds = quadtrack.Env(s, action="rotor_speeds")
    assert np.allclose(speeds.action_range(), [[0.0, 1500.0]] * 4, rtol=1e-15, atol=0)
    speeds.reset()
    with pytest.raises(ValueError, match=r"action\[3\] \(rotor_4_speed_radps\) is 1500.5 rad/s, outside rotor 4's speed "
                                         r"range \[0, 1500\] rad/s"):
        speeds.step([470, 470, 470, 1500.5])
    speeds.step([470, 470, 470, 1500.0])
    # With clip_actions=True an action outside is clipped to the range (a negative speed to 0, RotorPy's
    # np.clip of its rotor speed commands): the same flight, bit for bit, as sending the clipped values,
    # flagged saturated (the in-range twin is not).
    clipped = quadtrack.Env(s, action="rotor_speeds", clip_actions=True)
    twin = quadtrack.Env(s, action="rotor_speeds")
    clipped.reset(), twin.reset()
    for _ in range(5):
        oc, *_, ic = clipped.step([-50.0, 2000.0, 470.0, 470.0])
        ot, *_, it = twin.step([0.0, 1500.0, 470.0, 470.0])
        assert np.array_equal(oc, ot)
        assert ic["saturated"] and not it["saturated"]
    clipped_thrust = quadtrack.Env(s, clip_actions=True)
    clipped_thrust.reset()
    clipped_thrust.step([470.0, 1.2, 1.2, 1.2])
    # rotor 1 at the top of its range (1e-15: the motor state is a speed, sqrt(f / k_F), squared back)
    assert clipped_thrust.state()["rotor_thrust_n"][0] == pytest.approx(f_max, rel=1e-15)
    with pytest.raises(ValueError, match="clip_actions"):
        quadtrack.Env(s, clip_actions="yes")


def test_a_vector_env_refuses_or_clips_each_copys_action_as_the_env_does():
    s = {**HB_OPEN, "initial_state": {"position_m": [0, 0, 1]}}
    vec = quadtrack.VectorEnv(s, num_envs=2, action="rotor_speeds")
    vec.reset()
    a = np.full((2, 4), 470.0)
    a[1, 2] = 1600.0
    with pytest.raises(ValueError, match=r"actions\[1, 2\]: copy 1, entry 2 \(rotor_3_speed_radps\) is 1600 rad/s, "
                                         r"outside rotor 3's speed range \[0, 1500\] rad/s.*nothing was stepped"):
        vec.step(a)
    clip = quadtrack.VectorEnv(s, num_envs=2, action="rotor_speeds", clip_actions=True, copy=True)
    clip.reset()
    a = np.array([[470.0, 470.0, 1600.0, -3.0], [470.0, 470.0, 1500.0, 0.0]])  # copy 1: copy 0's, clipped
    for _ in range(5):
        obs, _, _, _, infos = clip.step(a)
        assert np.array_equal(obs[0], obs[1])
        assert list(infos["saturated"]) == [True, False]
    with pytest.raises(ValueError, match="clip_actions"):
        quadtrack.VectorEnv(s, num_envs=2, clip_actions=1)
