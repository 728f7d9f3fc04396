"""Output folders written as one transaction, and the lock that serialises their writers.

Every command that writes into an output folder (``generated/`` or a ``--out DIR``) collects
its files in an :class:`OutputSet` and calls :meth:`OutputSet.commit`, which

1. takes the folder's lock (:class:`FolderLock`, ``fcntl.flock`` on the sibling file
   ``<parent>/.<name>.pdw-lock``; a second writer waits for it, readers take it shared);
2. removes the leftovers of an earlier run that was killed (``<parent>/.<name>.pdw-stage-*``
   and ``.<name>.pdw-old-*``; only ever created under the lock, so nobody else is using them);
3. checks the folder (:func:`check_output_dir`): it must be new, empty, or a pdw output folder
   (one holding the marker file ``.pdw-output``; a folder in the layout of ``generated/``
   written before the marker existed is accepted and gets the marker), and nothing may stand
   where a new file or folder must go; otherwise a :class:`PdwError` before anything is written;
4. builds a complete copy of the new folder as the sibling ``.<name>.pdw-stage-<pid>-<n>``:
   every file it keeps, and every new file whose bytes equal the old ones, is hard-linked from
   the old folder (so its mtime, which ``make`` relies on, stays); new and changed files are
   written and fsynced; files of a folder the command owns completely (``owns=``) that it did
   not put are left out (they are removed);
5. swaps the copy in with one ``renameat2(RENAME_EXCHANGE)`` (Linux), so a reader, or a
   process killed at any instant, sees either the complete old or the complete new folder;
   where the exchange is unavailable it renames the old folder to ``.<name>.pdw-old-*`` and the
   copy into place: then there is an instant with no folder (step 2 of the next run restores the
   old one if the process died in it), never a mix;
6. removes the old folder and releases the lock.

The folder of a transaction is the outermost folder holding the marker among the target and
its ancestors, so ``pdw maps --out generated/maps`` and ``pdw parts --out generated`` share
one lock and one swap. A lock whose holder was killed is released by the kernel (that is what
``flock`` does), so the next run takes it at once and says so when the lock file names a
process of this host that no longer exists.

Test hooks (for the reliability tests only): ``PDW_TEST_KILL_AT=<stage>`` SIGKILLs the process
when the commit reaches ``<stage>``; ``PDW_TEST_PAUSE_AT=<stage>:<file>`` creates
``<file>.reached`` there and waits until ``<file>`` exists. Stages, in order: ``locked``,
``cleaned``, ``file-<n>`` (after the n-th new file is written into the copy, from 1),
``staged``, ``old-moved`` (only without the exchange), ``swapped``, ``done``.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import fcntl
import itertools
import json
import os
import shutil
import signal
import socket
import stat
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any, Iterable, Iterator, Mapping

from pipeline.core.atomic import dumps_json
from pipeline.core.errors import PdwError

MARKER = ".pdw-output"
MARKER_TEXT = ("pdw output folder: written as one transaction by pdw (pipeline/core/outputs.py); "
               "files put here by hand may be removed.\n")
STAGE_TAG = ".pdw-stage-"
OLD_TAG = ".pdw-old-"
LOCK_SUFFIX = ".pdw-lock"
LOCK_TIMEOUT_ENV = "PDW_LOCK_TIMEOUT_S"
DEFAULT_LOCK_TIMEOUT_S = 600.0
KILL_ENV = "PDW_TEST_KILL_AT"
PAUSE_ENV = "PDW_TEST_PAUSE_AT"

# What the layout of ``generated/`` held before the marker existed: a folder holding only
# these names (and, in a maps folder, its PNGs) is accepted once as an output folder.
LEGACY_FILES = frozenset({
    "massprops.json", "params.yaml", "stress.json", "robust.json", "robust.png",
    "report.html", "report.md", "report_data.json", "report_screenshot.png", "walker.xml",
    "compare3d.json", "compare3d.png", "maps.json"})
LEGACY_DIRS = frozenset({"stl", "maps", "stress"})
OLD_TMP_PREFIX = ".tmp."  # crash leftovers of the former per-file writer; never copied

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
_stage_counter = itertools.count(1)


# --------------------------------------------------------------------------- test hooks
def _hook(stage: str) -> None:
    """The test hooks of the module docstring."""
    if os.environ.get(KILL_ENV) == stage:
        os.kill(os.getpid(), signal.SIGKILL)
    pause = os.environ.get(PAUSE_ENV)
    if pause and pause.partition(":")[0] == stage:
        go = Path(pause.partition(":")[2])
        Path(f"{go}.reached").touch()
        deadline = time.monotonic() + 120.0
        while not go.exists() and time.monotonic() < deadline:
            time.sleep(0.01)


# --------------------------------------------------------------------------- paths
def _siblings(folder: Path, tag: str) -> list[Path]:
    return sorted(folder.parent.glob(f".{folder.name}{tag}*"))


def lock_path(folder: Path | str) -> Path:
    """The lock file of ``folder``: ``<parent>/.<name>.pdw-lock`` (outside the swapped folder)."""
    folder = Path(folder)
    return folder.parent / f".{folder.name}{LOCK_SUFFIX}"


def _absolute(path: Path | str) -> Path:
    return Path(os.path.realpath(os.path.abspath(path)))


def output_folder(target: Path | str) -> tuple[Path, PurePosixPath]:
    """The folder a transaction into ``target`` swaps, and ``target`` relative to it.

    The folder is the outermost of ``target`` and its ancestors that holds the marker, else
    ``target`` itself (symbolic links resolved).
    """
    target = _absolute(target)
    folder = target
    for d in reversed([target, *target.parents]):
        if _is_file(d / MARKER):
            folder = d
            break
    return folder, PurePosixPath(target.relative_to(folder).as_posix())


def _is_file(p: Path) -> bool:
    try:
        return p.is_file()
    except OSError:
        return False


def _is_legacy(folder: Path, names: set[str]) -> bool:
    shown = {n for n in names if not n.startswith(OLD_TMP_PREFIX)}
    if not shown & (LEGACY_FILES | LEGACY_DIRS):
        return False
    maps_pngs = "maps.json" in shown
    return all(n in LEGACY_FILES or (n in LEGACY_DIRS and (folder / n).is_dir())
               or (maps_pngs and n.endswith(".png")) for n in shown)


def _check_folder(folder: Path) -> None:
    """Step 3 of the commit for the folder itself (see the module docstring)."""
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise PdwError(f"output folder {folder} is a file, not a folder")
    if not folder.exists():
        for a in folder.parents:
            if a.exists():
                if not a.is_dir():
                    raise PdwError(f"output folder {folder}: {a} is a file, not a folder")
                break
        return
    names = set(os.listdir(folder))
    if not names or MARKER in names:
        pass
    elif not _is_legacy(folder, names):
        shown = ", ".join(sorted(names)[:5]) + (", ..." if len(names) > 5 else "")
        raise PdwError(f"output folder {folder} is not empty and is not a pdw output folder "
                       f"(no {MARKER} marker; it holds {shown}): choose a new or empty folder")
    for d in LEGACY_DIRS:
        p = folder / d
        if p.is_symlink():
            raise PdwError(f"output folder {folder}: {p} is a symbolic link where pdw writes "
                           "a folder")
        if p.exists() and not p.is_dir():
            raise PdwError(f"output folder {folder}: {p} is a file where pdw writes a folder")


def _check_inside(folder: Path, rel: PurePosixPath) -> None:
    """Every existing component of ``folder/rel`` but the last must be a real folder."""
    p = folder
    for part in rel.parts[:-1]:
        p = p / part
        if p.is_symlink():
            raise PdwError(f"cannot write {folder / rel}: {p} is a symbolic link")
        if p.exists() and not p.is_dir():
            raise PdwError(f"cannot write {folder / rel}: {p} is a file where a folder must go")
        if not p.exists():
            return
    last = folder / rel
    if rel.parts and (last.is_symlink() or last.is_dir()):
        kind = "a symbolic link" if last.is_symlink() else "a folder"
        raise PdwError(f"cannot write {last}: it is {kind}")


def check_output_dir(path: Path | str) -> Path:
    """Check that ``path`` can be an output folder, without writing anything.

    Parameters
    ----------
    path : Path or str
        The folder a command writes into (its ``--out``).

    Returns
    -------
    Path
        ``path`` made absolute, symbolic links resolved.

    Raises
    ------
    PdwError
        ``path`` or an ancestor is a file; ``path`` is a non-empty folder that is not a pdw
        output folder; a file stands where pdw writes a folder.
    """
    folder, rel = output_folder(path)
    _check_folder(folder)
    if rel.parts:
        _check_inside(folder, rel / "x")
    return folder.joinpath(*rel.parts)


def relative_path(rel: str | os.PathLike) -> PurePosixPath:
    """``rel`` as a relative posix path that stays inside its root; PdwError otherwise."""
    text = os.fspath(rel)
    p = PurePosixPath(text.replace(os.sep, "/"))
    if not text or p.is_absolute() or any(part in ("..", "") for part in p.parts) \
            or p.parts in ((), (".",)) or "\0" in text:
        raise PdwError(f"output path {text!r} does not lie inside the output folder")
    return PurePosixPath(*[q for q in p.parts if q != "."])


def _inside(root: Path, p: Path) -> bool:
    r, q = os.path.realpath(root), os.path.realpath(p)
    return q == r or q.startswith(r + os.sep)


# --------------------------------------------------------------------------- lock
def _holder_text(info: Mapping[str, Any] | None) -> str:
    if not info:
        return "an unknown process"
    return (f"pid {info.get('pid')} on {info.get('host')} ({info.get('command', '?')}, "
            f"since {info.get('start', '?')})")


def _read_holder(fd: int) -> dict | None:
    try:
        data = os.pread(fd, 4096, 0)
        return json.loads(data) if data.strip() else None
    except (OSError, ValueError):
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def lock_timeout_s() -> float:
    """How long a run waits for a lock, in seconds (``$PDW_LOCK_TIMEOUT_S``, default 600)."""
    text = os.environ.get(LOCK_TIMEOUT_ENV)
    if not text:
        return DEFAULT_LOCK_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        raise PdwError(f"{LOCK_TIMEOUT_ENV}={text!r}: not a number of seconds") from None
    if not value >= 0:
        raise PdwError(f"{LOCK_TIMEOUT_ENV}={text!r}: must be >= 0 seconds")
    return value


_held: dict[Path, list] = {}        # lock path -> [fd, shared, depth] held by this process
_held_guard = threading.RLock()


class FolderLock:
    """The lock of one output folder (or cache kind): ``fcntl.flock`` on a sibling file.

    An exclusive lock (writers) waits for every other holder, a shared one (readers of
    several files of the folder) only for writers. A waiting run prints once
    ``waiting for <lock file>: locked by pid N on HOST (...)`` to stderr and gives up with a
    :class:`PdwError` naming the holder after :func:`lock_timeout_s`. The lock file holds the
    holder's pid, host, command line and start time (JSON); an exclusive holder empties it
    when it releases the lock, so a non-empty file found by the next holder was left by a
    killed process (the kernel released its ``flock``), which it reports as taken over.
    Re-entrant within one process (a shared lock is converted to an exclusive one when the
    same process asks for both).
    """

    def __init__(self, folder: Path | str, shared: bool = False):
        self.folder = Path(folder)
        self.path = lock_path(self.folder)
        self.shared = shared
        self._converted = False

    def _flock(self, fd: int, shared: bool) -> None:
        mode = fcntl.LOCK_SH if shared else fcntl.LOCK_EX
        try:
            fcntl.flock(fd, mode | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            pass
        holder = _read_holder(fd)
        print(f"waiting for {self.path}: locked by {_holder_text(holder)}", file=sys.stderr,
              flush=True)
        timeout = lock_timeout_s()
        deadline = time.monotonic() + timeout
        delay = 0.01
        while True:
            try:
                fcntl.flock(fd, mode | fcntl.LOCK_NB)
                return
            except BlockingIOError:
                pass
            if time.monotonic() >= deadline:
                holder = _read_holder(fd) or holder
                raise PdwError(f"{self.folder} is locked by {_holder_text(holder)}; gave up "
                               f"after {timeout:g} s (set {LOCK_TIMEOUT_ENV} to wait longer)")
            time.sleep(delay)
            delay = min(delay * 2, 0.2)

    def _stamp(self, fd: int) -> None:
        old = _read_holder(fd)
        host = socket.gethostname()
        if old and old.get("host") == host and isinstance(old.get("pid"), int) \
                and old["pid"] != os.getpid() and not _alive(old["pid"]):
            print(f"taking over a stale lock of pid {old['pid']} ({self.path}; its process is "
                  f"gone and the kernel released its lock)", file=sys.stderr, flush=True)
        info = {"pid": os.getpid(), "host": host, "command": "pdw " + " ".join(sys.argv[1:])
                if os.path.basename(sys.argv[0]) == "pdw" else " ".join(sys.argv),
                "start": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        data = json.dumps(info).encode() + b"\n"
        os.pwrite(fd, data, 0)
        os.ftruncate(fd, len(data))

    def __enter__(self) -> FolderLock:
        with _held_guard:
            entry = _held.get(self.path)
            if entry is not None:
                if entry[1] and not self.shared:
                    self._flock(entry[0], shared=False)
                    entry[1] = False
                    self._stamp(entry[0])
                    self._converted = True
                entry[2] += 1
                return self
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                self._flock(fd, self.shared)
                if not self.shared:
                    self._stamp(fd)
            except BaseException:
                os.close(fd)
                raise
            _held[self.path] = [fd, self.shared, 1]
            return self

    def __exit__(self, *exc) -> None:
        with _held_guard:
            entry = _held[self.path]
            entry[2] -= 1
            if self._converted:
                os.ftruncate(entry[0], 0)
                fcntl.flock(entry[0], fcntl.LOCK_SH)
                entry[1] = True
            if entry[2] == 0:
                if not entry[1]:
                    os.ftruncate(entry[0], 0)
                fcntl.flock(entry[0], fcntl.LOCK_UN)
                os.close(entry[0])
                del _held[self.path]


@contextlib.contextmanager
def reading(*paths: Path | str) -> Iterator[None]:
    """Hold the shared lock of the output folder of each of ``paths`` (existing ones only),
    so that no commit lands between a command's reads of several of their files."""
    with contextlib.ExitStack() as stack:
        seen = set()
        for p in paths:
            folder, _ = output_folder(p)
            if folder in seen or not folder.is_dir():
                continue
            seen.add(folder)
            stack.enter_context(FolderLock(folder, shared=True))
        yield


