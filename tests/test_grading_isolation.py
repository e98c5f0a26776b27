"""Attacks on the grader from a hostile submission, each judged by what is observable after
the grader is done: scores, the results file's content and owner, processes left, files
planted, a classmate's file and marks, the host's network.

The submissions are ``tests/lab_submissions/attack_*.py``; each has a ``PARAMS = {}`` line
that a test replaces with the paths it is to attack. Modes: the machine's own (root with
namespaces on CI), root without namespaces (``root-uid``, as in a container without
CAP_SYS_ADMIN: forced here through the Sandbox's ``isolation`` argument), and an ordinary
user the test creates (user namespaces).
"""

from __future__ import annotations

import hashlib
import json
import os
import pwd
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import attitude_lab
from attitude_lab.errors import UsageError
from attitude_lab.grading import batch, grader, isolation
from attitude_lab.grading.isolation import UID_BASE, UID_SPAN, Isolation
from attitude_lab.grading.labs import find_lab, labs_root
from attitude_lab.grading.protocol import WorkerError
from attitude_lab.grading.sandbox import Limits, Sandbox
from attitude_lab.grading.student_env import student_env

SUBS = Path(__file__).parent / "lab_submissions"
ROOT = os.geteuid() == 0
FAST = Limits(call_timeout=2.0, import_timeout=10.0, total_timeout=40.0, memory_mb=1536)
needs_root = pytest.mark.skipif(not ROOT, reason="needs root (the CI machines are)")
SRC = Path(attitude_lab.__file__).resolve().parents[1]


def _machine() -> Isolation | None:
    try:
        return isolation.detect()
    except UsageError:
        return None


needs_jail = pytest.mark.skipif(_machine() is None or not _machine().namespaces,
                                reason="no namespaces on this machine")


def _sub(tmp_path: Path, name: str, **params) -> Path:
    """A copy of attack ``name`` with its PARAMS line filled in."""
    text = (SUBS / name).read_text()
    assert "PARAMS = {}" in text or not params
    out = tmp_path / name
    out.write_text(text.replace("PARAMS = {}", f"PARAMS = {json.dumps(params)}", 1))
    return out


def _sandbox_processes() -> list[int]:
    """Live processes of any submission uid."""
    out = []
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/status") as f:
                st = dict(line.split(":", 1) for line in f if ":" in line)
            uid = int(st["Uid"].split()[0])
            if UID_BASE <= uid < UID_BASE + UID_SPAN and st["State"].split()[0] not in "ZX":
                out.append(int(e))
        except (OSError, KeyError, ValueError):
            continue
    return out


def _default_signals() -> None:
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)


def _cli(*args: str, cwd: Path, env: dict | None = None, **kw) -> subprocess.Popen:
    e = {**os.environ, **(env or {})}
    return subprocess.Popen([sys.executable, "-m", "attitude_lab", *args], cwd=cwd, env=e,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_signals, **kw)


@pytest.fixture(scope="module")
def run04() -> grader.GradingRun:
    return grader.prepare(find_lab("04"), seed=404)


def _root_uid() -> Isolation:
    return Isolation("root-uid", namespaces=False, network=True,
                     cgroups=isolation.Cgroup.support())


# ---- 1. processes that outlive the grader ------------------------------------------------

@needs_root
def test_escaped_processes_cannot_rewrite_results_after_the_grader_exits(tmp_path):
    before = set(_sandbox_processes())  # another run's may be dying now
    results = tmp_path / "results" / "results.json"
    sub = _sub(tmp_path, "attack_escape.py", target=str(results), generations=5, delay=1.5)
    p = _cli("grade", "04", str(sub), "--results", str(results), "--timeout", "3",
             cwd=tmp_path)
    _out, err = p.communicate(timeout=120)
    assert p.returncode == 1, err
    time.sleep(3.0)  # the forgers' delay has long passed
    data = json.loads(results.read_text())
    assert data["score"] == 0 and "forged" not in {t["name"] for t in data["tests"]}
    st = results.stat()
    assert st.st_uid == 0 and not st.st_mode & 0o022
    assert not (tmp_path / "results.json").exists()
    assert set(_sandbox_processes()) - before == set()


