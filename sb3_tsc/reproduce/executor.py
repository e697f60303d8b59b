"""Run a set of runs in parallel, each writing only its own folder.

Every run executes in a fresh process (libsumo allows one simulation per process), on this
machine or on a Ray cluster (see :mod:`sb3_tsc.reproduce.backends`), as many at a time as there
are workers. A finished run leaves ``run.json`` with ``"status": "finished"`` and is
skipped next time; an interrupted training resumes from its last checkpoint; a failed run is
reported, the runs that need it are skipped, and all others go on.
"""

from __future__ import annotations

import json
import time
import traceback
from pathlib import Path
from typing import Any

from sb3_tsc.env import EnvConfig
from sb3_tsc.metrics import write_json
from sb3_tsc.reproduce.backends import absolute_root, make_backend
from sb3_tsc.reproduce.runsets import RunSpec
from sb3_tsc.runner import EvalConfig, ScenarioConfig, TrainConfig, checkpoint_config, evaluate, load_config, train
from sb3_tsc.runner.checkpoint import latest_checkpoint

FINISHED = "finished"


def run_status(root: Path, run: RunSpec) -> str | None:
    """``finished``, ``failed`` or None (not run, or interrupted)."""
    marker = Path(root) / run.key / "run.json"
    if not marker.is_file():
        return None
    data = json.loads(marker.read_text())
    if data.get("params") != _jsonable(run.params):
        from sb3_tsc.errors import ConfigError

        raise ConfigError(f"'{marker.parent}' holds a run with other settings; choose another --out or remove it")
    return data.get("status")


def _jsonable(params: dict[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(params))


def run_config(run: RunSpec, root: Path, configs_dir: Path) -> TrainConfig | EvalConfig:
    """The typed configuration of a run of the plan (the runs' own ``params`` stay as declared)."""
    p = run.params
    if run.kind == "train":
        return load_config(Path(configs_dir) / f"{p['config']}.toml").with_overrides(
            scheme=p["scheme"], seed=p["seed"], episodes=p["episodes"], self_weight=p.get("self_weight"), env={"episode_s": p["episode_s"]}
        )
    env: dict[str, Any] = {"episode_s": p["seconds"], "seed": p["seed"]}
    if "max_green_s" in p:
        env["timing"] = {"max_green_s": p["max_green_s"]}
    if run.kind == "evaluate":
        return checkpoint_config(root / p["checkpoint"], demand=p.get("demand", "test"), env=env, record_activations=p.get("record_activations", False))
    if run.kind == "controller":
        return EvalConfig(env=EnvConfig.from_dict(env), scenario=ScenarioConfig(demand=p.get("demand", "test")), controller=p["controller"])
    raise ValueError(f"unknown run kind {run.kind!r}")


def execute_run(run: RunSpec, root: str, configs_dir: str) -> float:
    """Execute one run in this process; return its wall time. Raises on failure."""
    import torch

    torch.set_num_threads(1)
    started = time.perf_counter()
    out = Path(root) / run.key
    if run.kind == "train" and latest_checkpoint(out) is not None:
        train(None, out, resume=True, progress=False, echo=False)
    else:
        config = run_config(run, Path(root), Path(configs_dir))
        if isinstance(config, TrainConfig):
            train(config, out, progress=False, echo=False)
        else:
            evaluate(config, out, progress=False, overwrite=True)
    wall = time.perf_counter() - started
    write_json(out / "run.json", {"status": FINISHED, "kind": run.kind, "params": run.params, "wall_s": wall})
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
    status: dict[str, str] = {}
    pending: dict[str, RunSpec] = {}
    for run in runs:
        if run_status(root, run) == FINISHED:
            status[run.key] = "skipped (finished)"
        else:
            pending[run.key] = run
    total = len(pending)
    if echo and status:
        print(f"{len(status)} run(s) already finished, {total} to go", flush=True)
    if not pending:
        return status
    done_count = 0
    backend = make_backend(executor, workers, address)
    running: dict[Any, RunSpec] = {}

    def ready(run: RunSpec) -> bool:
        return all(status.get(k) in ("finished", "skipped (finished)") for k in run.needs)

    try:
        while pending or running:
            # runs whose needs failed are skipped
            for key, run in list(pending.items()):
                if any(status.get(k, "").startswith(("failed", "skipped (needs")) for k in run.needs):
                    status[key] = "skipped (needs a failed run)"
                    del pending[key]
                    done_count += 1
                    if echo:
                        print(f"[{done_count}/{total}] skipped {key}: it needs a failed run", flush=True)
            for key, run in list(pending.items()):
                if len(running) >= backend.workers:
                    break
                if ready(run):
                    running[backend.submit(execute_run, run, str(root), str(configs_dir))] = run
                    del pending[key]
            if not running:
                break
            for handle in backend.wait(list(running)):
                run = running.pop(handle)
                done_count += 1
                try:
                    wall = backend.result(handle)
                    status[run.key] = "finished"
                    if echo:
                        print(f"[{done_count}/{total}] finished {run.key} ({wall:.0f} s)", flush=True)
                except Exception as exc:  # a failed run is reported; the others go on
                    status[run.key] = f"failed: {exc}"
                    marker = root / run.key
                    marker.mkdir(parents=True, exist_ok=True)
                    write_json(marker / "run.json", {"status": "failed", "kind": run.kind, "params": run.params, "error": "".join(traceback.format_exception_only(exc)).strip()})
                    if echo:
                        print(f"[{done_count}/{total}] FAILED {run.key}: {exc}", flush=True)
    finally:
        backend.close()
    return status
