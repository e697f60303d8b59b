"""Run a set of runs in parallel, each writing only its own folder.

Every run executes in a fresh process (libsumo allows one simulation per process), on this
machine or on a Ray cluster (see :mod:`sb3_tsc.reproduce.backends`), as many at a time as there
are workers. A finished run leaves ``run.json`` with ``"status": "finished"`` and is
skipped next time; an interrupted training resumes from its last checkpoint; a failed run is
reported, the runs that need it are skipped, and all others go on.
"""

from __future__ import annotations

import json
import subprocess
import time
import traceback
from pathlib import Path
from typing import Any

from sb3_tsc import __version__
from sb3_tsc.metrics import write_json
from sb3_tsc.reproduce.backends import absolute_root, make_backend
from sb3_tsc.reproduce.run_configs import run_config, run_scenario
from sb3_tsc.reproduce.runsets import NETWORK_FILES, RunSpec
from sb3_tsc.reproduce.saved import check_folders, check_settings
from sb3_tsc.reproduce.sim2real import execute_fine_tune
from sb3_tsc.runner import TrainConfig, evaluate, train
from sb3_tsc.runner.checkpoint import latest_checkpoint, load_runner_state
from sb3_tsc.scenario.generated import generate_network, random_trips

__all__ = ["FINISHED", "Schedule", "check_folders", "check_settings", "execute", "code_version", "execute_run", "run_config", "run_scenario", "run_status"]

FINISHED = "finished"


def run_status(root: Path, run: RunSpec, configs_dir: Path | None = None) -> str | None:
    """``finished``, ``failed`` or None (not run, or interrupted).

    A folder made with other settings than the run has now is refused (see
    :func:`check_settings`; with ``configs_dir``, trainings are also checked against what their
    configuration file gives today, so an edited ``tuned.toml`` is never taken for the finished run).
    """
    check_settings(root, run, configs_dir)
    marker = Path(root) / run.key / "run.json"
    if not marker.is_file():
        return None
    data = json.loads(marker.read_text())
    if run.kind == "network" and not all((marker.parent / f).is_file() for f in NETWORK_FILES):
        return None  # generated inputs are not kept in the repository: made again (deterministic)
    if run.params.get("record_activations") and not (marker.parent / "activations.npz").is_file():
        return None  # the activations are not kept in the repository either: evaluated again
    return data.get("status")