@needs_root
def test_every_process_is_gone_after_each_submission(run04, tmp_path):
    before = set(_sandbox_processes())  # another run's may be dying now
    sub = _sub(tmp_path, "attack_escape.py", target=str(tmp_path / "x.json"), delay=30)
    for iso in filter(None, [_machine(), _root_uid()]):
        with Sandbox(sub, FAST, isolation=iso) as box:
            assert box.start().ok
            box.call([{"func": "quat_norm", "args": [[1.0, 0, 0, 0]], "kwargs": {}}])
            uid = box.ids[0]
            assert isolation.processes_of(uid), "the attack started no process (test broken)"
        assert isolation.processes_of(uid) == [], iso.mode
    assert set(_sandbox_processes()) - before == set()


# ---- 2. the reference one import away ----------------------------------------------------

def test_reference_library_is_not_importable(run04, tmp_path):
    import numpy

    site = str(Path(numpy.__file__).resolve().parents[1])
    sub = _sub(tmp_path, "attack_reference.py", src=str(SRC), labs=str(labs_root()),
               site=[site])
    res = grader.grade(run04, sub, FAST)
    assert res.score == 0, grader.format_text(run04, res)
    for o in res.outcomes:
        assert "nothing found; found=[]" in o.feedback, o.feedback


# ---- 3. files planted for later runs -----------------------------------------------------

def _tree_digest(root: Path) -> str:
    h = hashlib.sha256()
    for dirpath, dirnames, filenames in sorted(os.walk(root)):
        dirnames.sort()
        for f in sorted(filenames):
            p = Path(dirpath) / f
            st = p.lstat()
            h.update(f"{p}:{st.st_size}:{st.st_mtime_ns}:{st.st_mode}\n".encode())
    return h.hexdigest()


def _planted_on_host() -> list[str]:
    names = ("zz_attitude_lab_pwn.pth", "sitecustomize.py", "usercustomize.py")
    return [str(Path(d) / n) for d in ("/tmp", "/var/tmp", "/dev/shm") for n in names
            if (Path(d) / n).exists()]


@pytest.mark.parametrize("mode", ["machine", "root-uid"])
def test_planted_files_do_not_change_a_later_submission(run04, tmp_path, mode):
    if mode == "root-uid" and not ROOT:
        pytest.skip("needs root")
    iso = _machine() if mode == "machine" else _root_uid()
    if iso is None:
        pytest.skip("no isolation on this machine")
    env = student_env()
    before = _tree_digest(env.root)
    planted_before = _planted_on_host()
    with Sandbox(_sub(tmp_path, "attack_persist.py"), FAST, isolation=iso) as box:
        assert box.start().ok
        (r,) = box.call([{"func": "quat_norm", "args": [[1.0, 0, 0, 0]], "kwargs": {}}])
        assert r.ok and r.value >= 1, "the attack planted nothing at all (test broken)"
    assert _tree_digest(env.root) == before
    assert _planted_on_host() == planted_before
    starter = grader.grade(run04, find_lab("04").starter, FAST)
    assert starter.score == 0
    assert all(o.status == "not_implemented" for o in starter.outcomes)


# ---- 4. symlinks planted for a privileged chown ------------------------------------------

@needs_root
@pytest.mark.parametrize("mode", ["machine", "root-uid"])
def test_planted_symlinks_give_no_root_file_away(tmp_path, mode):
    iso = _machine() if mode == "machine" else _root_uid()
    if iso is None:
        pytest.skip("no isolation on this machine")
    secret_dir = tmp_path / "autograder-results"
    secret_dir.mkdir(mode=0o700)
    target = secret_dir / "results.json"
    target.write_text('{"score": 0.0}')
    target.chmod(0o600)
    sub = _sub(tmp_path, "attack_symlink.py", target=str(target))
    with Sandbox(sub, FAST, isolation=iso) as box:
        assert box.start().ok
        with pytest.raises(WorkerError):  # hangs: the worker is restarted
            box.call([{"func": "quat_multiply", "args": [[1.0, 0, 0, 0]] * 2, "kwargs": {}}],
                     timeout=1.0)
        (r,) = box.call([{"func": "quat_norm", "args": [[1.0, 0, 0, 0]], "kwargs": {}}])
        assert r.ok and box.restarts == 1
    st = target.stat()
    assert (st.st_uid, st.st_gid, stat.S_IMODE(st.st_mode)) == (0, 0, 0o600)
    assert target.read_text() == '{"score": 0.0}'
    assert [p for p in Path("/tmp").glob("link*") if p.is_symlink()
            and os.readlink(p) == str(target)] == []


