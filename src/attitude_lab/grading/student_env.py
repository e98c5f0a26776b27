"""The Python that student code runs on: the grader's interpreter and NumPy, nothing else.

Student code must not be able to import the reference solution (``attitude_lab``), MuJoCo,
SciPy or a lab's ``checks.py``, and it must run as a user that cannot read the grader's own
environment (a venv that may live in a private home folder). So the grader builds, once, a
separate, read-only, world-readable copy of what student code may use:

``<cache>/python-<key>/``
    ``bin/python3`` (a copy of the grader's interpreter binary), ``lib/libpython*.so*`` when
    the interpreter is a shared build, ``lib/python3.X/`` (the standard library, without its
    test suite, IDLE, Tk and ensurepip) and ``lib/python3.X/site-packages/`` holding only
    ``numpy`` (and ``numpy.libs``). Python finds its prefix from the binary's location, so
    the copy is self-contained.
``<cache>/worker-<hash>.py``
    The sandbox worker script (:mod:`attitude_lab.grading.worker`), content-addressed.

``<key>`` hashes the interpreter's version and location and NumPy's version and location:
a new Python or NumPy makes a new copy. The copy is built in a temporary folder beside it
and renamed into place, so concurrent graders never see half an environment. ``<cache>``
is ``$ATTITUDE_LAB_CACHE`` when set, else ``/var/cache/attitude-lab`` for root and
``~/.cache/attitude-lab`` for other users. Under root the cache folder must be owned by
root and writable by nobody else (else it is refused: a planted interpreter would run with
the grader's files in reach).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import stat
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path

from attitude_lab.errors import UsageError

WORKER_SOURCE = Path(__file__).with_name("worker.py")

# parts of the standard library student code has no use for (and that are large)
_STDLIB_SKIP = {"site-packages", "dist-packages", "test", "idlelib", "tkinter", "turtledemo",
                "ensurepip", "lib2to3", "venv", "pydoc_data", "unittest/test",
                "__phello__"}
_READY = ".complete"


@dataclass(frozen=True)
class StudentEnv:
    """A built student environment.

    Attributes
    ----------
    root : Path
        The environment's prefix (``python-<key>``); bind-mounted read-only in the jail.
    python : Path
        Its interpreter.
    worker : Path
        The worker script, readable by everybody.
    library_path : str
        Value for ``LD_LIBRARY_PATH`` (the copied ``libpython``), or ``""``.
    cache : Path
        The cache folder holding both.
    """

    root: Path
    python: Path
    worker: Path
    library_path: str
    cache: Path


def cache_dir() -> Path:
    """Where student environments are kept (see the module docstring)."""
    env = os.environ.get("ATTITUDE_LAB_CACHE")
    if env:
        return Path(env).absolute()
    if os.geteuid() == 0:
        return Path("/var/cache/attitude-lab")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base).absolute() / "attitude-lab"


def _numpy_dirs() -> list[Path]:
    import numpy as np

    pkg = Path(np.__file__).resolve().parent
    out = [pkg]
    libs = pkg.parent / "numpy.libs"
    if libs.is_dir():
        out.append(libs)
    return out


def _key() -> str:
    import numpy as np

    h = hashlib.sha256()
    for part in (sys.version, os.path.realpath(sys.executable), sys.base_prefix,
                 np.__version__, str(_numpy_dirs()[0])):
        h.update(part.encode() + b"\0")
    return h.hexdigest()[:16]


def _check_cache_owner(path: Path) -> None:
    """Refuse a cache folder someone else could write to (under root)."""
    if os.geteuid() != 0:
        return
    st = path.lstat()
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        raise UsageError(f"the grader's cache {path} is not a folder; remove it")
    if st.st_uid != 0 or st.st_mode & 0o022:
        raise UsageError(f"the grader's cache {path} is writable by a user other than root "
                         f"(owner uid {st.st_uid}, mode {stat.S_IMODE(st.st_mode):o}); "
                         "remove it or set ATTITUDE_LAB_CACHE to a root-owned folder")


def _make_cache(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True, mode=0o755)
        os.chmod(path, 0o755)
    except OSError as e:
        raise UsageError(f"cannot create the grader's cache folder {path}: "
                         f"{e.strerror or e} (set ATTITUDE_LAB_CACHE)") from None
    _check_cache_owner(path)


def _publish(tmp: Path, final: Path) -> None:
    """Rename a finished build into place (another grader may have won the race)."""
    try:
        os.rename(tmp, final)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not (final / _READY).is_file():
            raise


def _readonly_for_all(top: Path) -> None:
    """Directories 0755, files 0644 (0755 when executable), nothing writable but by owner."""
    for dirpath, _dirnames, filenames in os.walk(top):
        os.chmod(dirpath, 0o755)
        for f in filenames:
            p = os.path.join(dirpath, f)
            if os.path.islink(p):
                continue
            mode = os.stat(p).st_mode
            os.chmod(p, 0o755 if mode & 0o111 else 0o644)


def _copy_stdlib(src: Path, dst: Path) -> None:
    def ignore(d: str, names: list[str]) -> set[str]:
        rel = os.path.relpath(d, src)
        skip = set()
        for n in names:
            sub = n if rel == "." else f"{rel}/{n}"
            if sub in _STDLIB_SKIP or (rel == "." and n in _STDLIB_SKIP) \
                    or n.startswith("config-"):
                skip.add(n)
        return skip

    shutil.copytree(src, dst, ignore=ignore, symlinks=True)


def _build(final: Path) -> None:
    tmp = Path(tempfile.mkdtemp(prefix=final.name + ".build-", dir=final.parent))
    try:
        ver = f"python{sys.version_info.major}.{sys.version_info.minor}"
        (tmp / "bin").mkdir()
        shutil.copy2(os.path.realpath(sys.executable), tmp / "bin" / "python3")
        libdir = tmp / "lib"
        libdir.mkdir()
        if sysconfig.get_config_var("Py_ENABLE_SHARED"):
            name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var(
                "LDLIBRARY") or ""
            # where it is now (a copy such as this environment itself), else where it was
            # installed
            found = [p / name for p in (Path(sys.base_prefix) / "lib",
                                        Path(sysconfig.get_config_var("LIBDIR") or "/"))
                     if os.access(p / name, os.R_OK)]
            lib = found[0] if found else Path(name)
            if not found:
                raise UsageError(f"cannot find the Python shared library {lib} to build the "
                                 "student environment")
            shutil.copy2(lib, libdir / name)
        _copy_stdlib(Path(sysconfig.get_paths()["stdlib"]), libdir / ver)
        site = libdir / ver / "site-packages"
        site.mkdir()
        for d in _numpy_dirs():
            shutil.copytree(d, site / d.name, symlinks=True,
                            ignore=shutil.ignore_patterns("tests", "*.pyi"))
        _readonly_for_all(tmp)
        (tmp / _READY).write_text("ok\n")
        os.chmod(tmp / _READY, 0o644)
        _publish(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _worker_copy(cache: Path) -> Path:
    data = WORKER_SOURCE.read_bytes()
    path = cache / f"worker-{hashlib.sha256(data).hexdigest()[:16]}.py"
    if path.is_file() and path.read_bytes() == data:
        return path
    fd, tmp = tempfile.mkstemp(prefix=".worker-", dir=cache)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


_BUILT: dict[str, StudentEnv] = {}


def student_env() -> StudentEnv:
    """The student environment for this interpreter, built on first use (a few seconds)."""
    cache = cache_dir()
    key = _key()
    got = _BUILT.get(f"{cache}:{key}")
    if got is not None and got.python.is_file():
        return got
    _make_cache(cache)
    root = cache / f"python-{key}"
    if not (root / _READY).is_file():
        if root.exists():  # a broken leftover
            shutil.rmtree(root, ignore_errors=True)
        try:
            _build(root)
        except OSError as e:
            raise UsageError(f"cannot build the student Python in {root}: "
                             f"{e.strerror or e}") from None
    libs = [str(p.parent) for p in (root / "lib").glob("libpython*")]
    env = StudentEnv(root=root, python=root / "bin" / "python3", worker=_worker_copy(cache),
                     library_path=libs[0] if libs else "", cache=cache)
    _BUILT[f"{cache}:{key}"] = env
    return env
