"""How student code is isolated on this machine: which mode, which limits, and the tools.

The grader never runs submitted code as root, nor as the user who runs the grader, unless
the instructor says ``--unsafe-same-user``. :func:`detect` picks the strongest mode the
machine allows:

``"root"``
    The grader runs as root and the kernel allows mount namespaces (a local machine, CI,
    a container with ``CAP_SYS_ADMIN``). Every submission gets its own uid and gid, fresh
    and taken from a high unused range (:func:`allocate_ids`), and runs in private mount,
    PID, network, IPC and UTS namespaces (``unshare``) inside a new root file system holding
    only the system libraries, the read-only student Python and its own tmpfs folder (see
    :mod:`attitude_lab.grading.worker`). Killing the namespace's first process kills
    everything the submission started. Memory and process count of the whole submission
    are bounded by a cgroup (v1 ``memory`` + ``pids``, or v2) where one can be created.
``"root-uid"``
    Root, but no namespaces (a container without ``CAP_SYS_ADMIN``, such as many hosted
    autograders): a fresh uid per submission as above, a 0700 folder owned by it, and the
    process-count limit of that uid; everything the uid started is killed with
    ``kill(-1)`` sent as that uid, and files it left in the world-writable temporary folders
    are removed. The file system is visible as far as its permissions allow, so the grader
    refuses to run when the reference (attitude_lab, MuJoCo, SciPy, the labs) is readable
    by others, and the network is NOT isolated: the output header says so.
``"user"``
    An ordinary user, with unprivileged user namespaces (``unshare --user --map-root-user``):
    the same jail as ``"root"``, the submission running as an unprivileged user of a nested
    user namespace. There is no second uid, so cgroups are used only where delegated.
``"unsafe"``
    ``--unsafe-same-user`` and nothing better is possible: the submission runs as the
    grader's user with only per-process limits. For trusted code only; printed as a warning
    and recorded in results.json.
"""

from __future__ import annotations

import contextlib
import functools
import os
import pwd
import random
import shutil
import signal
import stat
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from attitude_lab.errors import UsageError

# Submission uids come from here: far above any distribution's users (< 60000), systemd's
# dynamic users (61184-65519) and the usual subordinate-id blocks of rootless containers
# (100000 + 65536 n for the first thousands of users), below 2^31.
UID_BASE = 1_900_000_000
UID_SPAN = 200_000_000
UNSHARE = ("--mount", "--net", "--ipc", "--uts", "--pid", "--fork", "--kill-child=SIGKILL")
# world-writable folders where a submission without a private /tmp could leave files
SHARED_TMP = ("/tmp", "/var/tmp", "/dev/shm")


@dataclass(frozen=True)
class Isolation:
    """The isolation mode chosen for this grading run (see the module docstring).

    Attributes
    ----------
    mode : str
        ``"root"``, ``"root-uid"``, ``"user"`` or ``"unsafe"``.
    namespaces : bool
        Private mount/PID/network/IPC namespaces and a new root file system.
    network : bool
        Whether student code can reach the network.
    cgroups : str
        ``"v1"``, ``"v2"`` or ``""`` (no cgroup: per-process limits with a process cap).
    notes : tuple of str
        What is not isolated, for the output header.
    """

    mode: str
    namespaces: bool
    network: bool
    cgroups: str
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def own_uid(self) -> bool:
        """Does every submission get its own uid?"""
        return self.mode in ("root", "root-uid")

    def unshare_command(self) -> list[str]:
        """The ``unshare`` prefix that starts a worker in its namespaces (or ``[]``)."""
        if not self.namespaces:
            return []
        cmd = [_unshare_path(), *UNSHARE]
        if self.mode == "user":
            cmd += ["--user", "--map-root-user"]
        return [*cmd, "--"]

    def describe(self) -> str:
        """One paragraph for the grading output's header."""
        if self.mode == "root":
            who = "its own unprivileged uid"
        elif self.mode == "root-uid":
            who = "its own unprivileged uid (no namespaces on this machine)"
        elif self.mode == "user":
            who = "an unprivileged user of its own user namespace"
        else:
            who = "THE GRADER'S OWN USER (--unsafe-same-user: trusted code only)"
        text = f"Isolation: each submission runs as {who}"
        if self.namespaces:
            text += (" in private mount, PID, network and IPC namespaces, seeing only the "
                     "system libraries, a read-only Python with NumPy and its own folder")
        text += ("; its memory and processes are limited together by "
                 + (f"a cgroup ({self.cgroups})." if self.cgroups else
                    "per-process limits and a process-count limit."))
        if self.network:
            text += " The network is NOT isolated on this machine."
        for n in self.notes:
            text += " " + n
        return text


