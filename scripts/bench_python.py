#!/usr/bin/env python3
"""What a call through `import quadtrack` costs against the C++ it wraps (docs/PERFORMANCE.md, "From Python").

Usage: PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py OUT.json   (scripts/bench.sh runs it)

- Env.step: the paper helix stepped for 5 s (5,000 steps at 1 kHz), with the scenario controller's own
  action (env.step(env.controller_action())) and with a fixed action, against the C++ closed loop's time
  per step inside `run()` (metrics wall_time_s / steps of the same scenario, no log).
- run(): the 40 s paper helix through quadtrack.run (log on and off) against a whole `quadtrack run`
  process (CSV written, and --no-log).
Each figure is the median of 7 repetitions; the machine is noisy, so read ratios.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import quadtrack

ROOT = Path(__file__).resolve().parents[1]
BIN = os.environ.get("QUADTRACK_BIN", str(ROOT / "build" / "bin" / "quadtrack"))
HELIX = ROOT / "scenarios" / "paper_helix.yaml"
REPS = 7


def median_of(f, reps=REPS):
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times), max(times)


def main(out_path):
    short = quadtrack.load_scenario(HELIX, overrides={"duration_s": 5})
    env = quadtrack.Env(short)
    steps = round(5 / env.period_s)

    def episode(own):
        env.reset()
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(env.controller_action() if own else [7.26, 0.0, 0.0, 0.0])
            done = term or trunc

    step_own, _, _ = median_of(lambda: episode(True))
    step_fixed, _, _ = median_of(lambda: episode(False))
    cpp_per_step = statistics.median(
        quadtrack.run(short, log=False).metrics["wall_time_s"] for _ in range(REPS)) / (steps + 1)

    helix = quadtrack.load_scenario(HELIX)
    run_log = median_of(lambda: quadtrack.run(helix))
    run_nolog = median_of(lambda: quadtrack.run(helix, log=False))
    with tempfile.TemporaryDirectory() as d:
        cli_log = median_of(lambda: subprocess.run([BIN, "run", str(HELIX), "--out", f"{d}/r", "--no-figures"],
                                                   check=True, stdout=subprocess.DEVNULL))
        cli_nolog = median_of(lambda: subprocess.run([BIN, "run", str(HELIX), "--no-log", "--out", f"{d}/n", "--no-figures"],
                                                     check=True, stdout=subprocess.DEVNULL))
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import quadtrack"], check=True, env=dict(os.environ))
    import_s = time.perf_counter() - t
    data = {
        "reps": REPS,
        "env_step_controller_us": 1e6 * step_own / steps,
        "env_step_fixed_us": 1e6 * step_fixed / steps,
        "cpp_closed_loop_step_us": 1e6 * cpp_per_step,
        "run_log_s": run_log, "run_no_log_s": run_nolog,
        "cli_run_log_s": cli_log, "cli_run_no_log_s": cli_nolog,
        "python_import_process_s": import_s,
    }
    tmp = out_path + ".partial"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2)
    os.replace(tmp, out_path)
    print(json.dumps(data, indent=2))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__.strip().splitlines()[2])
    main(sys.argv[1])
