"""gleb_study paper --quick --slurm (issue 17, part 3) against a real single-node Slurm.

argv: path of build/tools/gleb_study, an output folder for the study (emptied first).

Starts, as root, in a scratch directory: munged with its own key, socket, pid, log and seed
files; slurmctld and slurmd (Debian's) on a slurm.conf written there (one node, CPUs = 2,
partition 'gleb', munge auth through that socket, state and spool in the scratch directory).
All of it inside a private network namespace (the test re-executes itself under unshare -n):
the daemons' TCP ports are on its loopback only, nothing reaches another host. Then:
  - --slurm --dry-run prints an sbatch script with '#SBATCH --array=0-1' and submits nothing;
  - the two 159-disk runs of the quick study are submitted, run (each task's nodes through
    launch/run_scene.sh, in their own nested network namespace), collected: exit 0, both runs
    complete, report.md and report.json with both 'done', each run's task on a Slurm job;
  - the study again: nothing submitted, both runs 'skipped';
  - an sbatch refusal (an unknown partition) and a missing sbatch: exit 2, named;
  - a run failing in its task (the memory check refusing it): exit 1, its error in the report;
  - --no-wait, a second submission while that job runs refused (exit 2), the task stopped by
    scancel after three checkpoints, --report-only naming it interrupted, and the
    resubmission resuming it from its checkpoint to a complete run.
The daemons are stopped (SIGTERM, then SIGKILL) and the scratch directory removed, always.
Not root, no unshare, the packages missing (slurmctld slurmd slurm-client munge), or the
daemons not coming up (their logs' tails printed): "SKIP: ..." and exit 77 (ctest: skipped).
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

SKIP = 77
NETNS_MARK = "GLEB_SLURM_TEST_IN_NETNS"
ONLY = "*_159_*"  # bending_159_roll and free_159_roll of --quick
RUNS = ["bending_159_roll", "free_159_roll"]
t_start = time.time()


def skip(why):
    print(f"SKIP: {why}", flush=True)
    sys.exit(SKIP)


if len(sys.argv) != 3:
    print("usage: test_slurm_quick.py BUILD/tools/gleb_study OUT_DIR", file=sys.stderr)
    sys.exit(2)
tool, out = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])

if os.geteuid() != 0:
    skip("needs root (it starts munged, slurmctld and slurmd, and unshare -n)")
missing = [b for b in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scancel",
                       "unshare", "ip") if not shutil.which(b, path=os.environ.get("PATH", "") +
                                                             ":/usr/sbin:/sbin")]
if missing:
    skip(f"not installed: {' '.join(missing)} (Debian: apt-get install slurmctld slurmd "
         "slurm-client munge)")

# The whole test in a private network namespace: slurmctld's and slurmd's ports exist on its
# loopback only.
if not os.environ.get(NETNS_MARK):
    r = subprocess.run(["unshare", "-n", "true"], capture_output=True, text=True)
    if r.returncode != 0:
        skip(f"cannot make a private network namespace (unshare -n: {r.stderr.strip()})")
    env = dict(os.environ, **{NETNS_MARK: "1"})
    env["PATH"] = env.get("PATH", "") + ":/usr/sbin:/sbin"
    p = subprocess.Popen(["unshare", "-n", sys.executable, os.path.abspath(__file__), tool, out],
                         env=env)
    try:
        sys.exit(p.wait(timeout=250))
    except subprocess.TimeoutExpired:  # SIGTERM: it stops the daemons and cleans up
        print("FAIL: the test did not end within 250 s", flush=True)
        p.terminate()
        try:
            p.wait(timeout=40)
        except subprocess.TimeoutExpired:
            p.kill()
        sys.exit(1)

# SIGTERM (the timeout above, ctest's) ends the test through its cleanup.
signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(143))

# Loopback up; and a second loopback address: Slurm resolves every address with
# getaddrinfo(AF_INET, AI_ADDRCONFIG), which glibc answers only if the namespace has an IPv4
# address other than 127.0.0.1.
for cmd in (["ip", "link", "set", "lo", "up"], ["ip", "addr", "add", "127.0.0.2/8", "dev", "lo"]):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        skip(f"{' '.join(cmd)}: {r.stderr.strip()}")

fails = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        fails.append(what)


def tail(path, n=15):
    try:
        with open(path, errors="replace") as f:
            return "".join(f.readlines()[-n:])
    except OSError as e:
        return f"({path}: {e.strerror})\n"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


scratch = tempfile.mkdtemp(prefix="gleb_slurm_")
procs = {}  # name -> Popen of the daemons we started
host = socket.gethostname().split(".")[0]
conf = os.path.join(scratch, "slurm.conf")
env = dict(os.environ, SLURM_CONF=conf, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
for k in list(env):  # a Slurm job's own variables (ctest inside an allocation) would mislead
    if k.startswith(("SLURM_", "SBATCH_", "SQUEUE_", "SINFO_")) and k != "SLURM_CONF":
        del env[k]


def slurm(*args, timeout=30):
    return subprocess.run(list(args), capture_output=True, text=True, env=env, timeout=timeout)


def start_cluster():
    key = os.path.join(scratch, "munge.key")
    fd = os.open(key, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o400)
    os.write(fd, os.urandom(1024))
    os.close(fd)
    sock = os.path.join(scratch, "munge.socket")
    mlog = os.path.join(scratch, "munged.log")
    procs["munged"] = subprocess.Popen(
        ["munged", "-F", "-f", f"--key-file={key}", f"--socket={sock}",
         f"--pid-file={scratch}/munged.pid", f"--log-file={mlog}",
         f"--seed-file={scratch}/munged.seed"],
        stdout=open(os.path.join(scratch, "munged.out"), "w"), stderr=subprocess.STDOUT)
    for _ in range(100):
        if os.path.exists(sock) or procs["munged"].poll() is not None:
            break
        time.sleep(0.1)
    if not os.path.exists(sock):
        skip("munged did not start:\n" + tail(mlog) + tail(os.path.join(scratch, "munged.out")))
    for d in ("state", "spool"):
        os.makedirs(os.path.join(scratch, d))
    with open(conf, "w") as f:
        f.write(f"""# gleb test_slurm_quick.py: one node, everything in {scratch}