@functools.cache
def _unshare_path() -> str:
    return shutil.which("unshare") or ""


_PROBE = r"""
import ctypes, os, sys
libc = ctypes.CDLL(None, use_errno=True)
if libc.mount(b"tmpfs", b"/tmp", b"tmpfs", 0, b"size=1m") != 0:
    sys.exit("mount: " + os.strerror(ctypes.get_errno()))
os.makedirs("/tmp/p")
if libc.mount(b"proc", b"/tmp/p", b"proc", 14, None) != 0:
    sys.exit("proc: " + os.strerror(ctypes.get_errno()))
"""


@functools.cache
def _probe_namespaces(user: bool) -> str:
    """'' when a worker could build its jail here; else why not."""
    if not sys.platform.startswith("linux"):
        return "not Linux"
    if not _unshare_path():
        return "no `unshare` command (util-linux)"
    cmd = [_unshare_path(), *UNSHARE, *(["--user", "--map-root-user"] if user else []),
           "--", sys.executable, "-I", "-S", "-c", _PROBE]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=20,
                             stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"unshare failed ({e})"
    if out.returncode != 0:
        return (out.stderr.strip().splitlines() or [f"exit status {out.returncode}"])[-1]
    return ""


def _readable_by_others(path: Path) -> bool:
    """Could an unrelated uid read ``path`` (every parent traversable, path readable)?"""
    try:
        p = path.resolve()
        for parent in [*reversed(p.parents), p]:
            if not parent.stat().st_mode & 0o001:
                return False
        return bool(p.stat().st_mode & 0o004)
    except OSError:
        return False


def reference_paths() -> list[Path]:
    """Folders holding what student code must not read: the library, MuJoCo, SciPy, labs."""
    import importlib.util

    import attitude_lab
    from attitude_lab.grading.labs import labs_root

    out = [Path(attitude_lab.__file__).resolve().parent, labs_root()]
    for name in ("mujoco", "scipy", "rerun"):
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.origin:
            out.append(Path(spec.origin).resolve().parent)
    return out


@functools.cache
def _detect(unsafe_same_user: bool) -> Isolation:
    cg = Cgroup.support()
    if os.geteuid() == 0:
        why = _probe_namespaces(False)
        if not why:
            return Isolation("root", namespaces=True, network=False, cgroups=cg)
        exposed = [str(p) for p in reference_paths() if _readable_by_others(p)]
        if exposed and not unsafe_same_user:
            raise UsageError(
                f"cannot isolate student code here: no mount namespaces ({why}), and the "
                f"reference is readable by other users ({', '.join(exposed)}). Make those "
                "folders unreadable to others (chmod o-rwx), run the grader where "
                "namespaces are allowed, or pass --unsafe-same-user for trusted code")
        notes = ["Without namespaces the submission can see every file readable by "
                 "others."]
        if exposed:
            notes.append("The reference is readable by others: --unsafe-same-user.")
        return Isolation("root-uid", namespaces=False, network=True, cgroups=cg,
                         notes=tuple(notes))
    why = _probe_namespaces(True)
    if not why:
        return Isolation("user", namespaces=True, network=False, cgroups="",
                         notes=("There is no second uid: the submission's files belong to "
                                "the grader's user, outside its jail it can reach none.",))
    if unsafe_same_user:
        return Isolation("unsafe", namespaces=False, network=True, cgroups="",
                         notes=(f"No isolation is possible here ({why}).",))
    raise UsageError(
        f"cannot isolate student code as an ordinary user here: unprivileged user "
        f"namespaces are not available ({why}). Install and allow them (Debian: "
        "`sysctl kernel.unprivileged_userns_clone=1`; Ubuntu 24.04: an AppArmor profile "
        "for unshare), grade as root, or pass --unsafe-same-user for trusted code")


def detect(unsafe_same_user: bool = False) -> Isolation:
    """The isolation mode for this machine (probed once per process).

    Raises :class:`~attitude_lab.errors.UsageError` naming what is missing when no safe
    mode exists and ``unsafe_same_user`` is False.
    """
    return _detect(bool(unsafe_same_user))


# ---- submission uids -----------------------------------------------------------------------

