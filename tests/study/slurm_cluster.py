#!/usr/bin/python3
"""A real single-node Slurm for `greenmps study --emit-slurm`, started by the test.

Usage: slurm_cluster.py GREENMPS STUDY_FILE WORK_DIR

Starts a private munged (its own key and socket), slurmctld and slurmd for one
node (this host) with everything -- config, state, spool, logs, pid files --
inside WORK_DIR and on a free TCP port pair, so a system Slurm or munge, if any,
is neither used nor disturbed. Then it emits the study's Slurm scripts, runs
their submit.sh, waits for the report job and checks what the jobs wrote:
every member's provenance.json says "completed", the report exists, and so do
the Slurm logs. The daemons (and anything left of the jobs) are always stopped.

Exit status: 0 passed, 1 failed, 77 skipped (not root, or Slurm/munge missing;
Debian 12: apt-get install slurmctld slurmd slurm-client munge).
Python standard library only.
"""

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

SKIP = 77
MARKER = ".slurm_cluster-workdir"
NODE_TIMEOUT_S = 60
JOBS_TIMEOUT_S = 300
TERMINAL = {
    "COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY",
    "BOOT_FAIL", "DEADLINE", "PREEMPTED", "SPECIAL_EXIT",
}
TOOLS = ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scontrol", "scancel"]


class Failure(Exception):
    pass


def say(msg):
    print(f"slurm_cluster: {msg}", flush=True)


def tail(path, lines=40):
    try:
        with open(path, errors="replace") as f:
            return "".join(f.readlines()[-lines:])
    except OSError as e:
        return f"(cannot read: {e})\n"


def free_ports(n):
    socks = []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def node_hardware(node):
    """The node line slurmd itself detects (CPUs, sockets, cores, threads, RealMemory)."""
    try:
        out = subprocess.run(["slurmd", "-C"], capture_output=True, text=True,
                             timeout=30, env=clean_env(None)).stdout
        line = next(l for l in out.splitlines() if l.startswith("NodeName="))
        fields = [f for f in line.split() if not f.startswith(("NodeName=", "UpTime="))]
        if any(f.startswith("CPUs=") for f in fields) and any(f.startswith("RealMemory=") for f in fields):
            return " ".join(fields)
    except (OSError, subprocess.SubprocessError, StopIteration):
        pass
    mem_mb = 1
    with open("/proc/meminfo") as f:
        for l in f:
            if l.startswith("MemTotal:"):
                mem_mb = int(l.split()[1]) // 1024
    return f"CPUs={os.cpu_count() or 1} RealMemory={mem_mb}"


def die_with_parent():
    """In a daemon's child before exec: SIGTERM it if this test dies without cleaning up."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def clean_env(conf):
    """This environment without any Slurm job's variables (the test may run inside one)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("SLURM_", "SBATCH_", "SALLOC_", "SRUN_"))}
    env["PATH"] = env.get("PATH", "/usr/bin:/bin") + ":/usr/sbin:/sbin"
    if conf:
        env["SLURM_CONF"] = conf
    return env


