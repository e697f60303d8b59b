"""Run folders: what a folder holds (its kind) and how far its run got (its state).

Every run writes ``run-state.json`` into its folder: its kind (``training``, ``evaluation``,
``comparison``) and its state (``running``, then ``finished`` or ``failed``). A folder of
another kind, or a finished one, is refused without ``overwrite``; an overwrite first moves the
old contents aside (the hidden sibling ``.<name>.replaced``) and puts them back if the new run
fails, so a folder never holds a new ``config.json`` beside an old ``summary.json``. If the
process is killed meanwhile, the next run into the folder puts the old run back first (unless
the new one had finished). A training is never replaced (it is continued); one that stopped
before its first checkpoint is a failed start and a new training may take its folder.

A run holds the lock file ``.<name>.lock`` beside its folder (``flock``: the system releases it
when the process dies), so two runs never write into one folder. Folders written before the
state file existed are recognised by their files.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import shutil
import time
from pathlib import Path
from typing import Iterator

from sb3_tsc.errors import OutputError
from sb3_tsc.metrics import atomic_write_text

STATE_FILE = "run-state.json"
KINDS = ("training", "evaluation", "comparison")
RUNNING, FINISHED, FAILED = "running", "finished", "failed"
# what runs write into their folders: a folder holding only these is an unfinished run of some kind
RUN_ARTEFACTS = {
    STATE_FILE, "run.json", "config.json", "metrics.csv", "summary.json", "activations.npz", "sumo", "tb", "checkpoints",
    "episodes.csv", "validation", "best", "workers", "comparison.md", "comparison.csv",
}  # fmt: skip
# what a training writes (a failed start loses these, and nothing else, to the next training)
TRAINING_ARTEFACTS = {STATE_FILE, "config.json", "episodes.csv", "tb", "sumo", "checkpoints", "validation", "best", "workers", ".best.tmp"}


def folder_run(out: str | Path) -> tuple[str | None, str | None]:
    """``(kind, state)`` of the run in ``out``; ``(None, None)`` for a missing or empty folder.

    A folder without a state file counts as: a comparison if it has ``comparison.md``, a
    finished evaluation if it has ``summary.json``, a training if it has ``checkpoints/`` or
    ``episodes.csv`` (resumable, so ``running``), an unfinished evaluation if it has
    ``config.json`` only, a folder holding only other run artefacts (``sumo/``, ``run.json``) as
    ``("partial", "failed")`` (any run may use it), and a folder of other files as ``("other", None)``.
    """
    out = Path(out)
    if not out.is_dir():
        return None, None
    state_file = out / STATE_FILE
    if state_file.is_file():
        try:
            data = json.loads(state_file.read_text())
            return str(data["kind"]), str(data["state"])
        except (ValueError, KeyError, TypeError):
            raise OutputError(f"'{state_file}' is not a run state file; delete it or choose another --out") from None
    if (out / "comparison.md").is_file():
        return "comparison", FINISHED
    if (out / "summary.json").is_file():
        return "evaluation", FINISHED
    if (out / "checkpoints").is_dir() or (out / "episodes.csv").is_file():
        return "training", RUNNING
    if (out / "config.json").is_file():
        return "evaluation", FAILED
    entries = [p.name for p in out.iterdir()]
    if any(name not in RUN_ARTEFACTS and not name.endswith((".tmp", ".lock")) for name in entries):
        return "other", None
    return ("partial", FAILED) if entries else (None, None)


def has_checkpoint(out: Path) -> bool:
    """True if a training folder holds a checkpoint (a folder with its runner state, of either
    format) or a pointer to one (``checkpoints/LATEST``): then it can be resumed, never replaced."""
    root = Path(out) / "checkpoints"
    states = ("runner_state.json", "runner_state.pkl")
    return (root / "LATEST").is_file() or any((p / name).is_file() for p in root.glob("episode-*") for name in states)


def mark(out: Path, kind: str, state: str) -> None:
    atomic_write_text(out / STATE_FILE, json.dumps({"kind": kind, "state": state}) + "\n")


def _holder(lock: Path) -> str:
    """The pid written in a lock file (its holder writes it just after taking the lock)."""
    for _ in range(20):
        with contextlib.suppress(OSError):
            text = lock.read_text().strip()
            if text.isdigit():
                return text
        time.sleep(0.05)
    return "unknown"


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold the lock of run folder ``out`` for the block; raise ``OutputError`` if another run holds it."""
    real = out.resolve()  # one lock however the folder is spelled (relative, absolute, through a link)
    lock = real.with_name(f".{real.name}.lock")
    for above in real.parents:  # a file where a folder must be: the system's own words for it
        if above.exists():
            if not above.is_dir():
                raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(above))
            break
    real.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputError(f"'{out}' is in use by another run (pid {_holder(lock)}); wait for it or choose another --out") from None
        try:  # the previous holder may have removed the file after we opened it: lock the one that is there
            if os.fstat(fd).st_ino == os.stat(lock).st_ino:
                break
        except FileNotFoundError:
            pass
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)  # before the release, so a waiting run locks a fresh file
        os.close(fd)