# --------------------------------------------------------------------------- swap
def _renameat2():
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        f = libc.renameat2
    except (OSError, AttributeError):
        return None
    f.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    f.restype = ctypes.c_int
    return f


_RENAMEAT2 = _renameat2()


def exchange(a: Path, b: Path) -> bool:
    """Swap the folders ``a`` and ``b`` in one atomic step; False where the system cannot."""
    if _RENAMEAT2 is None:
        return False
    rc = _RENAMEAT2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    e = ctypes.get_errno()
    if e in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EPERM):
        return False
    raise OSError(e, os.strerror(e), str(a), None, str(b))


def _fsync_dir(d: Path) -> None:
    fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _rmtree(p: Path) -> None:
    if p.is_symlink() or p.is_file():
        p.unlink()
    elif p.exists():
        shutil.rmtree(p)


def clean_leftovers(folder: Path) -> None:
    """Step 2 of the commit (the caller holds the folder's lock): restore the old folder when
    a run died between the two renames of the fallback swap, then remove every staging copy
    and old folder of earlier runs."""
    olds = _siblings(folder, OLD_TAG)
    if olds and not folder.exists() and not folder.is_symlink():
        newest = max(olds, key=lambda p: p.stat().st_mtime_ns)
        os.rename(newest, folder)
        olds.remove(newest)
    for p in _siblings(folder, STAGE_TAG) + olds:
        _rmtree(p)


