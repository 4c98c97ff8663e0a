#!/usr/bin/env python3
"""`quadtrack campaign slurm --submit` against a real single-node Slurm (Debian's slurmctld, slurmd, munge).

Usage: test_slurm_campaign.py QUADTRACK_BINARY

Starts munged, slurmctld and slurmd on localhost from a minimal slurm.conf written here (proctrack/linuxproc,
task/none, no cgroups, accounting off, ports picked free, everything under one temporary directory),
submits a 4-shard campaign into a directory whose name has a space, an apostrophe and `$(...)`, waits for
the merge job (bounded), and checks that the merged runs.csv and summary.json are byte-identical to the
unsharded sweep's. Then it deletes one shard's output, runs the command again and checks that only that
shard ran again (the other shards' files are untouched) and the merge is still identical; and that a
re-run with another scenario is refused. The daemons are stopped at the end by their pids.

Exit 77 (CTest: skipped) with the reason when the daemons cannot start here (not root, packages
missing), unless QUADTRACK_REQUIRE_SLURM=1 (scripts/test.sh sets it when run as root, as in CI): then
that is a failure.
"""
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIO = os.path.join(SOURCE, "scenarios", "circle_uncertainty.yaml")
SWEEP_ARGS = ["--samples", "8", "--set", "duration_s=4"]
TIMEOUT_S = 240  # per wait for the jobs; the 8 runs of 4 s take well under a second each