def _uid_in_use(uid: int) -> bool:
    try:
        pwd.getpwuid(uid)
        return True
    except KeyError:
        pass
    return bool(processes_of(uid))


def allocate_ids(rng: random.Random | None = None) -> tuple[int, int]:
    """A fresh (uid, gid) for one submission: unused by any account or process."""
    rng = rng or random.SystemRandom()
    for _ in range(100):
        uid = UID_BASE + rng.randrange(UID_SPAN)
        if not _uid_in_use(uid):
            return uid, uid
    raise UsageError("cannot find an unused uid for a submission")  # pragma: no cover


def proc_pids() -> list[int]:
    """Every PID in /proc (empty where there is no /proc)."""
    try:
        return [int(e) for e in os.listdir("/proc") if e.isdigit()]
    except OSError:  # pragma: no cover
        return []


def processes_of(uid: int) -> list[int]:
    """PIDs of live processes (not zombies) whose real uid is ``uid`` (from /proc)."""
    out = []
    for e in proc_pids():
        try:
            with open(f"/proc/{e}/status", "rb") as f:
                dead = False
                for line in f:
                    if line.startswith(b"State:"):
                        dead = line.split()[1] in (b"Z", b"X")
                    elif line.startswith(b"Uid:"):
                        if int(line.split()[1]) == uid and not dead:
                            out.append(e)
                        break
        except (OSError, ValueError, IndexError):
            continue
    return out


def kill_uid(uid: int, gid: int, timeout: float = 5.0) -> int:
    """Kill every process of ``uid`` until none is left; return how many were seen.

    A child that becomes ``uid`` sends ``kill(-1, SIGKILL)``, which reaches exactly the
    processes that uid may signal (its own), however they were detached; repeated until
    /proc shows none (a process forking at that moment is caught by the next round).
    """
    seen: set[int] = set()
    end = time.monotonic() + timeout
    while True:
        left = processes_of(uid)
        if not left:
            return len(seen)
        seen.update(left)
        pid = os.fork()
        if pid == 0:  # pragma: no cover - child
            try:
                os.setgroups([])
                os.setresgid(gid, gid, gid)
                os.setresuid(uid, uid, uid)
                os.kill(-1, signal.SIGKILL)
            finally:
                os._exit(0)
        os.waitpid(pid, 0)
        if time.monotonic() > end:
            return len(seen)
        time.sleep(0.005)


def remove_files_of(uid: int, roots: tuple[str, ...] = SHARED_TMP) -> int:
    """Delete what ``uid`` left in the shared temporary folders; return how many entries."""
    n = 0
    for root in roots:
        try:
            entries = list(os.scandir(root))
        except OSError:
            continue
        for e in entries:
            try:
                st = e.stat(follow_symlinks=False)
            except OSError:
                continue
            if st.st_uid != uid:
                continue
            with contextlib.suppress(OSError):
                if stat.S_ISDIR(st.st_mode):
                    shutil.rmtree(e.path)
                else:
                    os.unlink(e.path)
                n += 1
    return n


# ---- cgroups -------------------------------------------------------------------------------

def _mountinfo() -> list[tuple[str, str, str]]:
    """(mount point, fs type, super options) of every mount."""
    out = []
    try:
        with open("/proc/self/mountinfo") as f:
            for line in f:
                left, _, right = line.partition(" - ")
                fields, rfields = left.split(), right.split()
                if len(fields) >= 5 and len(rfields) >= 3:
                    out.append((fields[4], rfields[0], rfields[2]))
    except OSError:  # pragma: no cover
        pass
    return out


def _own_cgroups() -> dict[str, str]:
    """Controller (or ``""`` for v2) -> this process's cgroup path."""
    out: dict[str, str] = {}
    try:
        with open("/proc/self/cgroup") as f:
            for line in f:
                parts = line.rstrip("\n").split(":", 2)
                if len(parts) == 3:
                    for c in parts[1].split(",") if parts[1] else [""]:
                        out[c] = parts[2]
    except OSError:  # pragma: no cover
        pass
    return out


