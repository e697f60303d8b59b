"""Simulation worker processes: K training envs stepping in parallel for one set of learners.

libsumo runs one simulation per process, so each worker is a spawned process that owns one
scheme-wrapped training env (its own SUMO, its own ``sumo/`` folder) and answers three commands
over a pipe: ``reset`` (start training episode k, seeded ``episode_seed(seed, k)`` as in a
single-process run), ``step`` (apply the agents' actions, return the transition) and ``close``.
Observations and actions are a few hundred floats per step, so a pipe round trip is cheap next to
SUMO's step.
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.errors import EpisodeError


@dataclass
class WorkerStep:
    """One control step of one worker: the transition's second half and the episode's state."""

    observations: dict[str, np.ndarray]
    rewards: dict[str, float]
    terminations: dict[str, bool]
    truncations: dict[str, bool]
    time_s: float
    avg_delay_s: float
    summary: dict[str, Any] | None  # set on the episode's last step


def _serve(conn, config_dict: dict[str, Any], work_dir: str, scenario: Any) -> None:
    """Worker process: build the training env, then answer commands until ``close``."""
    from sb3_tsc.runner.config import TrainConfig
    from sb3_tsc.runner.monitor import EpisodeMonitor
    from sb3_tsc.runner.train import _scaled, make_training_env

    env = None
    try:
        config = TrainConfig.from_dict(config_dict)
        base, scheme_env = make_training_env(config, Path(work_dir), config.train_demand, scenario=scenario)
        monitor = EpisodeMonitor(scheme_env, config.seed)
        env = _scaled(monitor, config)
        conn.send(("ready", None))
        while True:
            command, arg = conn.recv()
            if command == "reset":
                monitor.episode = arg
                obs, _infos = env.reset()
                conn.send(("ok", obs))
            elif command == "step":
                obs, rewards, terms, truncs, _infos = env.step(arg)
                done = not base.agents
                step = WorkerStep(obs, rewards, terms, truncs, base.time_s, base.step_metrics["avg_delay_s"], monitor.last_summary if done else None)
                conn.send(("ok", step))
            elif command == "close":
                break
    except (EOFError, KeyboardInterrupt):
        pass  # the learners' process has gone; just stop
    except Exception as exc:  # reported to the learners' process, which raises it
        try:
            conn.send(("error", f"{type(exc).__name__}: {exc}"))
        except OSError:
            pass
    finally:
        if env is not None:
            env.close()
        conn.close()


class SimulationWorkers:
    """K worker processes, stepped together.

    Parameters
    ----------
    config:
        The training configuration (each worker builds its env from it).
    run_dir:
        Run folder; worker k simulates in ``run_dir/workers/<k>/sumo``.
    count:
        Number of workers K.
    scenario:
        The scenario to simulate (default: the built-in grid with the train demand).
    """

    def __init__(self, config: Any, run_dir: Path, count: int, scenario: Any = None) -> None:
        ctx = mp.get_context("spawn")
        self._conns = []
        self._procs = []
        for k in range(count):
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, config.to_dict(), str(Path(run_dir) / "workers" / str(k)), scenario), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        for k in range(count):
            self._receive(k)

    def __len__(self) -> int:
        return len(self._conns)

    def _receive(self, k: int) -> Any:
        try:
            status, payload = self._conns[k].recv()
        except EOFError:
            raise EpisodeError(f"simulation worker {k} exited unexpectedly (exit code {self._procs[k].exitcode})") from None
        if status == "error":
            raise EpisodeError(f"simulation worker {k} failed: {payload}")
        return payload

    def reset(self, episodes: list[int]) -> list[dict[str, np.ndarray]]:
        """Start training episode ``episodes[k]`` on worker k; return each worker's observations."""
        for conn, episode in zip(self._conns, episodes, strict=True):
            conn.send(("reset", int(episode)))
        return [self._receive(k) for k in range(len(self))]

    def step_async(self, actions: list[dict[str, int]]) -> None:
        """Send every worker its agents' actions; the workers step while the caller goes on."""
        for conn, acts in zip(self._conns, actions, strict=True):
            conn.send(("step", acts))

    def step_wait(self) -> list[WorkerStep]:
        return [self._receive(k) for k in range(len(self))]

    def close(self) -> None:
        for conn in self._conns:
            try:
                conn.send(("close", None))
            except OSError:
                pass
        for proc in self._procs:
            proc.join(timeout=30)
            if proc.is_alive():
                proc.terminate()
        for conn in self._conns:
            conn.close()