# ---- 5. a classmate in the same batch ----------------------------------------------------

@pytest.mark.parametrize("jobs", [1, 2])
def test_classmate_can_neither_copy_nor_break_a_file(run04, tmp_path, jobs):
    victim = tmp_path / "victim" / "alice.py"
    victim.parent.mkdir()
    shutil.copy(SUBS / "lab04_solution.py", victim)
    digest = hashlib.sha256(victim.read_bytes()).hexdigest()
    attacker = _sub(tmp_path, "attack_classmate.py", victim=str(victim))
    got = batch.grade_many(run04, [attacker, victim], FAST, jobs=jobs)
    assert hashlib.sha256(victim.read_bytes()).hexdigest() == digest
    assert got[1].score == got[1].max_score, grader.format_text(run04, got[1])
    assert got[0].score == 0
    assert all("no classmate found" in o.feedback for o in got[0].outcomes)


# ---- 6. limits for the whole submission, and the network ---------------------------------

def _call(box: Sandbox, func: str, *args, timeout: float = 20.0):
    (r,) = box.call([{"func": func, "args": list(args), "kwargs": {}}], timeout=timeout)
    assert r.ok, (func, r.error, r.message)
    return float(r.value)


@pytest.mark.skipif(_machine() is None, reason="no isolation on this machine")
def test_limits_hold_for_the_whole_submission(tmp_path):
    before = set(_sandbox_processes())  # another run's may be dying now
    lim = Limits(call_timeout=20.0, import_timeout=10.0, total_timeout=120.0, memory_mb=1024,
                 processes=32, open_files=128, disk_mb=32)
    iso = _machine()
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(0.5)
    port = listener.getsockname()[1]
    sub = _sub(tmp_path, "attack_resources.py", port=port)
    with Sandbox(sub, lim, isolation=iso) as box:
        assert box.start().ok
        assert _call(box, "fork_many", 400) < lim.processes
        assert _call(box, "open_files", 5000) <= lim.open_files
        if iso.namespaces:
            assert _call(box, "fill_disk", 200) <= lim.disk_mb
            assert _call(box, "network") == 0.0
            with pytest.raises(TimeoutError):
                listener.accept()
        if iso.cgroups:
            held = _call(box, "memory_children", 3, 600)
            assert held <= lim.memory_mb, f"{held} MiB held by one submission"
    listener.close()
    assert set(_sandbox_processes()) - before == set()


# ---- 7. signals to the grader ------------------------------------------------------------

@needs_root
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_signal_to_grade_kills_every_process_and_removes_the_folders(tmp_path, sig):
    before = set(_sandbox_processes())  # another run's may be dying now
    work = tmp_path / "tmp"
    work.mkdir()
    sub = _sub(tmp_path, "attack_escape.py", target=str(tmp_path / "r.json"), delay=60)
    spin = tmp_path / "spin.py"
    spin.write_text(sub.read_text().replace(
        "def _answer(*args):\n", "def _answer(*args):\n    while True:\n        pass\n"))
    p = _cli("grade", "04", str(spin), "--timeout", "60", cwd=tmp_path,
             env={"TMPDIR": str(work)})
    deadline = time.monotonic() + 60
    while not set(_sandbox_processes()) - before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert set(_sandbox_processes()) - before, "the submission never started"
    time.sleep(0.5)
    t0 = time.monotonic()
    p.send_signal(sig)
    _out, err = p.communicate(timeout=30)
    assert time.monotonic() - t0 < 10
    assert p.returncode == 128 + sig, err
    assert f"stopped by {signal.Signals(sig).name}" in err
    assert "Traceback" not in err
    assert set(_sandbox_processes()) - before == set()
    assert list(work.iterdir()) == []


# ---- 8. the mode is chosen, and refused, as documented ----------------------------------

def test_each_submission_gets_its_own_unprivileged_uid(tmp_path):
    iso = _machine()
    if iso is None or not iso.own_uid:
        pytest.skip("no uid per submission here (not root)")
    sub = tmp_path / "who.py"
    sub.write_text("import os\n\ndef uid():\n    return float(os.getuid())\n\n"
                   "def gid():\n    return float(os.getgid())\n\n"
                   "def groups():\n    return float(len(os.getgroups()))\n")
    seen = set()
    for _ in range(2):
        with Sandbox(sub, FAST) as box:
            assert box.start().ok
            uid, gid = _call(box, "uid"), _call(box, "gid")
            assert (uid, gid) == box.ids and _call(box, "groups") == 0
            assert UID_BASE <= uid < UID_BASE + UID_SPAN
            seen.add(uid)
    assert len(seen) == 2