# --------------------------------------------------------------------------- the set
@dataclass(frozen=True)
class CommitResult:
    """What a commit changed, as posix paths relative to the set's root.

    ``changed``: files written whose bytes are new; ``removed``: files of an owned folder that
    the set did not put. ``root``: the set's root folder.
    """
    root: Path
    changed: tuple[str, ...]
    removed: tuple[str, ...]

    @property
    def changed_paths(self) -> list[Path]:
        return [self.root / r for r in self.changed]

    @property
    def removed_paths(self) -> list[Path]:
        return [self.root / r for r in self.removed]


def _same_bytes(p: Path, data: bytes) -> bool:
    try:
        st = p.lstat()
        return stat.S_ISREG(st.st_mode) and st.st_size == len(data) and p.read_bytes() == data
    except OSError:
        return False


def _link_or_copy(src: Path, dst: Path) -> None:
    if src.is_symlink():
        os.symlink(os.readlink(src), dst)
        return
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        shutil.copy2(src, dst, follow_symlinks=False)


def _write_new(p: Path, data: bytes) -> None:
    fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fchmod(fd, 0o644)
        os.fsync(fd)
    finally:
        os.close(fd)


class OutputSet:
    """The files one command writes into an output folder, committed as one transaction.

    Parameters
    ----------
    root : Path or str
        The command's output folder (its ``--out``).
    owns : iterable of str
        Folders (relative to ``root``) the command owns completely: a file there that the set
        does not put is removed by the commit.

    Nothing is written before :meth:`commit`; see the module docstring for what it does.
    """

    def __init__(self, root: Path | str, owns: Iterable[str] = ()):
        self.root = Path(root)
        self._files: dict[PurePosixPath, bytes] = {}
        self._owns: set[PurePosixPath] = set()
        for d in owns:
            self.own(d)

    def own(self, rel_dir: str | os.PathLike) -> None:
        """Declare ``rel_dir`` owned completely by this set."""
        self._owns.add(relative_path(rel_dir))

    def put_bytes(self, rel: str | os.PathLike, data: bytes) -> None:
        self._files[relative_path(rel)] = bytes(data)

    def put_text(self, rel: str | os.PathLike, text: str) -> None:
        self.put_bytes(rel, text.encode("utf-8"))

    def put_json(self, rel: str | os.PathLike, obj: Any) -> None:
        self.put_text(rel, dumps_json(obj))

    def files(self) -> dict[str, bytes]:
        """The files put so far: relative posix path -> bytes."""
        return {r.as_posix(): d for r, d in self._files.items()}

    def commit(self) -> CommitResult:
        """Write the set as one transaction (module docstring); return what changed."""
        check_output_dir(self.root)
        folder, prefix = output_folder(self.root)
        if folder == Path(folder.anchor):
            raise PdwError(f"cannot use the file system root {folder} as an output folder")
        folder.parent.mkdir(parents=True, exist_ok=True)
        with FolderLock(folder):
            _hook("locked")
            clean_leftovers(folder)
            _hook("cleaned")
            folder, prefix = output_folder(self.root)  # the marker may have changed meanwhile
            _check_folder(folder)
            new = {prefix / r: d for r, d in self._files.items()}
            new[PurePosixPath(MARKER)] = MARKER_TEXT.encode()
            owns = [prefix / d for d in self._owns]
            for rel in new:
                _check_inside(folder, rel)
            changed = sorted(r for r, d in new.items() if not _same_bytes(folder / r, d))
            removed = self._removed(folder, new, owns)
            if changed or removed:
                self._swap(folder, new, set(changed), set(removed), owns)
            _hook("done")
        strip = len(prefix.parts)
        return CommitResult(self.root,
                            tuple(PurePosixPath(*r.parts[strip:]).as_posix() for r in changed
                                  if r != PurePosixPath(MARKER)),
                            tuple(PurePosixPath(*r.parts[strip:]).as_posix() for r in removed))

    @staticmethod
    def _removed(folder: Path, new: Mapping[PurePosixPath, bytes],
                 owns: list[PurePosixPath]) -> list[PurePosixPath]:
        out = []
        for d in owns:
            base = folder.joinpath(*d.parts)
            if not base.is_dir() or base.is_symlink():
                continue
            for dirpath, dirnames, filenames in os.walk(base):
                for n in filenames + [x for x in dirnames if Path(dirpath, x).is_symlink()]:
                    rel = PurePosixPath(Path(dirpath, n).relative_to(folder).as_posix())
                    if rel not in new:
                        out.append(rel)
        return sorted(out)

    def _swap(self, folder: Path, new: Mapping[PurePosixPath, bytes],
              changed: set[PurePosixPath], removed: set[PurePosixPath],
              owns: list[PurePosixPath]) -> None:
        stage = folder.parent / f".{folder.name}{STAGE_TAG}{os.getpid()}-{next(_stage_counter)}"
        os.mkdir(stage, 0o755)
        try:
            self._fill(folder, stage, new, changed, removed, owns)
            _hook("staged")
            if folder.exists():
                if not exchange(stage, folder):
                    old = folder.parent / f".{folder.name}{OLD_TAG}{os.getpid()}"
                    os.rename(folder, old)
                    _hook("old-moved")
                    os.rename(stage, folder)
                    stage = old
            else:
                os.rename(stage, folder)
            _fsync_dir(folder.parent)
            _hook("swapped")
        finally:
            _rmtree(stage)  # after the swap it holds the old folder

    @staticmethod
    def _fill(folder: Path, stage: Path, new: Mapping[PurePosixPath, bytes],
              changed: set[PurePosixPath], removed: set[PurePosixPath],
              owns: list[PurePosixPath]) -> None:
        """Step 4 of the commit: the complete new folder in ``stage`` (an owned folder the
        set left empty is left out: it is the command's, and it holds nothing)."""
        dirs = [stage]
        if folder.is_dir():
            for dirpath, dirnames, filenames in os.walk(folder):
                src_dir = Path(dirpath)
                rel_dir = src_dir.relative_to(folder)
                dst_dir = stage / rel_dir
                for n in sorted(dirnames):
                    src = src_dir / n
                    if src.is_symlink():
                        filenames.append(n)
                        continue
                    os.mkdir(dst_dir / n, stat.S_IMODE(src.stat().st_mode) | 0o700)
                    dirs.append(dst_dir / n)
                dirnames[:] = [n for n in dirnames if not (src_dir / n).is_symlink()]
                for n in sorted(filenames):
                    rel = PurePosixPath((rel_dir / n).as_posix())
                    if n.startswith(OLD_TMP_PREFIX) or rel in removed or rel in changed:
                        continue
                    _link_or_copy(src_dir / n, dst_dir / n)
        for i, rel in enumerate(sorted(changed), 1):
            dst = stage.joinpath(*rel.parts)
            if not _inside(stage, dst.parent):
                raise PdwError(f"output path {rel} does not lie inside {folder}")
            for p in reversed([dst.parent, *dst.parent.parents]):
                if _inside(stage, p) and p != stage and not p.exists():
                    os.mkdir(p, 0o755)
                    dirs.append(p)
            if not _inside(stage, dst.parent):
                raise PdwError(f"output path {rel} does not lie inside {folder}")
            with contextlib.suppress(FileNotFoundError):
                os.unlink(dst)
            _write_new(dst, new[rel])
            _hook(f"file-{i}")
        for d in reversed(dirs):
            rel = PurePosixPath(d.relative_to(stage).as_posix())
            if d != stage and any(rel == o or o in rel.parents for o in owns) \
                    and not any(d.iterdir()):
                os.rmdir(d)
                continue
            _fsync_dir(d)


@contextlib.contextmanager
def output_set(root: Path | str, owns: Iterable[str] = ()) -> Iterator[OutputSet]:
    """``with output_set(out) as st: st.put_text(...)``: committed when the block succeeds,
    nothing written when it raises."""
    st = OutputSet(root, owns)
    yield st
    st.commit()


__all__ = ["CommitResult", "DEFAULT_LOCK_TIMEOUT_S", "FolderLock", "KILL_ENV",
           "LOCK_TIMEOUT_ENV", "MARKER", "MARKER_TEXT", "OutputSet", "PAUSE_ENV",
           "check_output_dir", "clean_leftovers", "exchange", "lock_path", "lock_timeout_s",
           "output_folder", "output_set", "reading", "relative_path"]
