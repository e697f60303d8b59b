"""Recheck a committed evaluation: rerun it from its own ``config.json`` and compare every number.

    python -m sb3_tsc.reproduce.recheck <run folder> [<run folder> ...] [--out DIR]

A run folder made by ``run.py evaluate`` or by a controller or evaluate run of ``reproduce``
holds its evaluation's settings as the ``eval`` table of ``config.json``. The recheck builds the
:class:`~sb3_tsc.runner.EvalConfig` from that table, runs it with the current code into a
temporary folder (or ``--out``), and compares every value of ``summary.json`` and every cell of
``metrics.csv`` with the committed ones, exactly (NaN equals NaN). A learners' evaluation finds
its checkpoint at the path it saved or, when the results were made elsewhere, under the folder's
parents by the path's tail (``.../results/<run>/checkpoints/episode-NNNN``).

It also reports the code the folder names: the commit and whether the tree was modified, as
``reproduce`` records them in ``run.json``. Exit code 0: every folder identical; 1: a number
differs (the first one of each file is named); 2: a folder or option cannot be used.
"""

from __future__ import annotations

import csv
import json
import math
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from sb3_tsc.errors import ConfigError
from sb3_tsc.reproduce.oneline import OneLineParser, run_command
from sb3_tsc.runner import EvalConfig, evaluate

COMPARED = ("summary.json", "metrics.csv")
MISSING = "missing"
MADE_BY = ("run.py evaluate", "reproduce's controller or evaluate runs")
SHOWN_ONE_SIDED = 5
CHECKPOINT_TAIL = 3  # <training>/checkpoints/episode-NNNN: a shorter tail could match another run's


@dataclass(frozen=True)
class Difference:
    """One value that differs between the committed and the rerun files.

    Parameters
    ----------
    file:
        ``summary.json`` or ``metrics.csv``.
    key:
        Dotted key of the summary, or column of the metrics (``rows``/``columns``: their count or names).
    row:
        Data row of ``metrics.csv`` (1: the first after the header); None for the summary.
    committed, new:
        The two values (``missing`` where one side has none).
    time_s:
        The committed row's ``time_s``, to find the control step.
    """

    file: str
    key: str
    row: int | None
    committed: Any
    new: Any
    time_s: float | None = None

    @property
    def one_sided(self) -> bool:
        """A key, column or row that only one side has (not a number that differs)."""
        return MISSING in (self.committed, self.new) or (self.row is None and self.key in ("columns", "rows") and self.file == "metrics.csv")

    def __str__(self) -> str:
        where = f"{self.file} key '{self.key}'" if self.row is None else f"{self.file} column '{self.key}', row {self.row}"
        if self.time_s is not None:
            where += f" (time_s {self.time_s:g})"
        return f"{where}: committed {value_text(self.committed)}, new {value_text(self.new)}"


def value_text(value: Any) -> str:
    """A compared value as printed: text as it is (``missing``, column lists), numbers in full."""
    return value if isinstance(value, str) else repr(value)


def same(a: Any, b: Any) -> bool:
    """Equal values; NaN equals NaN (a rerun of a run without trips repeats its NaN)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b if isinstance(a, bool) or isinstance(b, bool) else a == b


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """Dotted key -> value of every leaf of nested dicts and lists (list items as ``key.0``)."""
    if isinstance(data, dict):
        items = [(str(k), v) for k, v in data.items()]
    elif isinstance(data, list):
        items = [(str(i), v) for i, v in enumerate(data)]
    else:
        return {prefix: data}
    flat: dict[str, Any] = {}
    for key, value in items:
        flat.update(flatten(value, f"{prefix}.{key}" if prefix else key))
    return flat


def compare_summaries(committed: dict[str, Any], new: dict[str, Any]) -> list[Difference]:
    """Every differing or missing value of two summaries, in the committed file's order."""
    old_flat, new_flat = flatten(committed), flatten(new)
    keys = list(dict.fromkeys([*old_flat, *new_flat]))
    return [
        Difference("summary.json", k, None, old_flat.get(k, MISSING), new_flat.get(k, MISSING))
        for k in keys
        if k not in old_flat or k not in new_flat or not same(old_flat[k], new_flat[k])
    ]


def cell(text: str) -> float | str:
    """A CSV cell as a number when it reads as one (``nan`` included), else its text."""
    try:
        return float(text)
    except ValueError:
        return text