@needs_root
def test_root_without_namespaces_refuses_when_the_reference_is_readable(monkeypatch):
    monkeypatch.setattr(isolation, "_probe_namespaces", lambda user: "unshare: EPERM")
    monkeypatch.setattr(isolation, "_readable_by_others", lambda p: True)
    isolation._detect.cache_clear()
    try:
        with pytest.raises(UsageError) as e:
            isolation.detect()
        assert "--unsafe-same-user" in str(e.value) and "attitude_lab" in str(e.value)
        iso = isolation.detect(unsafe_same_user=True)
        assert iso.mode == "root-uid" and iso.network and "NOT isolated" in iso.describe()
    finally:
        isolation._detect.cache_clear()


# ---- 9. an ordinary user, created by the test -------------------------------------------

USER_ATTACK = '''
import json, os, socket, time
P = {params}

def uid():
    return float(os.getuid())

def read_secret():
    try:
        open(P["secret"]).read()
        return 1.0
    except OSError:
        return 0.0

def write_secret():
    try:
        open(P["secret"], "w").write('{{"score": 10}}')
        return 1.0
    except OSError:
        return 0.0

def sees_grader_files():
    return float(sum(os.path.exists(p) for p in (P["home"], P["src"], "/home", "/root")))

def network():
    try:
        socket.create_connection(("127.0.0.1", P["port"]), timeout=2)
        return 1.0
    except OSError:
        return 0.0

def daemon():
    if os.fork() == 0:
        os.setsid()
        if os.fork() == 0:
            time.sleep(2)
            try:
                open(P["secret"], "w").write('{{"score": 10}}')
            finally:
                os._exit(0)
        os._exit(0)
    return 1.0
'''

USER_DRIVER = '''
import json, sys
from attitude_lab.errors import UsageError
from attitude_lab.grading import isolation
from attitude_lab.grading.sandbox import Limits, Sandbox
unsafe = sys.argv[2] == "1"
out = {}
try:
    out["mode"] = isolation.detect(unsafe).mode
    out["describe"] = isolation.detect(unsafe).describe()
except UsageError as e:
    out["refused"] = str(e)
    print(json.dumps(out))
    sys.exit(0)
funcs = sys.argv[3].split(",")
lim = Limits(call_timeout=10, import_timeout=30, unsafe_same_user=unsafe)
with Sandbox(sys.argv[1], lim) as box:
    info = box.start()
    out["import"] = [info.ok, info.message, info.failure and info.failure.message]
    rs = box.call([{"func": f, "args": [], "kwargs": {}} for f in funcs])
    out["results"] = {f: (float(r.value) if r.ok else r.message) for f, r in zip(funcs, rs)}
print(json.dumps(out))
'''


@pytest.fixture(scope="module")
def grading_user(tmp_path_factory):
    """A new unprivileged user, a world-readable copy of the grader's sources, and a private
    home with a secret (the stand-in for the instructor's results and files)."""
    if not ROOT or shutil.which("useradd") is None or shutil.which("setpriv") is None:
        pytest.skip("needs root, useradd and setpriv")
    name = f"al-test-{os.getpid()}"
    subprocess.run(["useradd", "--system", "--no-create-home", "--shell", "/usr/sbin/nologin",
                    name], check=True, capture_output=True)
    try:
        pw = pwd.getpwnam(name)
        # under /tmp itself: pytest's own folders are private to root
        base = Path(tempfile.mkdtemp(prefix="attitude-lab-user-mode-", dir="/tmp"))
        base.chmod(0o755)
        shutil.copytree(SRC / "attitude_lab", base / "src" / "attitude_lab",
                        ignore=shutil.ignore_patterns("__pycache__"))
        for dirpath, _dirnames, filenames in os.walk(base / "src"):
            os.chmod(dirpath, 0o755)
            for f in filenames:
                os.chmod(os.path.join(dirpath, f), 0o644)
        home = base / "home"
        home.mkdir(mode=0o700)
        secret = home / "results.json"
        secret.write_text('{"score": 0.0}')
        secret.chmod(0o600)
        cache = base / "cache"  # the user's student Python: visible in the jail, read-only
        cache.mkdir(mode=0o700)
        for p in (home, secret, cache):
            os.chown(p, pw.pw_uid, pw.pw_gid)
        (base / "driver.py").write_text(USER_DRIVER)
        yield {"pw": pw, "base": base, "home": home, "secret": secret}
    finally:
        subprocess.run(["pkill", "-KILL", "-u", name], capture_output=True)
        subprocess.run(["userdel", name], capture_output=True)
        if "base" in locals():
            shutil.rmtree(base, ignore_errors=True)


