#!/usr/bin/env python3
"""`quadtrack campaign slurm --submit` against a real two-node Slurm (Debian's slurmctld, slurmd, munge).

Usage: test_slurm_campaign.py QUADTRACK_BINARY

Starts munged, slurmctld and two slurmd on localhost from a minimal slurm.conf written here (proctrack/linuxproc,
task/none, no cgroups, accounting off, ports picked free, everything under one temporary directory): node1
as usual, node2 in its own PID namespace (`unshare --pid --fork --mount-proc`), so that the two see each
other's processes as two machines sharing a file system would, each with one CPU. It submits a 4-shard
campaign into a directory whose name has a space, an apostrophe and `$(...)`, whose shards (about 4 s each)
run at the same time on both nodes, writing their staging folders side by side. While they run it re-runs
the command (nothing is submitted twice) and cancels the last task (the merge, submitted with
--kill-on-invalid-dep, is cancelled with it); the next re-run resubmits that shard alone, reporting why, and
the merged runs.csv and summary.json are byte-identical to the unsharded sweep's. Then it deletes one shard's
output and checks that only that shard runs again, and that a re-run with another scenario is refused. A
third node, node3 (partition `blind`), has the work folder hidden under an empty tmpfs in its own mount
namespace, as a node that cannot see the shared file system: a shard sent there fails without a log of its
own, and the re-run reports what Slurm still knows of it (its state and node, from scontrol). The daemons
are stopped at the end by their pids.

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
# 8 runs of 2000 s of flight, 2 s each: a shard (2 runs) takes about 4 s, long enough to overlap on both nodes.
SWEEP_ARGS = ["--samples", "8", "--set", "duration_s=2000"]
TIMEOUT_S = 240  # per wait for the jobs (the whole campaign takes about 10 s)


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
    def __init__(self, root, hidden):
        self.root = root
        self.hidden = hidden  # the folder node3 cannot see
        self.pidfiles = []
        self.namespaced = []  # node2's slurmd, in its own PID namespace: stopped by its unshare's pid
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
        for d in ("state", "spool/node1", "spool/node2", "spool/node3", "log"):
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
SlurmdSpoolDir={self.root}/spool/%n
SlurmctldPidFile={self.root}/slurmctld.pid
SlurmdPidFile={self.root}/slurmd-%n.pid
SlurmctldLogFile={self.root}/log/slurmctld.log
SlurmdLogFile={self.root}/log/slurmd-%n.log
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
NodeName=node1 NodeHostname=localhost NodeAddr=127.0.0.1 Port={free_port()} CPUs=1 State=UNKNOWN
NodeName=node2 NodeHostname=localhost NodeAddr=127.0.0.1 Port={free_port()} CPUs=1 State=UNKNOWN
NodeName=node3 NodeHostname=localhost NodeAddr=127.0.0.1 Port={free_port()} CPUs=1 State=UNKNOWN
PartitionName=debug Nodes=node1,node2 Default=YES MaxTime=INFINITE State=UP
PartitionName=blind Nodes=node3 MaxTime=INFINITE State=UP
PartitionName=short Nodes=node1,node2 MaxTime=5 State=UP
MaxArraySize=6
"""
        with open(self.env["SLURM_CONF"], "w") as f:
            f.write(conf)
        for name, pidfile, argv in (("slurmctld", "slurmctld.pid", ["slurmctld", "-f", self.env["SLURM_CONF"]]),
                                    ("slurmd-node1", "slurmd-node1.pid", ["slurmd", "-f", self.env["SLURM_CONF"], "-N", "node1"])):
            self.pidfiles.append(os.path.join(self.root, pidfile))
            r = subprocess.run(argv, env=self.env, capture_output=True, text=True)
            if r.returncode != 0:
                skip_or_fail(f"{name} did not start: {r.stderr.strip()} (log: {self.root}/log/{name}.log)")
            self.controller_started = True
        # node2: in the foreground (-D) inside its own PID namespace, where it is pid 1; --kill-child ends it
        # with its unshare.
        log = open(os.path.join(self.root, "log", "slurmd-node2.out"), "w")
        self.namespaced.append(subprocess.Popen(
            ["unshare", "--pid", "--fork", "--mount-proc", "--kill-child", "slurmd", "-D", "-f", self.env["SLURM_CONF"],
             "-N", "node2"], env=self.env, stdout=log, stderr=subprocess.STDOUT))
        # node3: the same, and in its own mount namespace the work folder is an empty tmpfs (a node where the
        # shared file system is not mounted).
        log3 = open(os.path.join(self.root, "log", "slurmd-node3.out"), "w")
        self.namespaced.append(subprocess.Popen(
            ["unshare", "--pid", "--fork", "--mount-proc", "--kill-child", "sh", "-c",
             'mount -t tmpfs blind "$0" && exec slurmd -D -f "$1" -N node3', self.hidden, self.env["SLURM_CONF"]],
            env=self.env, stdout=log3, stderr=subprocess.STDOUT))

        def idle():
            r = subprocess.run(["sinfo", "-h", "-N", "-o", "%N %T"], env=self.env, capture_output=True, text=True)
            # (one line per node and partition)
            return r.returncode == 0 and set(r.stdout.strip().split("\n")) == {"node1 idle", "node2 idle", "node3 idle"}
        try:
            wait_for("the three nodes to come up idle", idle, 60)
        except AssertionError as e:
            skip_or_fail(f"{e}; slurmd logs: {self.tail('slurmd-node1')} {self.tail('slurmd-node2')} {self.tail('slurmd-node3')}")

    def tail(self, name):
        try:
            with open(os.path.join(self.root, "log", f"{name}.log")) as f:
                return "".join(f.readlines()[-5:])
        except OSError:
            return "(none)"

    def stop(self):
        if self.controller_started:  # (without a controller scancel waits a minute for it)
            subprocess.run(["scancel", "--user=root"], env=self.env, capture_output=True, timeout=60)
        for p in self.namespaced:
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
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

    def wait_jobs(self, ids, timeout=TIMEOUT_S):
        def gone():
            r = subprocess.run(["squeue", "-h", "-j", ",".join(ids)], env=self.env, capture_output=True, text=True)
            return r.returncode == 0 and r.stdout.strip() == "" or "Invalid job id" in r.stderr
        wait_for(f"jobs {ids} to finish", gone, timeout)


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
    work = os.path.join(root, "work dir")
    os.makedirs(work)
    cluster = Cluster(os.path.join(root, "cluster"), work)
    os.makedirs(cluster.root)
    try:
        cluster.start()
        camp = os.path.join(work, "it's $(echo campaign)")  # a path the shell must never parse
        # The site's preamble every job runs first: here it starts node2's shards a second after node1's, so
        # that each shard on node2 begins while one on node1 is writing its staging folder beside it (before
        # the staging marker named the node, node2's shard took that folder for a dead leftover and removed it).
        preamble = os.path.join(root, "site preamble.sh")
        with open(preamble, "w") as f:
            f.write('export QUADTRACK_SITE_PREAMBLE=1\nif [ "${SLURMD_NODENAME:-}" = node2 ]; then sleep 1; fi\n')
        # The first submission names the site's settings; every re-run below leaves them out and must reuse them.
        first = [qt, "campaign", "slurm", SCENARIO, *SWEEP_ARGS, "--shards", "4", "--out", camp, "--submit",
                 "--preamble", preamble, "--account", "quadtrack_test"]
        cmd = [qt, "campaign", "slurm", SCENARIO, *SWEEP_ARGS, "--shards", "4", "--out", camp, "--submit"]

        def run(argv):
            r = subprocess.run(argv, env=cluster.env, capture_output=True, text=True, cwd=work, timeout=120)
            assert r.returncode == 0, r.stdout + r.stderr
            return r.stdout

        def squeue(*args):
            r = subprocess.run(["squeue", "-h", *args], env=cluster.env, capture_output=True, text=True)
            return r.stdout.split("\n") if r.returncode == 0 else []

        t0 = time.monotonic()
        out = run(first)
        ids = re.findall(r"as job (?:array )?(\d+)", out)
        assert len(ids) == 2 and "submitted shards 1-4" in out, out
        array, merge = ids
        resubmissions = 0
        # Shards run at the same time on both nodes, staging side by side in the campaign folder.
        wait_for("shards running on both nodes at once",
                 lambda: {line.split()[0] for line in squeue("-r", "-j", array, "-t", "RUNNING", "-o", "%N")
                          if line.strip()} == {"node1", "node2"}, 60)
        # A re-run while they are queued and running submits nothing: it reports each shard and the merge.
        out = run(cmd)
        assert "submitted shards" not in out and "submitted the merge" not in out, out
        assert f"the merge is already queued as job {merge}" in out, out
        assert "running (job " in out and "queued (job " in out, out
        jobs = [line for line in squeue("-o", "%i") if line.strip()]
        assert not any(j.split("_")[0] not in (array, merge) for j in jobs), jobs
        # Cancel the last shard while it waits: the merge (--kill-on-invalid-dep=yes) goes with it.
        subprocess.run(["scancel", f"{array}_4"], env=cluster.env, check=True)
        wait_for("the merge to be cancelled with its shard", lambda: not [x for x in squeue("-j", merge) if x.strip()], 60)
        cluster.wait_jobs([array])
        assert not os.path.exists(os.path.join(camp, "merged")), "no merge ran"
        # The re-run resubmits that shard alone, saying why, and a new merge.
        out = run(cmd)
        assert f"shard 4: to resubmit (job {array}_4 ended" in out and "submitted shards 4 as" in out, out
        assert "shard 1: done" in out and "shard 3: done" in out, out
        resubmissions += 1
        ids = re.findall(r"as job (?:array )?(\d+)", out)
        account = subprocess.run(["scontrol", "show", "job", ids[0]], env=cluster.env, capture_output=True, text=True).stdout
        assert "Account=quadtrack_test" in account, account  # the kept site setting reached sbatch again
        cluster.wait_jobs(ids)
        campaign_s = time.monotonic() - t0
        merged = os.path.join(camp, "merged")
        assert os.path.isfile(os.path.join(merged, "summary.json")), (
            f"no merged summary; merge log: {open(os.path.join(camp, 'logs', 'merge.log')).read()}")
        assert len(leftovers := [n for n in os.listdir(camp) if ".partial-" in n]) == 0, leftovers
        kept = [n for n in os.listdir(camp) if re.fullmatch(r"preamble-[0-9a-f]{16}\.sh", n)]
        assert len(kept) == 1 and open(os.path.join(camp, kept[0])).read() == open(preamble).read(), kept
        slurm_logs = sorted(n for n in os.listdir(os.path.join(camp, "logs")) if n.startswith("slurm-"))
        assert len(slurm_logs) >= 5, slurm_logs  # Slurm's own output, per task (%A_%a) and for the merges
        for f in ("campaign.sbatch", "merge.sbatch"):
            subprocess.run(["bash", "-n", os.path.join(camp, f)], check=True)

        t0 = time.monotonic()
        subprocess.run([qt, "sweep", SCENARIO, *SWEEP_ARGS, "--threads", "1", "--out", os.path.join(root, "unsharded"),
                        "--no-figures"], check=True, stdout=subprocess.DEVNULL)
        sweep_s = time.monotonic() - t0
        for f in ("runs.csv", "summary.json"):
            assert read(os.path.join(merged, f)) == read(os.path.join(root, "unsharded", f)), f"merged {f} differs"
        print(f"[slurm] 4-shard campaign on two nodes {campaign_s:.1f} s (submit to merged, with a cancelled shard and "
              f"{resubmissions} resubmission) against the unsharded sweep {sweep_s:.1f} s; merged runs.csv and summary.json "
              f"byte-identical")

        # A shard lost (preempted, timed out): the re-run submits that shard alone, then the merge.
        before = {k: read(os.path.join(camp, f"shard_{k}", "quadtrack.json")) for k in (1, 2, 4)}
        shutil.rmtree(os.path.join(camp, "shard_3"))
        r = subprocess.run(cmd, env=cluster.env, capture_output=True, text=True, cwd=work)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "shards to run: 3\n" in r.stdout and "submitted shards 3 as" in r.stdout, r.stdout
        assert "shard 3: to resubmit" in r.stdout, r.stdout
        ids = re.findall(r"as job (?:array )?(\d+)", r.stdout)
        cluster.wait_jobs(ids)
        for k, text in before.items():
            assert read(os.path.join(camp, f"shard_{k}", "quadtrack.json")) == text, f"shard {k} ran again"
        logs = {k: open(os.path.join(camp, "logs", f"shard_{k}.log")).read().count(f"shard {k}/4 on ") for k in (1, 2, 3, 4)}
        # (shard 4 ran once or twice: it was cancelled above while it waited, or just after it started)
        assert {k: logs[k] for k in (1, 2, 3)} == {1: 1, 2: 1, 3: 2} and logs[4] in (1, 2), logs
        for f in ("runs.csv", "summary.json"):
            assert read(os.path.join(merged, f)) == read(os.path.join(root, "unsharded", f)), f"re-merged {f} differs"
        print("[slurm] re-run after deleting shard 3: only shard 3 ran again; merge still identical")

        # Preflight: what Slurm would refuse (or hold forever) is exit 2 with Slurm's own word, before anything
        # is written or submitted.
        for extra, words in ((["--partition", "nosuch"], "Invalid partition"),
                             (["--partition", "short", "--time", "10"], "over partition short's MaxTime"),
                             (["--shards", "6"], "MaxArraySize 6"),
                             (["--time", "1:2:3:4"], "expected a Slurm time"),
                             (["--shards", "9"], "more shards than the campaign's 8 samples"),
                             (["--account", "a b"], "--account")):
            fresh = os.path.join(work, "preflight")
            shards = [] if "--shards" in extra else ["--shards", "4"]
            argv = [qt, "campaign", "slurm", SCENARIO, *SWEEP_ARGS, *shards, "--out", fresh, "--submit", *extra]
            r = subprocess.run(argv, env=cluster.env, capture_output=True, text=True, cwd=work, timeout=60)
            assert r.returncode == 2 and words in r.stderr and "internal error" not in r.stderr, (extra, r.stdout + r.stderr)
            assert not os.path.exists(fresh), extra
        print("[slurm] preflight: a bad partition, a time over the partition's limit, an array over MaxArraySize, a bad "
              "--time, more shards than samples and a malformed option are refused before anything is written")

        # Another scenario into the same campaign directory is refused, and nothing is submitted.
        other = [qt, "campaign", "slurm", SCENARIO, "--samples", "9", "--set", "duration_s=4", "--shards", "4", "--out", camp]
        r = subprocess.run(other, env=cluster.env, capture_output=True, text=True, cwd=work)
        assert r.returncode != 0 and "scenario_hash" in r.stderr, r.stdout + r.stderr
        print("[slurm] a different campaign into the same directory is refused")

        # A node that cannot see the campaign folder: its task fails before any log of ours exists, and the
        # re-run names the state and the node from what the controller still keeps of the job.
        t0 = time.monotonic()
        blind = os.path.join(work, "blind campaign")
        blind_cmd = [qt, "campaign", "slurm", SCENARIO, "--samples", "2", "--set", "duration_s=2", "--shards", "1",
                     "--partition", "blind", "--out", blind]
        out = run(blind_cmd + ["--submit"])
        ids = re.findall(r"as job (?:array )?(\d+)", out)
        assert len(ids) == 2, out
        cluster.wait_jobs(ids, timeout=60)  # (a task that cannot open its output fails at once)
        out = run(blind_cmd)
        assert re.search(rf"shard 1: to resubmit \(job {ids[0]}_1 ended [A-Z_]+.* on node node3", out), out
        line = next(x for x in out.splitlines() if "shard 1:" in x).strip()
        print(f"[slurm] a node that cannot see the campaign folder, reported in {time.monotonic() - t0:.1f} s: {line}")
    finally:
        cluster.stop()
        shutil.rmtree(root, ignore_errors=True)
    print("PASSED")


if __name__ == "__main__":
    main()
