#!/usr/bin/env python3
"""Before/after of an optimisation on this noisy machine: two benchmark binaries run alternately.

Usage: bench_ab.py OLD_BENCH NEW_BENCH OUT.json [ROUNDS]

Each round runs OLD then NEW (`--benchmark_repetitions=3`, medians) on the kernels of docs/PERFORMANCE.md;
ROUNDS (default 5) rounds interleave them, so a slow phase of the virtual machine hits both. The JSON holds
every round's medians, the median over rounds, and new/old per kernel. OLD_BENCH is built from the
commit before the change (e.g. `git worktree add /tmp/before HEAD~1`, then a Release build of
quadtrack_bench there, with today's bench/bench_main.cpp copied in so both have the same benchmarks).
"""
import json
import statistics
import subprocess
import sys

from pagedata import write_json_atomic

FILTER = "^BM_(InnerUpdate|Rk4Step|ClosedLoopStep|FloorRk4Quaternion|PaperHelixRun)$"


def medians(binary):
    p = subprocess.run([binary, f"--benchmark_filter={FILTER}", "--benchmark_repetitions=3",
                        "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                       check=True, capture_output=True, text=True)
    out = {}
    for b in json.loads(p.stdout)["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"]
        unit = {"ns": 1, "us": 1e3, "ms": 1e6, "s": 1e9}[b["time_unit"]]
        out[name] = b["ns_per_step"] * 1e9 if name == "BM_ClosedLoopStep" else b["real_time"] * unit
    return out


def main(argv):
    if len(argv) not in (4, 5):
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    old, new, out = argv[1:4]
    rounds = int(argv[4]) if len(argv) == 5 else 5
    runs = {"old": [], "new": []}
    for _ in range(rounds):
        runs["old"].append(medians(old))
        runs["new"].append(medians(new))
    summary = {}
    for k in runs["new"][0]:
        o = statistics.median(r[k] for r in runs["old"])
        n = statistics.median(r[k] for r in runs["new"])
        summary[k] = {"old_ns": o, "new_ns": n, "new_over_old": n / o}
    write_json_atomic(out, {"rounds": rounds, "runs": runs, "summary": summary})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
