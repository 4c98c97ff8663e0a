#!/usr/bin/env bash
# Runs the benchmark suite (Release build) and the CLI timing of `quadtrack reproduce --no-figures`,
# then writes docs/PERFORMANCE.md from the measurements. Not part of the tests. About two minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
# results/bench is replaced only under the ownership rule (docs/guarantees.md), as the other scripts do:
# the measurements go to a private staging folder beside it, which a failure or an interrupt removes, and
# are published with their manifest, so that a later scripts/reproduce.sh recognises the folder as its own.
out=results/bench
"$py" tools/safeio.py check docs/PERFORMANCE.md
stage=$("$py" tools/safeio.py stage "$out")
export QT_BENCH_STAGE="$stage"
trap 'rm -rf -- "$stage"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP
build/bin/quadtrack_bench --benchmark_repetitions=7 --benchmark_report_aggregates_only=false \
  --benchmark_filter='^BM_(Inner|Mpc|ConstrainedMpc|Plant|Rk4|FloorRk4|ClosedLoop|PaperHelix|SweepThroughput|ControllerUpdate)' \
  --benchmark_out="$stage"/kernels.json --benchmark_out_format=json
build/bin/quadtrack_bench --benchmark_filter='^BM_Sweep10000Runs' \
  --benchmark_out="$stage"/sweep10k.json --benchmark_out_format=json
# Whole-command timing: 7 runs of reproduce without figures, and of one `run` of the paper helix.
"$py" - <<'PY'
import json, os, subprocess, time
stage = os.environ["QT_BENCH_STAGE"]
def timed(cmd, n=7):
    out = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        out.append(time.perf_counter() - t)
    return out
json.dump({
    "reproduce_no_figures_s": timed(["build/bin/quadtrack", "reproduce", "--no-figures", "--out", os.path.join(stage, "reproduce")]),
    "run_paper_helix_s": timed(["build/bin/quadtrack", "run", "scenarios/paper_helix.yaml", "--out", os.path.join(stage, "run")]),
    "run_paper_helix_no_log_s": timed(["build/bin/quadtrack", "run", "scenarios/paper_helix.yaml", "--no-log", "--out", os.path.join(stage, "run_nolog")]),
    "version_s": timed(["build/bin/quadtrack", "--version"]),
    "validate_s": timed(["build/bin/quadtrack", "validate", "scenarios/paper_helix.yaml"]),
    "run_paper_helix_tmpfs_s": timed(["build/bin/quadtrack", "run", "scenarios/paper_helix.yaml", "--out", "/dev/shm/quadtrack_bench_run"]),
}, open(os.path.join(stage, "cli.json"), "w"), indent=2)
PY
# Real-time budgets per controller (quadtrack run --timing), and the profile of a closed-loop step.
for c in underactuated_hinf fully_actuated_hinf_mpcxyz cascade_pid geometric_se3; do
  build/bin/quadtrack run scenarios/paper_helix.yaml --timing --no-log --no-figures --set controller.type=$c \
    --out "$stage"/timing_run > /dev/null
  cp "$stage"/timing_run/timing.json "$stage"/timing_$c.json
done
rm -f "$stage"/profile.txt
if command -v perf > /dev/null; then
  perf record -q -e cpu-clock -o "$stage"/perf.data build/bin/quadtrack_bench --benchmark_filter='^BM_ClosedLoopStep$' \
    --benchmark_min_time=3 > /dev/null 2>&1 &&
    perf report -i "$stage"/perf.data --no-children --stdio 2> /dev/null > "$stage"/profile.txt || true
fi
# What the Python binding adds (build/python holds the module; setup.sh built everything).
PYTHONPATH=build/python "$py" scripts/bench_python.py "$stage"/python.json > /dev/null
# Many vehicles per call: quadtrack.VectorEnv's vehicle-steps per second against the single Env's.
PYTHONPATH=build/python "$py" scripts/bench_vector.py "$stage"/vector.json > /dev/null
"$py" tools/perf_data.py "$stage"/kernels.json "$stage"/sweep10k.json "$stage"/cli.json "$stage"/performance.json \
  docs/data/perf_ab.json "$stage"/profile.txt "$stage"/python.json "$stage"/vector.json
"$py" tools/safeio.py publish "$stage" "$out" "scripts/bench.sh"
trap - EXIT
"$py" tools/render_page.py tools/templates/PERFORMANCE.md.j2 "$out"/performance.json docs/PERFORMANCE.md
echo "wrote docs/PERFORMANCE.md"