def _aside(out: Path) -> Path:
    out = out if out.name else out.resolve()  # "." has no name of its own
    return out.with_name(f".{out.name}.replaced")


def restore_replaced(out: Path) -> None:
    """Put back the run an overwrite moved aside and a kill left there (unless the new run finished)."""
    aside = _aside(out)
    if not aside.is_dir():
        return
    found, state = folder_run(out)
    if state == FINISHED:  # the kill came after the new run finished, before the old one was removed
        shutil.rmtree(aside)
        return
    if found == "other":
        raise OutputError(f"'{out}' holds files that are not a run of sb3-tsc and '{aside}' the run they replaced; move one of them away")
    if out.exists():
        shutil.rmtree(out)  # an overwrite that never finished
    os.replace(aside, out)


def _claim(out: Path, kind: str, overwrite: bool, resume: bool) -> Path | None:
    """Check that a run of ``kind`` may use ``out``; move an old run aside; return where it went."""
    found, state = folder_run(out)
    if resume:
        if found != kind:
            raise OutputError(f"'{out}' holds no {kind} run to resume ({found or 'empty'}); give the run's own folder")
        return None
    if found == "other":  # never moved aside and deleted: they are not a run
        raise OutputError(f"'{out}' holds files that are not a run of sb3-tsc; choose another (or an empty) --out")
    if found == "training" and kind != "training":
        raise OutputError(f"'{out}' holds a training run; trainings are never replaced: choose another --out")
    if found == "training":
        if has_checkpoint(out):
            raise OutputError(f"'{out}' already holds a training run; pass --resume to continue it or choose another --out")
        for name in TRAINING_ARTEFACTS:  # a failed start: nothing in it to keep
            path = out / name
            shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)
        return None
    if found is None or (found in (kind, "partial") and state != FINISHED):
        return None
    if not overwrite:
        what = f"a finished {found} run" if state == FINISHED else f"a {found} run"
        hint = "choose another --out" if kind == "training" else "choose another --out or pass --overwrite to replace it"
        raise OutputError(f"'{out}' already holds {what}; {hint}")
    aside = _aside(out)
    os.replace(out, aside)
    return aside


@contextlib.contextmanager
def run_folder(out_dir: str | Path, kind: str, overwrite: bool = False, resume: bool = False) -> Iterator[Path]:
    """Claim ``out_dir`` for a run of ``kind`` for the duration of the block (its lock held).

    Parameters
    ----------
    out_dir:
        The run folder (created if missing).
    kind:
        ``training``, ``evaluation`` or ``comparison``.
    overwrite:
        Replace a finished run or a run of another kind (never a training); the old contents come
        back if the new run fails.
    resume:
        Continue the unfinished or finished training in ``out_dir`` (training only).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown run kind '{kind}'")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError(f"output path '{out}' is a file; give a folder for --out")
    with folder_lock(out):
        restore_replaced(out)
        aside = _claim(out, kind, overwrite, resume)
        try:
            out.mkdir(parents=True, exist_ok=True)
            mark(out, kind, RUNNING)
        except OSError:
            if aside is not None:
                os.replace(aside, out)
            raise
        try:
            yield out
        except BaseException:
            if aside is not None:
                shutil.rmtree(out, ignore_errors=True)
                os.replace(aside, out)
            elif out.is_dir():
                mark(out, kind, FAILED)
            raise
        mark(out, kind, FINISHED)
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)