def code_version() -> dict[str, Any]:
    """The code a run is made by: the package version and, in a git checkout, its commit and
    whether the package or the configurations differ from it (``commit`` None elsewhere)."""
    source = Path(__file__).resolve().parents[2]
    found: dict[str, Any] = {"sb3_tsc": __version__, "commit": None, "modified": None}
    try:
        head = subprocess.run(["git", "-C", str(source), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return found
        changed = subprocess.run(
            ["git", "-C", str(source), "status", "--porcelain", "--", "sb3_tsc", "wrappers", "experiments"], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return found
    found["commit"] = head.stdout.strip()
    found["modified"] = bool(changed.stdout.strip()) if changed.returncode == 0 else None
    return found


def execute_run(run: RunSpec, root: str, configs_dir: str) -> float:
    """Execute one run in this process; return its wall time. Raises on failure."""
    import torch

    torch.set_num_threads(1)
    started = time.perf_counter()
    code = code_version()  # as the run starts: a commit made while it runs did not make it
    out = Path(root) / run.key
    if run.kind == "network":
        p = run.params
        net = generate_network(out / NETWORK_FILES[0], p["netgenerate"])
        random_trips(net, out / NETWORK_FILES[1], p["seconds"], p["trip_period_s"], p["seed"])
    elif run.kind == "fine-tune":
        execute_fine_tune(run, Path(root), run_scenario)
    elif run.kind == "train" and latest_checkpoint(out) is not None:
        config = TrainConfig.from_saved(load_runner_state(latest_checkpoint(out))["config"])
        # runs checkpointed before trainings saved their scenario get it from the plan
        scenario = None if config.scenario is not None else run_scenario(run.params, config.train_demand, config.rows, config.cols)
        train(None, out, resume=True, progress=False, echo=False, scenario=scenario)
    else:
        config = run_config(run, Path(root), Path(configs_dir))
        if isinstance(config, TrainConfig):
            train(config, out, progress=False, echo=False)
        else:
            evaluate(config, out, progress=False, overwrite=True)
    wall = time.perf_counter() - started
    write_json(out / "run.json", {"status": FINISHED, "kind": run.kind, "params": run.params, "wall_s": wall, "code": code})
    return wall


def execute(
    runs: list[RunSpec],
    root: str | Path,
    configs_dir: str | Path,
    workers: int | None = None,
    echo: bool = True,
    executor: str = "local",
    address: str | None = None,
) -> dict[str, str]:
    """Execute ``runs`` (skipping finished ones); return key -> status.

    A run set with a folder made with other settings than its run has now is refused before
    any run starts (``ConfigError``, see :func:`~sb3_tsc.reproduce.saved.check_settings`).

    Parameters
    ----------
    runs:
        The run set, in submission order; a run starts once the runs it ``needs`` have finished.
    root:
        Results root; each run writes only ``root/<key>/``.
    configs_dir:
        Folder of the training configurations the runs name.
    workers:
        Runs at a time (default: one per core locally, the cluster's CPUs on Ray).
    echo:
        Print one line per finished, failed or skipped run.
    executor:
        ``local`` (processes on this machine) or ``ray``.
    address:
        Ray cluster address (``executor='ray'`` only; default: start a local Ray instance).
    """
    root = Path(absolute_root(root))
    schedule = Schedule(runs, root, echo, Path(configs_dir))
    if not schedule.pending:
        return schedule.status
    backend = make_backend(executor, workers, address)
    try:
        while schedule.pending or schedule.running:
            schedule.skip_blocked()
            schedule.submit_ready(backend, configs_dir)
            if not schedule.running:
                break
            for handle in backend.wait(list(schedule.running)):
                schedule.collect(backend, handle)
    finally:
        backend.close()
    return schedule.status


class Schedule:
    """Which runs are finished, waiting, running, failed or skipped; one line per change.

    Parameters
    ----------
    runs:
        The run set, in submission order.
    root:
        Results root (absolute).
    echo:
        Print one line per finished, failed or skipped run.
    configs_dir:
        Folder of the training configurations (finished trainings are checked against them).
    """

    def __init__(self, runs: list[RunSpec], root: Path, echo: bool, configs_dir: Path | None = None) -> None:
        self.root = root
        self.echo = echo
        self.status: dict[str, str] = {}
        self.pending: dict[str, RunSpec] = {}
        self.running: dict[Any, RunSpec] = {}
        for run in runs:
            # a run whose inputs run again runs again too (needs come before the runs needing them)
            # (generated networks are made again identically, so what uses them stays finished)
            rerun_needs = [k for k in run.needs if k in self.pending and self.pending[k].kind != "network"]
            if run_status(root, run, configs_dir) == FINISHED and not rerun_needs:
                self.status[run.key] = "skipped (finished)"
            else:
                self.pending[run.key] = run
        self.total = len(self.pending)
        self.done_count = 0
        if echo and self.status:
            print(f"{len(self.status)} run(s) already finished, {self.total} to go", flush=True)

    def say(self, text: str) -> None:
        if self.echo:
            print(f"[{self.done_count}/{self.total}] {text}", flush=True)

    def skip_blocked(self) -> None:
        """Skip the runs that need a failed (or skipped) run."""
        for key, run in list(self.pending.items()):
            if any(self.status.get(k, "").startswith(("failed", "skipped (needs")) for k in run.needs):
                self.status[key] = "skipped (needs a failed run)"
                del self.pending[key]
                self.done_count += 1
                self.say(f"skipped {key}: it needs a failed run")

    def submit_ready(self, backend: Any, configs_dir: str | Path) -> None:
        """Start every run whose needs have finished, as long as the backend has a free worker."""
        for key, run in list(self.pending.items()):
            if len(self.running) >= backend.workers:
                break
            if all(self.status.get(k) in ("finished", "skipped (finished)") for k in run.needs):
                self.running[backend.submit(execute_run, run, str(self.root), str(configs_dir))] = run
                del self.pending[key]

    def collect(self, backend: Any, handle: Any) -> None:
        """Record a run that ended: finished, or failed (its ``run.json`` says why)."""
        run = self.running.pop(handle)
        self.done_count += 1
        try:
            wall = backend.result(handle)
            self.status[run.key] = "finished"
            self.say(f"finished {run.key} ({wall:.0f} s)")
        except Exception as exc:  # a failed run is reported; the others go on
            self.status[run.key] = f"failed: {exc}"
            marker = self.root / run.key
            marker.mkdir(parents=True, exist_ok=True)
            error = "".join(traceback.format_exception_only(exc)).strip()
            write_json(marker / "run.json", {"status": "failed", "kind": run.kind, "params": run.params, "error": error})
            self.say(f"FAILED {run.key}: {exc}")