def read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """Header and data rows of a CSV file."""
    with Path(path).open(newline="") as f:
        rows = list(csv.reader(f))
    return (rows[0], rows[1:]) if rows else ([], [])


def compare_metrics(committed: Path, new: Path) -> list[Difference]:
    """Every differing cell of two ``metrics.csv`` files, row by row (the first is where they part)."""
    old_head, old_rows = read_rows(committed)
    new_head, new_rows = read_rows(new)
    found = []
    if old_head != new_head:
        only_old, only_new = [c for c in old_head if c not in new_head], [c for c in new_head if c not in old_head]
        if only_old or only_new:  # name the columns one side lacks, not the whole header
            found.append(Difference("metrics.csv", "columns", None, "only " + (", ".join(only_old) or "none"), "only " + (", ".join(only_new) or "none")))
        else:
            found.append(Difference("metrics.csv", "columns", None, "in another order", "in another order"))
    if len(old_rows) != len(new_rows):
        found.append(Difference("metrics.csv", "rows", None, len(old_rows), len(new_rows)))
    shared = [c for c in old_head if c in new_head]
    old_at, new_at = {c: old_head.index(c) for c in shared}, {c: new_head.index(c) for c in shared}
    for r, (old, row) in enumerate(zip(old_rows, new_rows), start=1):
        when = cell(old[old_at["time_s"]]) if "time_s" in old_at else None
        time_s = when if isinstance(when, float) else None
        for c in shared:
            a, b = cell(old[old_at[c]]), cell(row[new_at[c]])
            if not same(a, b):
                found.append(Difference("metrics.csv", c, r, a, b, time_s))
    return found


def compare_folders(committed: Path, new: Path) -> list[Difference]:
    """Every difference of ``summary.json`` and ``metrics.csv`` between two run folders."""
    summaries = [json.loads((Path(f) / "summary.json").read_text()) for f in (committed, new)]
    return [*compare_summaries(*summaries), *compare_metrics(Path(committed) / "metrics.csv", Path(new) / "metrics.csv")]


def locate_checkpoint(saved: str, folder: Path) -> Path:
    """The checkpoint an evaluation saved as ``saved``: under the folder's parents by the longest
    tail of the path (results made on another machine keep their layout), else at ``saved``."""
    path = Path(saved)
    parts = path.parts[1:] if path.is_absolute() else path.parts
    parents = list(Path(folder).resolve().parents)
    for length in range(len(parts), min(CHECKPOINT_TAIL, len(parts)) - 1, -1):
        for parent in parents:
            candidate = parent.joinpath(*parts[-length:])
            if candidate.is_dir():
                return candidate
    if path.is_dir():
        return path
    raise ConfigError(
        f"the checkpoint '{saved}' that '{folder}' evaluated is neither there nor under the folder's parents; "
        "put its training run folder back where the results keep it (or beside them) and recheck again"
    )


def rerun_config(folder: str | Path) -> EvalConfig:
    """The evaluation a run folder's ``config.json`` saved, its checkpoint located (see :func:`locate_checkpoint`)."""
    folder = Path(folder)
    path = folder / "config.json"
    if not folder.is_dir() or not path.is_file():
        raise ConfigError(f"'{folder}' holds no config.json; give a run folder made by {' or '.join(MADE_BY)}")
    missing = [name for name in COMPARED if not (folder / name).is_file()]
    if missing:
        raise ConfigError(f"'{folder}' holds no {' or '.join(missing)}: its run did not finish; give a finished run folder")
    try:
        data = json.loads(path.read_text())
    except ValueError as exc:
        raise ConfigError(f"'{path}' is not JSON ({exc}); give a run folder made by {' or '.join(MADE_BY)}") from None
    if not isinstance(data, dict) or not isinstance(data.get("eval"), dict):
        kind = "a validation episode" if isinstance(data, dict) and "validation_after_episodes" in data else "not an evaluation"
        raise ConfigError(f"'{folder}' is {kind} (its config.json has no eval table); give a run folder made by {' or '.join(MADE_BY)}")
    try:
        config = EvalConfig.from_dict(data["eval"])
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"the eval table of '{path}' does not fit the current code ({exc}); recheck it with the code that made it") from None
    if config.checkpoint is not None:
        config = replace(config, checkpoint=str(locate_checkpoint(config.checkpoint, folder)))
    return config