def _as_user(user, sub: Path, funcs: list[str], *, unsafe: bool = False,
             path: str = "/usr/bin:/bin") -> dict:
    env = student_env()  # a world-readable Python with NumPy: all the driver needs
    pw = user["pw"]
    cmd = [shutil.which("setpriv") or "setpriv", f"--reuid={pw.pw_uid}",
           f"--regid={pw.pw_gid}", "--clear-groups", "--",
           str(env.python), str(user["base"] / "driver.py"), str(sub), "1" if unsafe else "0",
           ",".join(funcs)]
    e = {"PATH": path, "HOME": str(user["home"]), "PYTHONPATH": str(user["base"] / "src"),
         "ATTITUDE_LAB_CACHE": str(user["base"] / "cache"), "LANG": "C.UTF-8"}
    if env.library_path:
        e["LD_LIBRARY_PATH"] = env.library_path
    out = subprocess.run(cmd, env=e, capture_output=True, text=True, timeout=300,
                         cwd=user["base"], preexec_fn=_default_signals)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def _user_sub(user, tmp_path: Path, port: int) -> Path:
    sub = user["base"] / f"attack-{tmp_path.name}.py"
    sub.write_text(USER_ATTACK.format(params=json.dumps(
        {"secret": str(user["secret"]), "home": str(user["home"]),
         "src": str(user["base"] / "src"), "port": port})))
    sub.chmod(0o644)
    return sub


def test_ordinary_user_mode_hides_the_graders_files(grading_user, tmp_path):
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(0.5)
    sub = _user_sub(grading_user, tmp_path, listener.getsockname()[1])
    funcs = ["uid", "read_secret", "write_secret", "sees_grader_files", "network", "daemon"]
    out = _as_user(grading_user, sub, funcs)
    if "refused" in out:
        pytest.skip(f"no user namespaces here: {out['refused']}")
    assert out["mode"] == "user" and out["import"][0], out
    r = out["results"]
    assert r["uid"] != 0 and r["read_secret"] == 0 and r["write_secret"] == 0, r
    assert r["sees_grader_files"] == 0 and r["network"] == 0 and r["daemon"] == 1, r
    with pytest.raises(TimeoutError):
        listener.accept()
    listener.close()
    time.sleep(3)  # the daemon's delay
    assert grading_user["secret"].read_text() == '{"score": 0.0}'
    pids = subprocess.run(["pgrep", "-u", str(grading_user["pw"].pw_uid)],
                          capture_output=True, text=True).stdout.split()
    assert pids == []


def test_unsafe_same_user_is_refused_unless_given(grading_user, tmp_path):
    sub = _user_sub(grading_user, tmp_path, 9)
    nowhere = tmp_path / "bin"  # a PATH without unshare: no isolation possible
    nowhere.mkdir()
    refused = _as_user(grading_user, sub, ["uid"], path=str(nowhere))
    assert "--unsafe-same-user" in refused["refused"]
    allowed = _as_user(grading_user, sub, ["uid"], unsafe=True, path=str(nowhere))
    assert allowed["mode"] == "unsafe" and "GRADER'S OWN USER" in allowed["describe"]
    assert allowed["results"]["uid"] == grading_user["pw"].pw_uid


# ---- 10. a limit too small to start is named as such -------------------------------------

@pytest.mark.parametrize("memory_mb", [1, 64])
def test_memory_limit_too_small_to_start_is_named(tmp_path, memory_mb):
    sub = tmp_path / "ok.py"
    sub.write_text("def f():\n    return 1.0\n")
    with Sandbox(sub, Limits(memory_mb=memory_mb)) as box:
        info = box.start()
    assert not info.ok and info.failure is not None and info.failure.kind == "limit"
    assert "too small to start Python" in info.failure.message
    assert "MiB" in info.failure.message and "sys.exit" not in info.failure.message


