"""Run folders written safely: atomically, exclusively, and never over a folder yieldgrasp did not write.

A :class:`RunFolder` writes into a hidden temporary sibling (``.<name>.XXXX``) and renames it into place at
:meth:`RunFolder.commit`, so a failed or interrupted run leaves no half-written folder. Three rules keep user
files safe:

- every folder it writes holds the marker file :data:`MARKER`; ``force=True`` replaces only a folder that holds
  it (or an empty one), never a user's files, the working folder or a folder above it;
- a lock (``.<name>.lock`` beside the folder, an ``flock`` the kernel drops when the process dies) makes a second
  writer of the same folder fail at once, and the commit itself refuses a folder that appeared meanwhile, so two
  runs into one folder cannot both succeed;
- :meth:`RunFolder.abort` removes the temporary folder; the CLI calls it on errors and on SIGINT, SIGTERM and
  SIGHUP.
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from yieldgrasp.exceptions import OutputError

#: The file that marks a folder as written by yieldgrasp (and so replaceable with ``force``).
MARKER = ".yieldgrasp-run"
MARKER_TEXT = "This folder was written by yieldgrasp; 'yieldgrasp run --force' may replace it.\n"


def json_ready(x: Any) -> Any:
    """JSON-ready: arrays to lists, numpy scalars to Python ones, non-finite floats to "inf", "-inf", "nan"."""
    if isinstance(x, dict):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_ready(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def is_run_folder(path: str | Path) -> bool:
    """True when ``path`` is a folder yieldgrasp wrote (it holds :data:`MARKER`)."""
    return (Path(path) / MARKER).is_file()


def umask() -> int:
    """The process's file-mode creation mask (read by setting it, so set back at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def honour_umask(path: Path, directory: bool = False) -> None:
    """Give a file or folder made by ``tempfile`` (0600 / 0700) the mode a plain ``open``/``mkdir`` would give it.

    ``tempfile`` creates private files, right for the hidden temporary but not for what stays: a run folder or a
    sweep table the user's group or tools should read as their other files (the umask decides, as for any file).
    """
    os.chmod(path, (0o777 if directory else 0o666) & ~umask())


def _lock_nonblocking(fd: int) -> None:
    """An exclusive lock on an open file that fails at once when held: ``flock`` on POSIX, ``msvcrt`` on Windows.

    Imported here, not at the top: a platform without ``fcntl`` still plans and solves (only writing needs a lock).
    """
    try:
        import fcntl
    except ImportError:  # Windows
        try:
            import msvcrt
        except ImportError:
            raise OutputError(
                "this Python has neither fcntl nor msvcrt, so no file lock: yieldgrasp cannot keep two writers of one "
                "folder apart here; plan with 'yieldgrasp solve', or run on Linux, macOS or Windows"
            ) from None
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        return
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)


class _Lock:
    """An exclusive, non-blocking lock on ``path`` (:func:`_lock_nonblocking`), removed on release."""

    def __init__(self, path: Path, target: Path):
        self.path = path
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                _lock_nonblocking(fd)
            except OSError as exc:
                os.close(fd)
                if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EDEADLK):
                    raise
                holder = path.read_text(encoding="utf-8", errors="replace").strip() or "?"
                raise OutputError(
                    f"another yieldgrasp process (pid {holder}) is writing {target}; wait for it to finish or choose "
                    "another --out"
                ) from None
            try:  # the holder may have removed the file between our open and our lock: lock the live one
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd: int | None = fd

    def release(self) -> None:
        if self.fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # while still locked, so nobody locks a file that is going away
        finally:
            os.close(self.fd)
            self.fd = None


class RunFolder:
    """Writes a run folder atomically and exclusively: into a temporary sibling, moved into place by :meth:`commit`.

    Args:
        out_dir: The final folder.
        force: Replace an existing folder, if yieldgrasp wrote it (it holds :data:`MARKER`) or it is empty.

    Raises:
        OutputError: The folder exists and ``force`` is false; it exists and was not written by yieldgrasp; it is
            a file, a symbolic link, the working folder or above it; another process is writing it; or its parent
            cannot be written.
    """

    def __init__(self, out_dir: str | Path, force: bool = False):
        self.final = Path(out_dir)
        self.force = force
        self.target = Path(os.path.abspath(self.final))
        if not self.target.name or self.target.name in (".", ".."):
            raise OutputError(f"{self.final} is not a folder yieldgrasp can write: name a sub-folder with --out")
        parent = self.target.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self._lock = _Lock(parent / f".{self.target.name}.lock", self.final)
        except OSError as exc:
            raise OutputError(f"cannot write into {parent}: {exc}") from None
        try:
            self._check_replaceable()
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.", dir=parent))
            honour_umask(self.tmp, directory=True)  # mkdtemp's 0700 would stay on the committed folder
            (self.tmp / MARKER).write_text(MARKER_TEXT, encoding="utf-8")
        except OSError as exc:
            self._release()
            raise OutputError(f"cannot write into {parent}: {exc}") from None
        except BaseException:
            self._release()
            raise

    def _check_replaceable(self) -> None:
        """Raise OutputError unless the final folder is absent, or present, replaceable and ``force`` is set."""
        t = self.target
        if t.is_symlink():
            raise OutputError(f"{self.final} is a symbolic link; yieldgrasp never replaces one: choose another --out")
        if not t.exists():
            return
        if not t.is_dir():
            raise OutputError(
                f"{self.final} exists and is not a folder; yieldgrasp never replaces a file: choose another --out"
            )
        if not self.force:
            raise OutputError(f"{self.final} exists; choose another --out or pass --force to replace it")
        cwd = Path.cwd().resolve()
        if cwd == t.resolve() or t.resolve() in cwd.parents:
            raise OutputError(
                f"{self.final} is the working folder or holds it; yieldgrasp never replaces it: choose another --out"
            )
        if not is_run_folder(t) and any(t.iterdir()):
            raise OutputError(
                f"{self.final} was not written by yieldgrasp (it has no {MARKER} file), so --force will not replace "
                "it: choose another --out, or move the folder away yourself"
            )

    def path(self, name: str) -> Path:
        """Path of a file inside the (temporary) folder."""
        return self.tmp / name

    def write_text(self, name: str, text: str) -> Path:
        """Write a text file."""
        p = self.path(name)
        p.write_text(text, encoding="utf-8")
        return p

    def write_json(self, name: str, data: dict) -> Path:
        """Write a JSON file."""
        return self.write_text(name, json.dumps(json_ready(data), indent=2, sort_keys=True) + "\n")

    def commit(self) -> Path:
        """Move the finished folder into place, replacing an old one only as :class:`RunFolder` allows.

        Raises:
            OutputError: The final folder appeared meanwhile (without ``force``) or cannot be replaced; the
                temporary folder is removed.
        """
        try:
            self._check_replaceable()
            old = None
            if self.target.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.old.", dir=self.target.parent))
                os.replace(self.target, old / "run")
            try:
                os.rename(self.tmp, self.target)  # fails when another writer put a folder there meanwhile
            except OSError as exc:
                if old is not None:
                    os.replace(old / "run", self.target)
                raise OutputError(
                    f"cannot move the finished run into {self.final}: {exc}; another run may have written it"
                ) from None
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        except BaseException:
            self.abort()
            raise
        self._release()
        return self.final

    def abort(self) -> None:
        """Remove the temporary folder and release the lock."""
        shutil.rmtree(self.tmp, ignore_errors=True)
        self._release()

    def _release(self) -> None:
        lock = getattr(self, "_lock", None)
        if lock is not None:
            lock.release()

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()
