"""The memory section: peak RSS of a training episode whose replay buffers are all full, and the
env's resident memory as an episode goes on."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from sb3_tsc.benchmark.settings import thesis_config
from sb3_tsc.benchmark.timing import current_rss_mb, in_child, peak_rss_mb


def fill_buffer(learner, rng) -> int:
    """Fill a learner's replay buffer to capacity with valid random transitions; return its bytes."""
    import numpy as np

    buffer = learner.replay_buffer
    n = buffer.buffer_size
    buffer.observations[:] = rng.random(buffer.observations.shape, dtype=np.float32)
    buffer.next_observations[:] = rng.random(buffer.next_observations.shape, dtype=np.float32)
    buffer.actions[:] = rng.integers(0, learner.action_space.n, buffer.actions.shape)
    buffer.rewards[:] = rng.normal(size=buffer.rewards.shape).astype(np.float32)
    buffer.dones[:] = 0.0
    buffer.timeouts[:] = 0.0
    buffer.full, buffer.pos = True, 0
    buffer.tree.update(np.arange(n), np.ones(n))
    learner.num_timesteps = n  # past learning_starts: the episode learns from the full buffer
    return sum(getattr(buffer, k).nbytes for k in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"))


def training_with_full_buffers(seconds: float, seed: int, work: str) -> dict[str, float]:
    """Child process: one S2R2L training episode (thesis config) whose 16 buffers start full."""
    import numpy as np
    import torch

    torch.set_num_threads(1)
    from sb3_tsc.learners import make_learner
    from sb3_tsc.runner import train

    rng = np.random.default_rng(seed)
    sizes: list[int] = []

    def make_full_learner(*args, **kwargs):
        learner = make_learner(*args, **kwargs)
        sizes.append(fill_buffer(learner, rng))
        return learner

    config = thesis_config(seconds, seed)
    t0 = time.perf_counter()
    train(config, Path(work) / "full-buffers", progress=False, echo=False, learner_factory=make_full_learner)
    return {"wall_s": time.perf_counter() - t0, "buffer_mb": sum(sizes) / 2**20, "learners": len(sizes), "capacity": config.learner.buffer_size, "rss_mb": peak_rss_mb()}


def env_memory_growth(seconds: float, seed: int, work: str) -> dict[str, Any]:
    """Child process: the thesis grid's test demand under Max Pressure for ``seconds``; resident
    memory every 1000 simulated s (SUMO keeps what it builds for vehicles and routes)."""
    from sb3_tsc.controllers import MaxPressure
    from sb3_tsc.env import EnvConfig
    from sb3_tsc.runner import ScenarioConfig, make_env

    env = make_env(ScenarioConfig(demand="test").build(), EnvConfig(episode_s=seconds, seed=seed), work_dir=Path(work) / "growth")
    controller = MaxPressure()
    env.reset(seed=seed)
    controller.reset(env)
    samples: list[tuple[float, float]] = []
    while env.agents:
        env.step(controller.act(env))
        if env.elapsed_s % 1000.0 < env.config.timing.control_step_s:
            samples.append((env.elapsed_s, current_rss_mb()))
    env.close()
    return {"samples": samples, "rss_mb": peak_rss_mb()}


def section_memory(seconds: float, seed: int) -> None:
    """Print the memory section: the full-buffer training episode, then the env alone."""
    print(f"\n== memory: S2R2L training episode of {seconds:g} s, thesis config, every replay buffer full")
    with tempfile.TemporaryDirectory() as work:
        r = in_child(training_with_full_buffers, seconds, seed, work)
    verdict = "met" if r["rss_mb"] < 2048 else "MISSED"
    print(
        f"{r['learners']} learners x {r['capacity']:.0f} transitions: buffers {r['buffer_mb']:.0f} MB, "
        f"peak RSS of the training process {r['rss_mb']:.0f} MB (target < 2048 MB: {verdict}), {r['wall_s']:.0f} s wall"
    )
    with tempfile.TemporaryDirectory() as work:
        g = in_child(env_memory_growth, seconds, seed, work)
    (t0, m0), (t1, m1) = g["samples"][0], g["samples"][-1]
    print(
        f"the env alone, thesis grid test demand, Max Pressure, {seconds:g} s: resident {m0:.0f} MB at {t0:.0f} s, "
        f"{m1:.0f} MB at {t1:.0f} s ({1000 * (m1 - m0) / max(t1 - t0, 1):.1f} MB per 1000 simulated s), peak {g['rss_mb']:.0f} MB"
    )