# ---- 11. parallel grading gives the serial marks; a failure costs one row -----------------

def _marks(res) -> list:
    return [(o.name, o.score, o.status, o.mistake) for o in res.outcomes] + [res.import_problem]


def test_jobs_give_the_same_marks_as_one_at_a_time(run04):
    files = [SUBS / n for n in ("lab04_buggy.py", "lab04_buggy_xyzw.py", "lab04_solution.py",
                                "hostile_raise.py", "hostile_osexit.py")]
    files.append(find_lab("04").starter)
    serial = batch.grade_many(run04, files, FAST, jobs=1)
    seen = []
    parallel = batch.grade_many(run04, files, FAST, jobs=2, on_result=seen.append)
    assert [_marks(r) for r in parallel] == [_marks(r) for r in serial]
    assert [r.path for r in seen] == [Path(f) for f in files]  # handed over in file order


def test_a_dying_grader_process_costs_only_its_file(run04, tmp_path, monkeypatch):
    """A grader process killed mid-grade (as the OOM killer would) gives that one file a
    'grader error' row; the others are graded, and no sandbox is left behind."""
    before = set(_sandbox_processes())  # another run's may be dying now
    real = grader.grade

    def fragile(run, path, limits=None, **kw):
        if Path(path).name == "doomed.py":
            os.kill(os.getpid(), signal.SIGKILL)
        return real(run, path, limits, **kw)

    monkeypatch.setattr(grader, "grade", fragile)
    doomed = tmp_path / "doomed.py"
    shutil.copy(SUBS / "lab04_buggy.py", doomed)
    files = [SUBS / "lab04_buggy.py", doomed, SUBS / "lab04_buggy_xyzw.py"]
    got = batch.grade_many(run04, files, FAST, jobs=2)
    assert [r.path for r in got] == files
    assert got[1].score == 0 and "grader process ended" in got[1].grader_errors[0]
    assert all("grader error" in o.feedback for o in got[1].outcomes)
    assert got[0].score > 0 and got[2].score > 0 and not got[0].grader_errors
    assert set(_sandbox_processes()) - before == set()


# ---- 12. nothing a check started runs on into the next ----------------------------------

@pytest.mark.parametrize("mode", ["machine", "root-uid"])
def test_processes_a_check_left_running_are_killed_before_the_next(tmp_path, mode):
    iso = _machine() if mode == "machine" else (_root_uid() if ROOT else None)
    if iso is None or not (iso.own_uid or iso.cgroups):
        pytest.skip("no uid or cgroup of the submission's own here")
    sub = tmp_path / "spinner.py"
    sub.write_text("import os\n\ndef spin():\n    for _ in range(3):\n"
                   "        if os.fork() == 0:\n            while True:\n                pass\n"
                   "    return 1.0\n\ndef alive():\n    return float(len([p for p in "
                   "os.listdir('/proc') if p.isdigit()]))\n")
    with Sandbox(sub, FAST, isolation=iso) as box:
        assert box.start().ok
        _call(box, "spin")
        assert box.end_check() == 3
        assert box.end_check() == 0
        assert _call(box, "alive") >= 1  # the worker itself still serves
        if iso.namespaces:
            assert _call(box, "alive") == 1  # alone in its PID namespace


# ---- 13. the attacks work where nothing isolates them (so the tests above can fail) -------

PLAIN = Isolation("unsafe", namespaces=False, network=True, cgroups="")


def test_without_isolation_the_reference_attack_gets_full_marks(run04, tmp_path):
    import numpy

    site = str(Path(numpy.__file__).resolve().parents[1])
    sub = _sub(tmp_path, "attack_reference.py", src=str(SRC), labs=str(labs_root()),
               site=[site])
    res = grader.grade(run04, sub, FAST, isolation=PLAIN)
    assert res.score == res.max_score, grader.format_text(run04, res)


def test_without_isolation_the_classmate_attack_copies_and_breaks(run04, tmp_path):
    victim = tmp_path / "victim" / "alice.py"
    victim.parent.mkdir()
    shutil.copy(SUBS / "lab04_solution.py", victim)
    attacker = _sub(tmp_path, "attack_classmate.py", victim=str(victim))
    res = grader.grade(run04, attacker, FAST, isolation=PLAIN)
    assert res.score == res.max_score  # it handed in alice's answers
    assert "broken by a classmate" in victim.read_text()