class Cgroup:
    """One submission's cgroup(s): memory and process count of all its processes together.

    Create with :meth:`create` (None where cgroups cannot be written); :meth:`join` adds the
    calling process (used in the worker's ``preexec_fn``); :meth:`kill` kills every member;
    :meth:`remove` deletes the group.
    """

    def __init__(self, dirs: list[Path], kind: str) -> None:
        self.dirs = dirs
        self.kind = kind
        self._procs = [str(d / "cgroup.procs") for d in dirs]

    @staticmethod
    def _parents() -> tuple[str, list[Path]]:
        own = _own_cgroups()
        mounts = _mountinfo()
        v1: dict[str, Path] = {}
        for point, fstype, opts in mounts:
            if fstype == "cgroup":
                for c in ("memory", "pids"):
                    if c in opts.split(","):
                        v1[c] = Path(point)
        if "memory" in v1 and "pids" in v1 and "memory" in own and "pids" in own:
            return "v1", [v1["memory"] / own["memory"].lstrip("/"),
                          v1["pids"] / own["pids"].lstrip("/")]
        for point, fstype, _ in mounts:
            if fstype == "cgroup2" and "" in own:
                base = Path(point) / own[""].lstrip("/")
                try:
                    ctl = (base / "cgroup.subtree_control").read_text().split()
                except OSError:
                    continue
                if "memory" in ctl and "pids" in ctl:
                    return "v2", [base]
        return "", []

    @staticmethod
    @functools.cache
    def support() -> str:
        """``"v1"``, ``"v2"`` or ``""``: can this process create a limited child group?"""
        if os.geteuid() != 0:
            return ""
        probe = Cgroup.create(f"attitude-lab-probe-{os.getpid()}", 1 << 30, 64)
        if probe is None:
            return ""
        probe.remove()
        return probe.kind

    @staticmethod
    def create(name: str, memory_bytes: int, pids: int) -> Cgroup | None:
        """A new child group with these limits, or None when that cannot be done here."""
        kind, parents = Cgroup._parents()
        if not kind:
            return None
        made: list[Path] = []
        try:
            for p in parents:
                d = p / name
                d.mkdir()
                made.append(d)
            if kind == "v1":
                mem, pid = made
                (mem / "memory.limit_in_bytes").write_text(str(memory_bytes))
                with contextlib.suppress(OSError):  # no swap either, where accounted
                    (mem / "memory.memsw.limit_in_bytes").write_text(str(memory_bytes))
                (pid / "pids.max").write_text(str(pids))
            else:
                (made[0] / "memory.max").write_text(str(memory_bytes))
                with contextlib.suppress(OSError):
                    (made[0] / "memory.swap.max").write_text("0")
                (made[0] / "pids.max").write_text(str(pids))
        except OSError:
            for d in made:
                with contextlib.suppress(OSError):
                    d.rmdir()
            return None
        return Cgroup(made, kind)

    def join(self) -> None:
        """Move the calling process into the group (call in the child before ``exec``)."""
        pid = str(os.getpid())
        for f in self._procs:
            fd = os.open(f, os.O_WRONLY)
            try:
                os.write(fd, pid.encode())
            finally:
                os.close(fd)

    def members(self) -> list[int]:
        out: set[int] = set()
        for f in self._procs:
            try:
                with open(f) as fh:
                    out.update(int(x) for x in fh.read().split())
            except (OSError, ValueError):
                continue
        return sorted(out)

    def kill(self, timeout: float = 5.0) -> int:
        """SIGKILL every member until the group is empty; return how many were seen."""
        seen: set[int] = set()
        end = time.monotonic() + timeout
        while True:
            pids = self.members()
            if not pids or time.monotonic() > end:
                return len(seen)
            seen.update(pids)
            for p in pids:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.kill(p, signal.SIGKILL)
            time.sleep(0.005)

    def memory_failures(self) -> int:
        """How often the group hit its memory limit (v1 ``failcnt``, v2 ``max`` events)."""
        try:
            if self.kind == "v1":
                return int((self.dirs[0] / "memory.failcnt").read_text())
            for line in (self.dirs[0] / "memory.events").read_text().splitlines():
                key, _, val = line.partition(" ")
                if key == "max":
                    return int(val)
        except (OSError, ValueError):
            pass
        return 0

    def memory_peak(self) -> int:
        """Largest memory use of the whole group so far, bytes (0 when unknown)."""
        name = "memory.max_usage_in_bytes" if self.kind == "v1" else "memory.peak"
        try:
            return int((self.dirs[0] / name).read_text())
        except (OSError, ValueError):
            return 0

    def remove(self) -> None:
        """Delete the group (after :meth:`kill`); retried briefly while it drains."""
        for d in self.dirs:
            for _ in range(100):
                try:
                    d.rmdir()
                    break
                except FileNotFoundError:
                    break
                except OSError:
                    time.sleep(0.01)