def recorded_code(folder: str | Path) -> dict[str, Any] | None:
    """The code ``run.json`` says made the folder (``commit``, ``modified``), or None if it names none."""
    marker = Path(folder) / "run.json"
    try:
        code = json.loads(marker.read_text()).get("code")
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(code, dict) or not code.get("commit"):
        return None
    return {"commit": str(code["commit"]), "modified": code.get("modified")}


def recheck(folder: str | Path, out: str | Path | None = None, progress: bool = False) -> list[Difference]:
    """Rerun the evaluation of ``folder`` with the current code; return every difference (empty: identical).

    Parameters
    ----------
    folder:
        A finished evaluation run folder (``config.json`` with its ``eval`` table, ``summary.json``,
        ``metrics.csv``).
    out:
        Where the rerun writes its run folder (default: a temporary folder, removed afterwards).
    progress:
        Show the rerun's progress bar.
    """
    config = rerun_config(folder)
    if config.checkpoint is not None:
        import torch

        torch.set_num_threads(1)  # as reproduce evaluates: one thread per run
    if out is not None:
        if Path(folder).resolve() in (Path(out).resolve(), *Path(out).resolve().parents):
            raise ConfigError(f"the rerun's folder '{out}' is '{folder}' or lies inside it; give another --out")
        evaluate(config, out, progress=progress, overwrite=True)
        return compare_folders(Path(folder), Path(out))
    with tempfile.TemporaryDirectory(prefix="recheck-") as tmp:
        evaluate(config, Path(tmp) / "run", progress=progress)
        return compare_folders(Path(folder), Path(tmp) / "run")


def code_text(code: dict[str, Any]) -> str:
    """``commit <hash> (tree modified|unmodified|state unknown)``."""
    tree = {True: "modified", False: "unmodified"}.get(code.get("modified"), "state unknown")
    return f"commit {code['commit']} (tree {tree})"


def code_line(folder: Path) -> str:
    """What the folder says of the code that made it."""
    code = recorded_code(folder)
    if code is None:
        return "  run.json names no commit (made by run.py evaluate, or by reproduce before it recorded the code)"
    return f"  made by {code_text(code)}"


def report(differences: list[Difference]) -> str:
    """The verdict on one folder: identical, or the first difference of each file and their count."""
    if not differences:
        return f"  identical: every number of {' and '.join(COMPARED)} is the committed one"
    values = [d for d in differences if not d.one_sided]
    one_sided = [d for d in differences if d.one_sided]
    lines = [f"  DIFFERS: {len(values)} value(s) differ, {len(one_sided)} key(s), column(s) or row count(s) on one side only"]
    for name in COMPARED:
        first = next((d for d in values if d.file == name), None)
        if first is not None:
            lines.append(f"  first differing value: {first}")
    lines += [f"  one side only: {d}" for d in one_sided[:SHOWN_ONE_SIDED]]
    if len(one_sided) > SHOWN_ONE_SIDED:
        lines.append(f"  ... and {len(one_sided) - SHOWN_ONE_SIDED} more on one side only")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit code (0 identical, 1 differs, 2 unusable input)."""
    parser = OneLineParser(prog="python -m sb3_tsc.reproduce.recheck", description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", type=Path, metavar="FOLDER", help="evaluation run folders to rerun and compare")
    parser.add_argument("--out", type=Path, help="keep the reruns here (one subfolder per folder) instead of a temporary folder")
    parser.add_argument("--progress", action="store_true", help="show each rerun's progress bar")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    args = parser.parse_args(argv)

    def body() -> int:
        for folder in args.folders:
            rerun_config(folder)  # every folder checked before the first rerun
        if args.out is not None and len({f.resolve().name for f in args.folders}) < len(args.folders):
            raise ConfigError("two folders have the same name, so their reruns would share --out; recheck them one at a time")
        from sb3_tsc.reproduce.executor import code_version  # it imports torch: only on the command line

        current = code_version()
        print(f"rerunning with {code_text(current) if current['commit'] else 'code outside a git checkout'}", flush=True)
        differing = 0
        for folder in args.folders:
            print(f"{folder}:\n{code_line(folder)}", flush=True)
            out = args.out / folder.resolve().name if args.out is not None else None
            differences = recheck(folder, out, args.progress)
            differing += bool(differences)
            print(report(differences), flush=True)
        if len(args.folders) > 1:
            print(f"{len(args.folders) - differing} of {len(args.folders)} folder(s) identical")
        return 1 if differing else 0

    return run_command(parser.prog, body, args.debug)


if __name__ == "__main__":
    sys.exit(main())
