"""The parallel and cluster sections: a sweep of independent runs on local worker processes and on
a two-node Ray cluster on this machine, and training with one and two simulation workers."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from sb3_tsc.benchmark.settings import CONFIGS, thesis_config
from sb3_tsc.benchmark.timing import in_child

RAY_PORT = 6399


def sweep_wall(workers: int | None, runs: int, seconds: float, root: Path, executor: str = "local", address: str | None = None) -> float:
    """Wall time of a sweep of ``runs`` Max Pressure runs (seeds 0 to runs - 1) in ``root``."""
    from sb3_tsc.reproduce import RunSpec, execute

    specs = [RunSpec(f"sweep/seed{s}", "controller", {"controller": "max-pressure", "seconds": seconds, "seed": s}) for s in range(runs)]
    t0 = time.perf_counter()
    status = execute(specs, root, CONFIGS, workers=workers, echo=False, executor=executor, address=address)
    wall = time.perf_counter() - t0
    if set(status.values()) != {"finished"}:
        raise RuntimeError(f"sweep failed: {status}")
    return wall


def training_throughput(k: int, episodes: int, seconds: float, seed: int, work: str) -> dict[str, float]:
    """Child process: S2R2L training (thesis config) with K simulation workers."""
    import torch

    torch.set_num_threads(1)
    from sb3_tsc.runner import train

    config = thesis_config(seconds, seed).with_overrides(episodes=episodes, sim_workers=k)
    t0 = time.perf_counter()
    train(config, Path(work) / f"k{k}", progress=False, echo=False)
    return {"wall_s": time.perf_counter() - t0, "transitions": episodes * config.control_steps_per_episode}


def section_parallel(runs: int, sweep_seconds: float, train_episodes: int, train_seconds: float, seed: int) -> None:
    """Print the parallel section: the sweep on 1 and 2 workers, training with K = 1 and K = 2."""
    import os

    print(f"\n== parallel ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as work:
        walls = {w: sweep_wall(w, runs, sweep_seconds, Path(work) / f"w{w}") for w in (1, 2)}
    print(
        f"sweep of {runs} Max Pressure runs of {sweep_seconds:g} s: 1 worker {walls[1]:.1f} s, 2 workers {walls[2]:.1f} s "
        f"-> {walls[1] / walls[2]:.2f}x runs per hour (target >= 1.8x)"
    )
    with tempfile.TemporaryDirectory() as work:
        r = {k: in_child(training_throughput, k, train_episodes, train_seconds, seed, work) for k in (1, 2)}
    rates = {k: v["transitions"] / v["wall_s"] for k, v in r.items()}
    print(
        f"S2R2L training, {train_episodes} episodes of {train_seconds:g} s: K=1 {r[1]['wall_s']:.1f} s "
        f"({rates[1]:.0f} control steps/s), K=2 {r[2]['wall_s']:.1f} s ({rates[2]:.0f} control steps/s) -> {rates[2] / rates[1]:.2f}x"
    )


def ray_cli(*args: str) -> None:
    """Run this environment's ``ray`` command; a failure raises with its last line of stderr."""
    import os
    import subprocess

    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    proc = subprocess.run([str(Path(sys.executable).parent / "ray"), *args], capture_output=True, text=True, env=env, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"ray {' '.join(args)} failed: {proc.stderr.strip().splitlines()[-1:]}")


def section_cluster(runs: int, sweep_seconds: float) -> None:
    """A two-node Ray cluster on this machine (a head and a second node joined to it, one CPU
    each): the same sweep on one local worker and sent to the cluster with ``--address``."""
    address = f"127.0.0.1:{RAY_PORT}"
    print(f"\n== cluster: Ray head + 1 joined node on 127.0.0.1 (1 CPU each), sweep of {runs} Max Pressure runs of {sweep_seconds:g} s")
    with tempfile.TemporaryDirectory() as work:
        one = sweep_wall(1, runs, sweep_seconds, Path(work) / "local")
        ray_cli("start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(RAY_PORT), "--num-cpus", "1", "--include-dashboard", "false", "--disable-usage-stats")
        try:
            ray_cli("start", "--address", address, "--node-ip-address", "127.0.0.1", "--num-cpus", "1", "--disable-usage-stats")
            cluster = sweep_wall(None, runs, sweep_seconds, Path(work) / "cluster", executor="ray", address=address)
        finally:
            ray_cli("stop")
    print(f"1 local worker {one:.1f} s, the 2-node cluster {cluster:.1f} s -> {one / cluster:.2f}x; both nodes stopped")