def skip_or_fail(reason):
    if os.environ.get("QUADTRACK_REQUIRE_SLURM") == "1":
        print(f"FAIL: the Slurm test must run here (QUADTRACK_REQUIRE_SLURM=1) but: {reason}")
        sys.exit(1)
    print(f"SKIPPED: {reason}")
    sys.exit(77)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(what, predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.25)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class Cluster:
    def __init__(self, root):
        self.root = root
        self.pidfiles = []
        self.controller_started = False
        self.env = dict(os.environ, SLURM_CONF=os.path.join(root, "slurm.conf"))

    def start(self):
        m = os.path.join(self.root, "munge")
        os.makedirs(m)
        os.chmod(self.root, 0o755)
        os.chmod(m, 0o755)  # munged wants its socket's directory searchable by all and not writable by them
        key = os.path.join(m, "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        self.socket = os.path.join(m, "munge.socket")
        pid = os.path.join(m, "munged.pid")
        self.pidfiles.append(pid)
        r = subprocess.run(["munged", f"--socket={self.socket}", f"--key-file={key}", f"--pid-file={pid}",
                            f"--log-file={m}/munged.log", f"--seed-file={m}/munged.seed"], capture_output=True, text=True)
        if r.returncode != 0:
            skip_or_fail(f"munged did not start: {r.stderr.strip()}")
        wait_for("munged's socket", lambda: os.path.exists(self.socket), 20)
        for d in ("state", "spool", "log"):
            os.makedirs(os.path.join(self.root, d))
        conf = f"""ClusterName=quadtrack-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={self.socket}
CredType=cred/munge
StateSaveLocation={self.root}/state
SlurmdSpoolDir={self.root}/spool
SlurmctldPidFile={self.root}/slurmctld.pid
SlurmdPidFile={self.root}/slurmd.pid
SlurmctldLogFile={self.root}/log/slurmctld.log
SlurmdLogFile={self.root}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
NodeName=localhost NodeAddr=127.0.0.1 CPUs={os.cpu_count() or 1} State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.env["SLURM_CONF"], "w") as f:
            f.write(conf)
        for name, argv in (("slurmctld", ["slurmctld", "-f", self.env["SLURM_CONF"]]),
                           ("slurmd", ["slurmd", "-f", self.env["SLURM_CONF"], "-N", "localhost"])):
            self.pidfiles.append(os.path.join(self.root, f"{name}.pid"))
            r = subprocess.run(argv, env=self.env, capture_output=True, text=True)
            if r.returncode != 0:
                skip_or_fail(f"{name} did not start: {r.stderr.strip()} (log: {self.root}/log/{name}.log)")
            self.controller_started = True

        def idle():
            r = subprocess.run(["sinfo", "-h", "-o", "%T"], env=self.env, capture_output=True, text=True)
            return r.returncode == 0 and r.stdout.strip() == "idle"
        try:
            wait_for("the node to come up idle", idle, 60)
        except AssertionError as e:
            skip_or_fail(f"{e}; slurmd log: {self.tail('slurmd')}")

    def tail(self, name):
        try:
            with open(os.path.join(self.root, "log", f"{name}.log")) as f:
                return "".join(f.readlines()[-5:])
        except OSError:
            return "(none)"

    def stop(self):
        if self.controller_started:  # (without a controller scancel waits a minute for it)
            subprocess.run(["scancel", "--user=root"], env=self.env, capture_output=True, timeout=60)
        for pidfile in reversed(self.pidfiles):
            try:
                pid = int(open(pidfile).read().split()[0])
            except (OSError, ValueError, IndexError):
                continue
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            end = time.monotonic() + 10
            while time.monotonic() < end:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.1)
            else:
                os.kill(pid, signal.SIGKILL)

    def wait_jobs(self, ids):
        def gone():
            r = subprocess.run(["squeue", "-h", "-j", ",".join(ids)], env=self.env, capture_output=True, text=True)
            return r.returncode == 0 and r.stdout.strip() == "" or "Invalid job id" in r.stderr
        wait_for(f"jobs {ids} to finish", gone, TIMEOUT_S)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__.strip().splitlines()[2])
    qt = os.path.abspath(sys.argv[1])
    if os.geteuid() != 0:
        skip_or_fail("not root: munged and slurmd need to run as root here")
    missing = [p for p in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo") if not shutil.which(p)]
    if missing:
        skip_or_fail(f"not installed: {' '.join(missing)} (scripts/test.sh installs slurmctld slurmd slurm-client munge)")
    root = tempfile.mkdtemp(prefix="quadtrack-slurm-")
    os.chmod(root, 0o755)  # (mkdtemp makes it 0700; munged wants every directory above its socket searchable)
    cluster = Cluster(os.path.join(root, "cluster"))
    os.makedirs(cluster.root)
    try:
        cluster.start()
        work = os.path.join(root, "work dir")
        os.makedirs(work)
        camp = os.path.join(work, "it's $(echo campaign)")  # a path the shell must never parse
        cmd = [qt, "campaign", "slurm", SCENARIO, *SWEEP_ARGS, "--shards", "4", "--out", camp, "--submit"]

        t0 = time.monotonic()
        r = subprocess.run(cmd, env=cluster.env, capture_output=True, text=True, cwd=work)
        assert r.returncode == 0, r.stdout + r.stderr
        ids = re.findall(r"as job (?:array )?(\d+)", r.stdout)
        assert len(ids) == 2 and "submitted shards 1-4" in r.stdout, r.stdout
        cluster.wait_jobs(ids)
        campaign_s = time.monotonic() - t0
        merged = os.path.join(camp, "merged")
        assert os.path.isfile(os.path.join(merged, "summary.json")), (
            f"no merged summary; merge log: {open(os.path.join(camp, 'logs', 'merge.log')).read()}")
        for f in ("campaign.sbatch", "merge.sbatch"):
            subprocess.run(["bash", "-n", os.path.join(camp, f)], check=True)

        t0 = time.monotonic()
        subprocess.run([qt, "sweep", SCENARIO, *SWEEP_ARGS, "--threads", "1", "--out", os.path.join(root, "unsharded"),
                        "--no-figures"], check=True, stdout=subprocess.DEVNULL)
        sweep_s = time.monotonic() - t0
        for f in ("runs.csv", "summary.json"):
            assert read(os.path.join(merged, f)) == read(os.path.join(root, "unsharded", f)), f"merged {f} differs"
        print(f"[slurm] 4-shard campaign {campaign_s:.1f} s (submit to merged) against the unsharded sweep "
              f"{sweep_s:.1f} s; merged runs.csv and summary.json byte-identical")

        # A shard lost (preempted, timed out): the re-run submits that shard alone, then the merge.
        before = {k: read(os.path.join(camp, f"shard_{k}", "quadtrack.json")) for k in (1, 2, 4)}
        shutil.rmtree(os.path.join(camp, "shard_3"))
        r = subprocess.run(cmd, env=cluster.env, capture_output=True, text=True, cwd=work)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "shards to run: 3\n" in r.stdout and "submitted shards 3 as" in r.stdout, r.stdout
        ids = re.findall(r"as job (?:array )?(\d+)", r.stdout)
        cluster.wait_jobs(ids)
        for k, text in before.items():
            assert read(os.path.join(camp, f"shard_{k}", "quadtrack.json")) == text, f"shard {k} ran again"
        logs = {k: open(os.path.join(camp, "logs", f"shard_{k}.log")).read().count(f"shard {k}/4 on ") for k in (1, 2, 3, 4)}
        assert logs == {1: 1, 2: 1, 3: 2, 4: 1}, logs
        for f in ("runs.csv", "summary.json"):
            assert read(os.path.join(merged, f)) == read(os.path.join(root, "unsharded", f)), f"re-merged {f} differs"
        print("[slurm] re-run after deleting shard 3: only shard 3 ran again; merge still identical")

        # Another scenario into the same campaign directory is refused, and nothing is submitted.
        other = [qt, "campaign", "slurm", SCENARIO, "--samples", "9", "--set", "duration_s=4", "--shards", "4", "--out", camp]
        r = subprocess.run(other, env=cluster.env, capture_output=True, text=True, cwd=work)
        assert r.returncode != 0 and "scenario_hash" in r.stderr, r.stdout + r.stderr
        print("[slurm] a different campaign into the same directory is refused")
    finally:
        cluster.stop()
        shutil.rmtree(root, ignore_errors=True)
    print("PASSED")


if __name__ == "__main__":
    main()