ClusterName=gleb
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
AuthType=auth/munge
AuthInfo=socket={sock}
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation={scratch}/state
SlurmdSpoolDir={scratch}/spool
SlurmctldPidFile={scratch}/slurmctld.pid
SlurmdPidFile={scratch}/slurmd.pid
SlurmctldLogFile={scratch}/slurmctld.log
SlurmdLogFile={scratch}/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
MinJobAge=600
NodeName={host} NodeAddr=127.0.0.1 CPUs=2 RealMemory=1000 State=UNKNOWN
PartitionName=gleb Nodes=ALL Default=YES MaxTime=INFINITE State=UP
""")
    procs["slurmctld"] = subprocess.Popen(
        ["slurmctld", "-D", "-c", "-f", conf], env=env, stdin=subprocess.DEVNULL,
        stdout=open(os.path.join(scratch, "slurmctld.out"), "w"), stderr=subprocess.STDOUT)
    procs["slurmd"] = subprocess.Popen(
        ["slurmd", "-D", "-N", host, "-f", conf], env=env, stdin=subprocess.DEVNULL,
        stdout=open(os.path.join(scratch, "slurmd.out"), "w"), stderr=subprocess.STDOUT)
    t0, state = time.time(), ""
    while time.time() - t0 < 30:
        if any(procs[n].poll() is not None for n in ("slurmctld", "slurmd")):
            break
        r = slurm("sinfo", "-h", "-o", "%T", timeout=10)
        state = r.stdout.strip()
        if r.returncode == 0 and state == "idle":
            print(f"[test] Slurm up in {time.time() - t0:.1f} s: node {host} idle", flush=True)
            return
        time.sleep(0.5)
    logs = "".join(f"--- {n}\n{tail(os.path.join(scratch, n))}" for n in
                   ("slurmctld.log", "slurmctld.out", "slurmd.log", "slurmd.out"))
    skip(f"slurmctld/slurmd did not bring node {host} to idle within 30 s "
         f"(sinfo: {state or 'no answer'}):\n{logs}")


def ours():
    """The processes in this test's network namespace but this one: ours (a daemon, a
    slurmstepd, a task), since nothing else can be in it."""
    me, pids = os.readlink("/proc/self/ns/net"), []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if int(pid) != os.getpid() and os.readlink(f"/proc/{pid}/ns/net") == me:
                with open(f"/proc/{pid}/comm") as f:
                    pids.append((int(pid), f.read().strip()))
        except OSError:
            pass
    return pids


def stop_cluster():
    # Jobs first, and their slurmstepd gone (one whose slurmd has gone lingers), then the
    # daemons, then whatever is left.
    try:
        slurm("scancel", "--full", "--user=root", timeout=10)
        t0 = time.time()
        while time.time() - t0 < 20:
            r = slurm("squeue", "-h", timeout=10)
            if (r.returncode != 0 or not r.stdout.strip()) and \
                    not any(c == "slurmstepd" for _, c in ours()):
                break
            time.sleep(0.5)
    except (OSError, subprocess.TimeoutExpired):
        pass
    for name in ("slurmd", "slurmctld", "munged"):
        p = procs.get(name)
        if p is None or p.poll() is not None:
            continue
        p.terminate()
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=10)
    t0 = time.time()  # a slurmstepd finishing as slurmd stops: let it end by itself first
    while ours() and time.time() - t0 < 5:
        time.sleep(0.1)
    for sig in (signal.SIGTERM, signal.SIGKILL):
        left = ours()
        if not left:
            break
        print(f"[test] left at the end, sent {sig.name}: {left}", flush=True)
        for pid, _ in left:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        t0 = time.time()
        while ours() and time.time() - t0 < 3:
            time.sleep(0.1)


def study(*args, path_env=None, only=ONLY, extra_env=None, timeout=120):
    e = dict(env, PATH=path_env) if path_env else dict(env)
    e.update(extra_env or {})
    t0 = time.time()
    p = subprocess.run([tool, "paper", "--quick", "--only", only, *args], capture_output=True,
                       text=True, env=e, timeout=timeout)
    return p.returncode, p.stdout + p.stderr, time.time() - t0


try:
    start_cluster()
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)

    rc, log, _ = study("--slurm", "--partition", "gleb", "--dry-run", "--out", out)
    print(log)
    check(rc == 0, f"--dry-run exits 0 (got {rc})")
    check(log.startswith("#!/bin/bash") and "#SBATCH --array=0-1\n" in log,
          "--dry-run prints an sbatch script with #SBATCH --array=0-1")
    check("#SBATCH --partition=gleb" in log and "--run-one" in log,
          "the script names the partition and runs gleb_study --run-one")
    q = slurm("squeue", "-h")
    check(q.returncode == 0 and not q.stdout.strip() and not os.path.exists(
        os.path.join(out, "slurm")), "--dry-run submits nothing (squeue empty, no DIR/slurm)")

    rc, log, wall = study("--slurm", "--partition", "gleb", "--out", out)
    print(log[-4000:])
    print(f"[test] the Slurm study took {wall:.1f} s", flush=True)
    check(rc == 0, f"gleb_study paper --quick --only '{ONLY}' --slurm exits 0 (got {rc})")
    job = open(os.path.join(out, "slurm", "paper.jobid")).read().strip() \
        if os.path.exists(os.path.join(out, "slurm", "paper.jobid")) else None
    check(job is not None and f"submitted 2 runs as Slurm job {job}" in log,
          f"two runs submitted as one array job ({job})")
    rep = json.load(open(os.path.join(out, "report.json"))) \
        if os.path.exists(os.path.join(out, "report.json")) else {"runs": []}
    check(os.path.exists(os.path.join(out, "report.md")) and
          os.path.getsize(os.path.join(out, "report.md")) > 500, "report.md written")
    check(sorted(r["name"] for r in rep["runs"]) == RUNS, f"report.json has the runs {RUNS}")
    import h5py  # noqa: E402

    for r in rep["runs"]:
        check(r["status"] == "done", f"{r['name']}: done in the report ({r['status']}: "
                                     f"{r.get('message')})")
        with h5py.File(os.path.join(out, "runs", r["name"] + ".h5"), "r") as f:
            check(int(f.attrs.get("complete", 0)) == 1, f"{r['name']}.h5 complete")
        task = json.load(open(os.path.join(out, "slurm", r["name"] + ".json")))
        check(task["job"] == job and task["status"] == "done",
              f"{r['name']} ran as a task of Slurm job {job} on {task['host']}")
        check(isinstance(r.get("wall_s"), float) and r["wall_s"] > 0,
              f"{r['name']}: its wall time {r.get('wall_s')} s in the report")
    for i in range(2):
        check(os.path.exists(os.path.join(out, "slurm", f"paper_{job}_{i}.log")),
              f"task {i}'s log in DIR/slurm")
    for r in RUNS:
        log_r = open(os.path.join(out, "runs", r + ".log")).read() \
            if os.path.exists(os.path.join(out, "runs", r + ".log")) else ""
        check("[coordinator] done:" in log_r and "logger_node" in log_r,
              f"{r}: its nodes ran as processes (run_scene.sh: coordinator and logger_node)")

    rc2, log2, _ = study("--slurm", "--partition", "gleb", "--out", out)
    rep2 = json.load(open(os.path.join(out, "report.json")))
    job2 = open(os.path.join(out, "slurm", "paper.jobid")).read().strip()
    check(rc2 == 0 and "nothing to submit" in log2 and job2 == job and
          all(r["status"] == "skipped" for r in rep2["runs"]),
          f"the study again: nothing resubmitted, both runs skipped (exit {rc2})")

    bad = os.path.join(out, "bad")
    rc3, log3, _ = study("--slurm", "--partition", "nosuch", "--out", bad)
    check(rc3 == 2 and "sbatch refused" in log3,
          f"an unknown partition: exit 2 with sbatch's refusal (got {rc3}: {log3.strip()[-300:]})")
    rc4, log4, _ = study("--slurm", "--out", bad, path_env="/nonexistent")
    check(rc4 == 2 and "sbatch not found" in log4,
          f"no sbatch on PATH: exit 2, named (got {rc4}: {log4.strip()[-200:]})")

    # A run that fails in its task (here: refused by the memory check on the compute node) is
    # named in the report with its task's last error line; exit 1.
    fl = os.path.join(out, "fail")
    rc8, log8, _ = study("--slurm", "--out", fl, only="free_159_roll",
                         extra_env={"GLEB_MEMORY_LIMIT": "1e6"})
    rep8 = json.load(open(os.path.join(fl, "report.json"))) \
        if os.path.exists(os.path.join(fl, "report.json")) else {"runs": [{}]}
    r8 = rep8["runs"][0]
    check(rc8 == 1 and r8.get("status") == "failed" and "memory" in (r8.get("message") or "")
          and "Slurm job" in r8["message"],
          f"a run failing in its task: exit 1, failed with its error line in the report "
          f"(exit {rc8}, {r8.get('status')}: {(r8.get('message') or '')[:160]})")

    # A task stopped in the middle (scancel) leaves its checkpoints; the resubmission resumes
    # the run from the last one (the same code as the local study's resume).
    res = os.path.join(out, "resume")
    ck = {"GLEB_STUDY_CHECKPOINT_S": "0.01"}
    rc5, log5, _ = study("--slurm", "--no-wait", "--out", res, only="bending_159_roll",
                         extra_env=ck)
    check(rc5 == 0 and "not waiting" in log5, f"--no-wait: submitted, exit 0 (got {rc5})")
    job5 = open(os.path.join(res, "slurm", "paper.jobid")).read().strip() if rc5 == 0 else "?"
    rc6, log6, _ = study("--slurm", "--out", res, only="bending_159_roll", extra_env=ck)
    check(rc6 == 2 and f"Slurm job {job5}" in log6 and "still queued or running" in log6,
          f"a second submission while job {job5} runs: refused, exit 2 (got {rc6})")
    ckdir = os.path.join(res, "runs", "bending_159_roll.part.ckpt")
    t0 = time.time()
    while time.time() - t0 < 60 and len(os.listdir(ckdir) if os.path.isdir(ckdir) else []) < 3:
        time.sleep(0.2)
    n_ck = len(os.listdir(ckdir)) if os.path.isdir(ckdir) else 0
    check(n_ck >= 3, f"the task wrote checkpoints ({n_ck} within {time.time() - t0:.0f} s)")
    slurm("scancel", job5)
    t0 = time.time()
    while time.time() - t0 < 40 and slurm("squeue", "-h", "-j", job5).stdout.strip():
        time.sleep(0.5)
    task5 = {}
    try:
        task5 = json.load(open(os.path.join(res, "slurm", "bending_159_roll.json")))
    except (OSError, ValueError):
        pass
    check(task5.get("status") == "interrupted" and not os.path.exists(
        os.path.join(res, "runs", "bending_159_roll.h5")),
          f"scancel: the task stopped the run, no result (task: {task5.get('status')})")
    rc9, log9, _ = study("--report-only", "--out", res, only="bending_159_roll")
    check(rc9 == 1 and "bending_159_roll: interrupted" in log9,
          f"--report-only after it: the run named interrupted, exit 1 (got {rc9})")
    rc7, log7, _ = study("--slurm", "--out", res, only="bending_159_roll", extra_env=ck)
    print(log7[-1500:])
    rep7 = json.load(open(os.path.join(res, "report.json"))) \
        if os.path.exists(os.path.join(res, "report.json")) else {"runs": [{}]}
    r7 = rep7["runs"][0]
    check(rc7 == 0 and r7.get("status") == "done" and "resumed" in (r7.get("message") or ""),
          f"resubmitted: resumed from its checkpoint and done (exit {rc7}, "
          f"{r7.get('status')}: {r7.get('message')})")
finally:
    stop_cluster()
    shutil.rmtree(scratch, ignore_errors=True)

print(f"[test] {time.time() - t_start:.1f} s in all")
if fails:
    print(f"{len(fails)} checks failed")
    sys.exit(1)
print("all checks passed")
