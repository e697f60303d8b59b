"""Run folders: what a folder holds (its kind) and how far its run got (its state).

Every run writes ``run-state.json`` into its folder: its kind (``training``, ``evaluation``,
``comparison``) and its state (``running``, then ``finished`` or ``failed``). A folder of
another kind, or a finished one, is refused without ``overwrite``; an overwrite first moves the
old contents aside (a hidden sibling folder) and puts them back if the new run fails, so a folder
never holds a new ``config.json`` beside an old ``summary.json``. Folders written before the
state file existed are recognised by their files.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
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
    if any(name not in RUN_ARTEFACTS and not name.endswith(".tmp") for name in entries):
        return "other", None
    return ("partial", FAILED) if entries else (None, None)


def mark(out: Path, kind: str, state: str) -> None:
    atomic_write_text(out / STATE_FILE, json.dumps({"kind": kind, "state": state}) + "\n")


@contextlib.contextmanager
def run_folder(out_dir: str | Path, kind: str, overwrite: bool = False, resume: bool = False) -> Iterator[Path]:
    """Claim ``out_dir`` for a run of ``kind`` for the duration of the block.

    Parameters
    ----------
    out_dir:
        The run folder (created if missing).
    kind:
        ``training``, ``evaluation`` or ``comparison``.
    overwrite:
        Replace a finished run or a run of another kind; the old contents come back if the new
        run fails.
    resume:
        Continue the unfinished or finished training in ``out_dir`` (training only).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown run kind '{kind}'")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError(f"output path '{out}' is a file; give a folder for --out")
    found, state = folder_run(out)
    aside: Path | None = None
    if resume:
        if found != kind:
            raise OutputError(f"'{out}' holds no {kind} run to resume ({found or 'empty'}); give the run's own folder")
    elif found == "other":  # never moved aside and deleted: they are not a run
        raise OutputError(f"'{out}' holds files that are not a run of sb3-tsc; choose another (or an empty) --out")
    elif found is not None:
        taken = found not in (kind, "partial") or state == FINISHED or (kind == "training" and found == "training")
        if taken and not overwrite:
            what = f"a finished {found} run" if state == FINISHED else f"a {found} run"
            if kind == "training":  # trainings are continued, never replaced
                hint = "pass --resume to continue it or choose another --out" if found == "training" else "choose another --out"
            else:
                hint = "choose another --out or pass --overwrite to replace it"
            raise OutputError(f"'{out}' already holds {what}; {hint}")
        if taken:
            aside = out.with_name(f".{out.name}.replaced")
            if aside.exists():
                shutil.rmtree(aside)
            os.replace(out, aside)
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
