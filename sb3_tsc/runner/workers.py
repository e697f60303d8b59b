"""Simulation worker processes: K training envs stepping in parallel for one set of learners.

libsumo runs one simulation per process, so each worker is a spawned process that owns one
training env stack (its own SUMO, its own ``sumo/`` folder) and answers three commands over a
pipe: ``reset`` (start training episode k, seeded as in a single-process run), ``step`` (apply the
agents' actions, return the :class:`~sb3_tsc.runner.simulations.SimStep`) and ``close``.
Observations and actions are a few hundred floats per step, so a pipe round trip is cheap next to
SUMO's step. :class:`WorkerSimulations` has the interface of
:mod:`sb3_tsc.runner.simulations`.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.errors import ConfigError, WorkerError
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.simulations import SimStep, stack_reset, stack_step


def serve(conn, config_dict: dict[str, Any], work_dir: str, scenario: Any, factory: EnvFactory) -> None:
    """Worker process: build the training env, then answer commands until ``close``."""
    stack = None
    try:
        stack = factory.training(TrainConfig.from_dict(config_dict), Path(work_dir), scenario)
        conn.send(("ready", stack.spaces()))
        while True:
            command, arg = conn.recv()
            if command == "reset":
                conn.send(("ok", stack_reset(stack, arg)))
            elif command == "step":
                conn.send(("ok", stack_step(stack, arg)))
            elif command == "close":
                break
    except (EOFError, KeyboardInterrupt):
        pass  # the learners' process has gone; just stop
    except Exception as exc:  # reported to the learners' process, which raises it
        # a bad setting or input is raised there as itself, with its own one-line message
        payload = exc if isinstance(exc, ConfigError) else f"{type(exc).__name__}: {exc}"
        try:
            try:
                conn.send(("error", payload))
            except (pickle.PicklingError, TypeError, AttributeError):  # an error that does not pickle: its text
                conn.send(("error", f"{type(exc).__name__}: {exc}"))
        except OSError:
            pass  # the learners' process has gone
    finally:
        if stack is not None:
            stack.close()
        conn.close()


class WorkerSimulations:
    """K worker processes, stepped together; worker k simulates in ``run_dir/workers/<k>/sumo``.

    Parameters
    ----------
    config:
        The training configuration (each worker builds its env from it).
    run_dir:
        Run folder.
    count:
        Number of workers K.
    scenario:
        What to simulate (default: the run's grid with its train demand).
    factory:
        Builds each worker's env stack (it must be picklable).
    """

    overlaps = True

    def __init__(self, config: TrainConfig, run_dir: Path, count: int, scenario: Any = None, factory: EnvFactory | None = None) -> None:
        ctx = mp.get_context("spawn")
        factory = factory or EnvFactory()
        self._conns = []
        self._procs = []
        for k in range(count):
            parent, child = ctx.Pipe()
            work_dir = str(Path(run_dir) / "workers" / str(k))
            proc = ctx.Process(target=serve, args=(child, config.to_dict(), work_dir, scenario, factory), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        self._spaces = [self._receive(k) for k in range(count)][0]

    @property
    def count(self) -> int:
        return len(self._conns)

    def spaces(self) -> dict[str, tuple[Any, Any]]:
        return self._spaces

    def _receive(self, k: int) -> Any:
        try:
            status, payload = self._conns[k].recv()
        except (EOFError, OSError):
            self._procs[k].join(timeout=5.0)
            raise WorkerError(
                f"simulation worker {k} exited unexpectedly (exit code {self._procs[k].exitcode}); "
                "the run's last complete episode is kept: continue with train --resume"
            ) from None
        if status == "error":
            if isinstance(payload, ConfigError):
                raise payload
            raise WorkerError(f"simulation worker {k} failed: {payload}; the run's last complete episode is kept: fix the cause, then train --resume")
        return payload

    def reset(self, episodes: list[int]) -> list[dict[str, np.ndarray]]:
        """Start training episode ``episodes[k]`` on worker k; return each worker's observations."""
        for conn, episode in zip(self._conns, episodes, strict=True):
            conn.send(("reset", int(episode)))
        return [self._receive(k) for k in range(self.count)]

    def step_async(self, actions: list[dict[str, int]]) -> None:
        """Send every worker its agents' actions; the workers step while the caller goes on."""
        for conn, acts in zip(self._conns, actions, strict=True):
            conn.send(("step", acts))

    def step_wait(self) -> list[SimStep]:
        return [self._receive(k) for k in range(self.count)]

    def release(self) -> None:
        """Nothing runs in this process: the workers own their simulations."""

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
