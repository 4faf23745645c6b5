"""Run folders: one run owns one folder.

- The default folder ``outputs/<recipe>/<YYYYmmdd-HHMMSS>[-k]`` is created atomically (``mkdir``
  fails if it exists, then ``-1``, ``-2``, ... are tried), so two runs started in the same second get
  two folders.
- An explicit ``run_dir`` that already holds files is refused (:class:`RunFolderError`, exit 2 in
  the CLI) unless the run continues it (``resume=`` into it, or a restartable pipeline such as
  ``reproduce``) or ``overwrite=true`` is given; ``overwrite`` moves the old content to a sibling
  ``<run_dir>.old-<stamp>`` and never deletes it. A ``run_dir`` naming a file is refused.
- While a run is alive it holds ``<run_dir>/.lock`` (:class:`filelock.FileLock`, an OS lock that
  dies with its process); ``<run_dir>/.owner`` records the PID. A second writer is refused naming
  that PID; a lock left by a process that is gone is taken over with a warning.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import socket
import warnings
from pathlib import Path

from filelock import FileLock, Timeout

from torchrl_suas.runs.config import ConfigError

__all__ = ["RunFolderError", "LOCK_NAME", "OWNER_NAME", "holds_run", "check_run_dir", "claim_run_dir",
           "release_run_dir", "move_aside"]

LOCK_NAME = ".lock"
OWNER_NAME = ".owner"

#: Folders this process owns: path -> its lock.
_HELD: dict[Path, FileLock] = {}


class RunFolderError(ConfigError):
    """A run folder cannot be used by this run (a ConfigError: one line, exit 2 in the CLI)."""


def holds_run(path: Path) -> bool:
    """Whether ``path`` is a folder with anything in it."""
    return Path(path).is_dir() and any(Path(path).iterdir())


#: Recipes whose runs continue with ``resume=<run folder>``: a training run, or an evaluation sweep
#: that has not finished (it still has its ``episodes.partial.jsonl``).
RESUMABLE = ("train", "robust", "evaluate")


def _resumable(path: Path, recipe: str) -> bool:
    return recipe in RESUMABLE and (recipe != "evaluate" or (path / "episodes.partial.jsonl").is_file())


def check_run_dir(run_dir: str, *, continues: bool = False, overwrite: bool = False, recipe: str = "") -> None:
    """Refuse ``run_dir`` (the ``run_dir`` key) before any work if this run may not write there."""
    if not run_dir:
        return
    path = Path(run_dir)
    if path.exists() and not path.is_dir():
        raise RunFolderError(f"run_dir: {path} is a file, not a folder")
    if holds_run(path) and not (continues or overwrite):
        what = ", ".join(sorted(p.name for p in path.iterdir())[:4])
        hint = f"continue it with resume={path}, " if _resumable(path, recipe) else ""
        raise RunFolderError(f"run_dir: {path} already holds a run ({what}...); {hint}choose another run_dir, "
                             "or move it aside with overwrite=true")


def move_aside(path: Path) -> Path:
    """Rename ``path`` to a fresh sibling ``<name>.old-<stamp>[-k]``; returns the new path."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    for k in range(1000):
        target = path.with_name(f"{path.name}.old-{stamp}{'' if k == 0 else f'-{k}'}")
        if not target.exists():
            path.rename(target)
            return target
    raise RunFolderError(f"run_dir: cannot move {path} aside (too many {path.name}.old-{stamp}-* folders)")


def new_default_folder(recipe: str) -> Path:
    """Create and return a fresh ``outputs/<recipe>/<timestamp>[-k]`` folder (atomic: ``mkdir`` either makes it or fails)."""
    root = Path("outputs") / recipe
    root.mkdir(parents=True, exist_ok=True)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    for k in range(10_000):
        path = root / (stamp if k == 0 else f"{stamp}-{k}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise RunFolderError(f"run_dir: no free default folder under {root} for {stamp}")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_owner(path: Path) -> dict:
    try:
        return json.loads((path / OWNER_NAME).read_text())
    except (OSError, ValueError):
        return {}


def claim_run_dir(run_dir: str, recipe: str, *, continues: bool = False, overwrite: bool = False) -> Path:
    """Check, create (or move aside, with ``overwrite``) and lock the run folder; returns it.

    The lock is held until :func:`release_run_dir` or the end of the process. Claiming a folder this
    process already owns returns it unchanged.
    """
    if not run_dir:
        path = new_default_folder(recipe)
    else:
        path = Path(run_dir)
        if path.resolve() in _HELD:
            return path
        check_run_dir(run_dir, continues=continues, overwrite=overwrite, recipe=recipe)
        if overwrite and holds_run(path) and not continues:
            _locked_by_other(path)
            moved = move_aside(path)
            warnings.warn(f"overwrite=true: moved the previous content of {path} to {moved}", stacklevel=3)
        path.mkdir(parents=True, exist_ok=True)
    previous = _read_owner(path)
    lock = FileLock(str(path / LOCK_NAME), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise RunFolderError(f"run_dir: {path} is in use by PID {previous.get('pid', '?')} on "
                             f"{previous.get('host', '?')} (since {previous.get('started', '?')})") from None
    pid = previous.get("pid")
    if isinstance(pid, int) and pid != os.getpid() and previous.get("host") == socket.gethostname() \
            and not previous.get("released") and not _pid_alive(pid):
        warnings.warn(f"{path}: taking over the lock of PID {pid}, which is gone", stacklevel=3)
    (path / OWNER_NAME).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "recipe": recipe,
                                               "started": _dt.datetime.now().isoformat(timespec="seconds")}))
    _HELD[path.resolve()] = lock
    return path


def _locked_by_other(path: Path) -> None:
    """Raise if another live process holds ``path``'s lock (before moving the folder away)."""
    if not (path / LOCK_NAME).exists():
        return
    probe = FileLock(str(path / LOCK_NAME), timeout=0)
    try:
        probe.acquire()
    except Timeout:
        owner = _read_owner(path)
        raise RunFolderError(f"run_dir: {path} is in use by PID {owner.get('pid', '?')}; "
                             "overwrite=true cannot move a running run aside") from None
    probe.release()


def release_run_dir(path: Path) -> None:
    """Release this process's lock on ``path`` (a no-op if it holds none)."""
    lock = _HELD.pop(Path(path).resolve(), None)
    if lock is None:
        return
    owner = _read_owner(Path(path))
    if owner.get("pid") == os.getpid():
        (Path(path) / OWNER_NAME).write_text(json.dumps({**owner, "released": True}))
    lock.release()
