"""The simulations that feed the lockstep learners: one training env in this process, or K workers.

Both implement the same small interface, which is all the lockstep loop knows of them:

    count                      K, the episodes simulated at once
    overlaps                   True when ``step_async`` returns before the step is simulated
    spaces()                   agent -> (observation space, action space) of the learners
    reset(episodes)            start training episode ``episodes[k]`` on simulation k
    step_async(actions)        hand every simulation its agents' actions
    step_wait()                one :class:`SimStep` per simulation
    release()                  stop any simulation running in this process until the next reset
    close()

:class:`InProcessSimulation` is the single env of a one-process run (libsumo allows one
simulation per process); :class:`~sb3_tsc.runner.workers.WorkerSimulations` runs K processes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.envs import EnvFactory, TrainingStack
from sb3_tsc.runner.monitor import episode_summary


@dataclass
class SimStep:
    """One control step of one simulation: the transition's second half and the episode's state."""

    observations: dict[str, np.ndarray]
    rewards: dict[str, float]
    terminations: dict[str, bool]
    truncations: dict[str, bool]
    elapsed_s: float
    avg_delay_s: float
    summary: dict[str, Any] | None  # set on the episode's last step
    had_choice: dict[str, bool] | None = None  # the request of this step decided it (an env that says)
    decision: dict[str, bool] | None = None  # the agent has a choice at the new observation


def stack_step(stack: TrainingStack, actions: dict[str, int]) -> SimStep:
    """Step a training stack once."""
    obs, rewards, terms, truncs, infos = stack.top.step(actions)
    base = stack.base
    had_choice = decision = None
    if all("had_choice" in infos.get(a, {}) for a in rewards):
        had_choice = {a: infos[a]["had_choice"] for a in rewards}
        decision = {a: infos[a]["decision"] for a in rewards}
    return SimStep(obs, rewards, terms, truncs, base.elapsed_s, base.step_metrics["avg_delay_s"], episode_summary(infos), had_choice, decision)


def stack_reset(stack: TrainingStack, episode: int) -> dict[str, np.ndarray]:
    """Start training episode ``episode`` (its seed follows from the index) and return the observations."""
    stack.monitor.episode = episode
    obs, _infos = stack.top.reset()
    return obs


class InProcessSimulation:
    """The training env of a one-process run, stepped when its results are asked for.

    Parameters
    ----------
    config:
        The training configuration.
    run_dir:
        Run folder (SUMO works in ``run_dir/sumo``).
    scenario:
        What to simulate (default: the run's grid with its train demand).
    factory:
        Builds the env stack.
    """

    count = 1
    overlaps = False

    def __init__(self, config: TrainConfig, run_dir: Path, scenario: Any = None, factory: EnvFactory | None = None) -> None:
        self.stack = (factory or EnvFactory()).training(config, run_dir, scenario)
        self._actions: dict[str, int] | None = None

    def spaces(self) -> dict[str, tuple[Any, Any]]:
        return self.stack.spaces()

    def reset(self, episodes: list[int]) -> list[dict[str, np.ndarray]]:
        (episode,) = episodes
        return [stack_reset(self.stack, episode)]

    def step_async(self, actions: list[dict[str, int]]) -> None:
        (self._actions,) = actions

    def step_wait(self) -> list[SimStep]:
        return [stack_step(self.stack, self._actions)]

    def release(self) -> None:
        self.stack.close()  # the next reset starts SUMO again, as every reset does

    def close(self) -> None:
        self.stack.close()