class Cluster:
    def __init__(self, work):
        self.work = work
        self.conf_dir = os.path.join(work, "etc")
        self.conf = os.path.join(self.conf_dir, "slurm.conf")
        self.log_dir = os.path.join(work, "log")
        self.ctld_log = os.path.join(self.log_dir, "slurmctld.log")
        self.slurmd_log = os.path.join(self.log_dir, "slurmd.log")
        self.munge_log = os.path.join(self.log_dir, "munged.log")
        self.node = subprocess.run(["hostname", "-s"], capture_output=True, text=True).stdout.strip() \
            or socket.gethostname().split(".")[0]
        self.procs = {}  # name -> Popen
        # munged's socket and slurmd's spool (where slurmstepd makes its sockets) hold
        # AF_UNIX sockets, whose paths must stay under 108 bytes: with a long WORK_DIR
        # they go to a short private folder in /tmp, removed at the end.
        self.sock_tmp = None
        self.sock_root = work
        if len(work) > 60:
            self.sock_tmp = tempfile.mkdtemp(prefix="gmps-slurm-", dir="/tmp")
            os.chmod(self.sock_tmp, 0o755)
            self.sock_root = self.sock_tmp
        self.spool = os.path.join(self.sock_root, "spool")
        self.env = clean_env(self.conf)

    # -- setup -----------------------------------------------------------------

    def start_munge(self):
        os.makedirs(self.log_dir, exist_ok=True)
        # munged wants its socket folder world-executable and its key private.
        sock_dir = os.path.join(self.sock_root, "munge")
        os.makedirs(sock_dir, exist_ok=True)
        os.chmod(sock_dir, 0o755)
        key_dir = os.path.join(self.work, "munge-key")
        os.makedirs(key_dir, mode=0o700, exist_ok=True)
        os.chmod(key_dir, 0o700)
        key = os.path.join(key_dir, "munge.key")
        fd = os.open(key, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        os.write(fd, os.urandom(1024))
        os.close(fd)
        self.munge_socket = os.path.join(sock_dir, "munge.socket")
        self.spawn("munged", ["munged", "--foreground", "--force",
                              f"--socket={self.munge_socket}", f"--key-file={key}",
                              f"--pid-file={os.path.join(key_dir, 'munged.pid')}",
                              f"--seed-file={os.path.join(key_dir, 'munged.seed')}",
                              f"--log-file={self.munge_log}"], self.munge_log)
        deadline = time.time() + 15
        while not os.path.exists(self.munge_socket):
            self.check_alive()
            if time.time() > deadline:
                raise Failure("munged made no socket in 15 s")
            time.sleep(0.1)
        say(f"munged (pid {self.procs['munged'].pid}) on private socket {self.munge_socket}")

    def write_config(self):
        ctld_port, slurmd_port = free_ports(2)
        w = self.work
        for d in ("etc", "log", "state"):
            os.makedirs(os.path.join(w, d), exist_ok=True)
        os.makedirs(self.spool, exist_ok=True)
        hw = node_hardware(self.node)
        plugstack = os.path.join(self.conf_dir, "plugstack.conf")
        open(plugstack, "w").close()
        text = f"""# Written by tests/study/slurm_cluster.py: a private one-node cluster.
ClusterName=greenmpstest
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.munge_socket}
StateSaveLocation={w}/state
SlurmdSpoolDir={self.spool}
SlurmctldPidFile={w}/slurmctld.pid
SlurmdPidFile={w}/slurmd.pid
SlurmctldLogFile={self.ctld_log}
SlurmdLogFile={self.slurmd_log}
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig={plugstack}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0,sched_interval=2
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=600
KillWait=5
MailProg=/bin/true
NodeName={self.node} NodeAddr=127.0.0.1 {hw} State=UNKNOWN
PartitionName=test Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.conf, "w") as f:
            f.write(text)
        say(f"config {self.conf}: node {self.node} ({hw}), ports {ctld_port}/{slurmd_port}")

    def spawn(self, name, argv, log):
        out = open(log + ".stderr" if not log.endswith(".stderr") else log, "ab")
        self.procs[name] = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=out, stderr=out,
                                            env=self.env, cwd=self.work, start_new_session=True,
                                            preexec_fn=die_with_parent)
        out.close()

    def check_alive(self):
        for name, p in self.procs.items():
            if p.poll() is not None:
                raise Failure(f"{name} exited early with status {p.returncode}")

    def start(self):
        self.start_munge()
        self.write_config()
        self.spawn("slurmctld", ["slurmctld", "-D", "-f", self.conf], self.ctld_log)
        # slurmd is started once slurmctld answers, so it registers at once.
        deadline = time.time() + NODE_TIMEOUT_S
        while self.cmd(["scontrol", "ping"], check=False).returncode != 0:
            self.check_alive()
            if time.time() > deadline:
                raise Failure(f"slurmctld did not answer 'scontrol ping' in {NODE_TIMEOUT_S} s")
            time.sleep(0.5)
        self.spawn("slurmd", ["slurmd", "-D", "-f", self.conf], self.slurmd_log)
        state = ""
        while True:
            self.check_alive()
            state = self.cmd(["sinfo", "-h", "-N", "-n", self.node, "-o", "%T"], check=False).stdout.strip()
            if state == "idle":
                break
            if time.time() > deadline:
                node = self.cmd(["scontrol", "show", "node", self.node], check=False).stdout
                raise Failure(f"node {self.node} not idle after {NODE_TIMEOUT_S} s (state '{state}')\n{node}")
            time.sleep(0.5)
        say(f"slurmctld (pid {self.procs['slurmctld'].pid}) and slurmd (pid {self.procs['slurmd'].pid}) up; "
            f"node {self.node} idle")

    def cmd(self, argv, check=True, timeout=60, cwd=None):
        r = subprocess.run(argv, capture_output=True, text=True, env=self.env, timeout=timeout,
                           cwd=cwd or self.work)
        if check and r.returncode != 0:
            raise Failure(f"{' '.join(argv)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
        return r

    # -- teardown --------------------------------------------------------------

    def ours(self):
        """Pids of processes (job steps, jobs) whose environment names this cluster's config."""
        mark = ("SLURM_CONF=" + self.conf).encode()
        pids = []
        for d in os.listdir("/proc"):
            if not d.isdigit() or int(d) == os.getpid():
                continue
            try:
                with open(f"/proc/{d}/environ", "rb") as f:
                    if mark in f.read().split(b"\0"):
                        pids.append(int(d))
            except OSError:
                pass
        return pids

    def stop(self):
        if "slurmctld" in self.procs and self.procs["slurmctld"].poll() is None:
            try:
                jobs = self.cmd(["squeue", "-h", "-o", "%A"], check=False, timeout=15).stdout.split()
                if jobs:
                    say(f"cancelling jobs {' '.join(sorted(set(jobs)))}")
                    self.cmd(["scancel"] + sorted(set(jobs)), check=False, timeout=15)
                    deadline = time.time() + 15
                    while time.time() < deadline and \
                            self.cmd(["squeue", "-h", "-o", "%A"], check=False, timeout=15).stdout.strip():
                        time.sleep(0.5)
            except subprocess.SubprocessError:
                pass
        for name in ("slurmd", "slurmctld", "munged"):
            p = self.procs.get(name)
            if p is None or p.poll() is not None:
                continue
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
            say(f"stopped {name} (pid {p.pid})")
        left = self.ours()
        for pid in left:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        if left:
            say(f"killed leftover job processes {left}")
        if self.sock_tmp:
            shutil.rmtree(self.sock_tmp, ignore_errors=True)

    def logs(self):
        out = []
        # slurmctld and slurmd -D write their log to stderr too: its copy only where the log is empty.
        for log in (self.ctld_log, self.slurmd_log, self.munge_log):
            for path in (log, log + ".stderr"):
                if os.path.exists(path) and os.path.getsize(path):
                    out.append(f"---- tail of {path}\n{tail(path)}")
                    break
        return "".join(out)


def prepare_workdir(work):
    if os.path.isdir(work) and os.listdir(work):
        if not os.path.exists(os.path.join(work, MARKER)):
            raise Failure(f"{work} is not empty and not a slurm_cluster work folder: not wiping it")
        shutil.rmtree(work)
    os.makedirs(work, exist_ok=True)
    os.chmod(work, 0o755)
    open(os.path.join(work, MARKER), "w").close()


def sbatch_output(script, job_id, index=None):
    """The log path a script's #SBATCH --output= names, for one job (array task)."""
    text = open(script).read()
    name = re.search(r"^#SBATCH\s+--job-name=(\S+)", text, re.M).group(1)
    pattern = re.search(r"^#SBATCH\s+--output=(\S+)", text, re.M).group(1)
    subs = {"x": name, "a": str(index) if index is not None else "4294967294", "A": str(job_id),
            "j": str(job_id), "%": "%"}
    return re.sub(r"%([xaAj%])", lambda m: subs[m.group(1)], pattern)


def job_records(cluster, job_id):
    r = cluster.cmd(["scontrol", "-o", "show", "job", str(job_id)], check=False)
    recs = []
    for line in r.stdout.splitlines():
        rec = dict(re.findall(r"(\w+)=(\S*)", line))
        if rec.get("JobId"):
            recs.append(rec)
    return recs


def run_study(cluster, greenmps, study, work):
    slurm_dir = os.path.join(work, "slurm")
    r = cluster.cmd([greenmps, "study", study, "--emit-slurm", slurm_dir, "--threads", "1"])
    say("emitted: " + " ".join(l.split()[-1] for l in r.stdout.splitlines() if l.startswith("wrote")))
    listing = cluster.cmd([greenmps, "study", study, "--list"]).stdout
    folder = os.path.join(work, re.search(r"folder (\S+)", listing).group(1))
    members = re.findall(r"^\s+(\d+)\s+(\S+)\s", listing, re.M)
    if not members:
        raise Failure(f"no members in the study listing:\n{listing}")

    t0 = time.time()
    submit = os.path.join(slurm_dir, "submit.sh")
    r = cluster.cmd([submit])
    say("submit.sh: " + r.stdout.strip())
    if r.stderr.strip():
        say("submit.sh stderr (sbatch warnings?): " + r.stderr.strip())
    m = re.search(r"array job (\d+), report job (\d+)", r.stdout)
    if not m:
        raise Failure(f"cannot read the job ids from submit.sh's output:\n{r.stdout}{r.stderr}")
    array_id, report_id = int(m.group(1)), int(m.group(2))

    last = None
    while True:
        cluster.check_alive()
        recs = job_records(cluster, array_id) + job_records(cluster, report_id)
        states = " ".join(f"{x.get('ArrayTaskId') and x['ArrayJobId'] + '_' + x['ArrayTaskId'] or x['JobId']}"
                          f":{x.get('JobState')}" for x in recs)
        if states != last:
            say(f"{time.time() - t0:5.1f} s  {states}")
            last = states
        report = [x for x in recs if x.get("JobId") == str(report_id)]
        if report and report[0].get("JobState") in TERMINAL:
            break
        if report and report[0].get("Reason") == "DependencyNeverSatisfied":
            raise Failure(f"report job {report_id}: dependency never satisfied")
        for x in recs:
            if x.get("RestartCnt", "0") != "0" or x.get("Reason", "").startswith(("launch_failed", "JobHeld")):
                raise Failure(f"job {x['JobId']} could not be launched (requeued or held: "
                              f"{x.get('JobState')}, {x.get('Reason')}); see slurmd.log")
        node = cluster.cmd(["sinfo", "-h", "-N", "-n", cluster.node, "-o", "%T %E"], check=False).stdout.strip()
        if node.startswith(("drain", "down", "fail")):
            raise Failure(f"node {cluster.node} went {node}")
        if time.time() - t0 > JOBS_TIMEOUT_S:
            raise Failure(f"jobs not done after {JOBS_TIMEOUT_S} s: {states}")
        time.sleep(1)
    say(f"jobs done in {time.time() - t0:.1f} s")

    # -- checks ----------------------------------------------------------------
    problems, checked = [], []
    tasks = [x for x in job_records(cluster, array_id) if x.get("ArrayTaskId")]
    if sorted(int(x["ArrayTaskId"]) for x in tasks) != sorted(int(i) for i, _ in members):
        problems.append(f"array tasks {[x.get('ArrayTaskId') for x in tasks]} do not match the members {members}")
    for x in tasks + [x for x in job_records(cluster, report_id)]:
        jid = x.get("ArrayTaskId") and f"{x['ArrayJobId']}_{x['ArrayTaskId']}" or x["JobId"]
        if x.get("JobState") != "COMPLETED" or x.get("ExitCode") != "0:0":
            problems.append(f"job {jid}: {x.get('JobState')} exit {x.get('ExitCode')} ({x.get('Reason')})")
        else:
            checked.append(f"job {jid} COMPLETED, exit 0:0")

    names = {n for _, n in members}
    # The members the study lists, and any other run folder (one with a provenance.json)
    # beside them; logs/ and report/ are not runs.
    others = {d for d in os.listdir(folder)
              if os.path.isfile(os.path.join(folder, d, "provenance.json"))} if os.path.isdir(folder) else set()
    for d in sorted(names | others):
        prov = os.path.join(folder, d, "provenance.json")
        try:
            status = json.load(open(prov)).get("status")
        except (OSError, ValueError) as e:
            problems.append(f"{prov}: {e}")
            continue
        if status != "completed":
            problems.append(f"{prov}: status '{status}'")
        else:
            checked.append(f"{prov}: status completed")
    report_md = os.path.join(folder, "report", "report.md")
    if os.path.isfile(report_md) and os.path.getsize(report_md) > 0:
        checked.append(f"{report_md} exists ({os.path.getsize(report_md)} bytes)")
    else:
        problems.append(f"{report_md} missing or empty")
    logs = [sbatch_output(os.path.join(slurm_dir, "study.sbatch"), array_id, int(i)) for i, _ in members]
    logs.append(sbatch_output(os.path.join(slurm_dir, "report.sbatch"), report_id))
    for log in logs:
        if os.path.isfile(log):
            checked.append(f"Slurm log {log} exists ({os.path.getsize(log)} bytes)")
        else:
            problems.append(f"Slurm log {log} missing")
    for c in checked:
        say("ok: " + c)
    if problems:
        for log in logs:
            if os.path.isfile(log):
                print(f"---- tail of {log}\n{tail(log)}", end="")
        raise Failure("\n  ".join([f"{len(problems)} check(s) failed:"] + problems))


def main():
    if len(sys.argv) != 4:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    greenmps, study, work = (os.path.abspath(a) for a in sys.argv[1:])
    if os.geteuid() != 0:
        print("slurm_cluster: SKIP: not root (slurmd must run as root)")
        return SKIP
    path = os.environ.get("PATH", "/usr/bin:/bin") + ":/usr/sbin:/sbin"
    missing = [t for t in TOOLS if not shutil.which(t, path=path)]
    if missing:
        print(f"slurm_cluster: SKIP: not installed: {' '.join(missing)} "
              "(apt-get install slurmctld slurmd slurm-client munge)")
        return SKIP
    def terminated(signum, _frame):
        raise Failure(f"terminated by signal {signum}")
    for sig in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        signal.signal(sig, terminated)
    t0 = time.time()
    cluster = None
    try:
        prepare_workdir(work)
        cluster = Cluster(work)
        cluster.start()
        run_study(cluster, greenmps, study, work)
    except (Failure, OSError, subprocess.SubprocessError) as e:
        print(f"slurm_cluster: FAILED: {e}", file=sys.stderr)
        if cluster:
            print(cluster.logs(), end="", file=sys.stderr)
        return 1
    finally:
        if cluster:
            cluster.stop()
    say(f"passed in {time.time() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
