"""Episodes of policies recorded decision by decision, in "real" or in simulation.

:class:`DecisionRecorder` sits on top of the scheme wrapper and keeps, per agent, every decision
(a step whose request decides the next stage): what the agent saw and chose, the acting policy's
log-probability, and the discounted reward until its next decision. :func:`play` runs one
recorded episode of SB3 policies (actions drawn with a generator seeded by the episode's seed, or
the most likely ones); :func:`simulate` runs several, one after the other or in worker processes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch as th
from pettingzoo.utils.wrappers import BaseParallelWrapper

from sb3_tsc.learners import draw_action
from sb3_tsc.learners.importance import discounted_returns
from sb3_tsc.runner.config import TrainConfig
from sb3_tsc.runner.envs import EnvFactory
from sb3_tsc.runner.evaluation import run_episode


@dataclass
class Decisions:
    """One agent's decisions in one episode: what it saw and chose, the acting policy's
    log-probability, the discounted reward until its next decision and the discount to it."""

    obs: list[np.ndarray] = field(default_factory=list)
    actions: list[int] = field(default_factory=list)
    log_prob: list[float] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    discounts: list[float] = field(default_factory=list)

    def returns(self) -> np.ndarray:
        return discounted_returns(self.rewards, self.discounts)

    def extend(self, other: "Decisions") -> None:
        for name in ("obs", "actions", "log_prob", "rewards", "discounts"):
            getattr(self, name).extend(getattr(other, name))


class DecisionRecorder(BaseParallelWrapper):
    """Records every agent's decisions (steps where its request decides the next stage).

    Parameters
    ----------
    env:
        The scheme-wrapped env (rewards as the learners see them).
    gamma:
        Discount per control step.
    log_probs:
        Filled by the acting function with each agent's log-probability of its last action.
    """

    def __init__(self, env: Any, gamma: float, log_probs: dict[str, float]) -> None:
        super().__init__(env)
        self.gamma = gamma
        self.log_probs = log_probs
        self.decisions: dict[str, Decisions] = {}

    def reset(self, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        self.decisions = {a: Decisions() for a in self.env.possible_agents}
        self._obs, self._deciding = obs, {a: bool(infos[a].get("decision", True)) for a in obs}
        self._open: dict[str, float] = {}  # agent -> discount of its open decision's next reward
        return obs, infos

    def step(self, actions):
        for a, deciding in self._deciding.items():
            if deciding and a in actions:
                d = self.decisions[a]
                if a in self._open:
                    d.discounts[-1] = self._open[a]  # gamma ** (control steps to this decision)
                d.obs.append(np.asarray(self._obs[a]))
                d.actions.append(int(actions[a]))
                d.log_prob.append(float(self.log_probs.get(a, 0.0)))
                d.rewards.append(0.0)
                d.discounts.append(0.0)
                self._open[a] = 1.0
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        for a, weight in self._open.items():
            self.decisions[a].rewards[-1] += weight * float(rewards.get(a, 0.0))
            self._open[a] = weight * self.gamma
        self._obs = obs
        self._deciding = {a: bool(infos[a].get("decision", True)) for a in obs}
        return obs, rewards, terms, truncs, infos


def acting(policies: dict[str, Any], generator: th.Generator | None, log_probs: dict[str, float]) -> Callable[[dict[str, np.ndarray]], dict[str, int]]:
    """Observations -> each agent's action from its SB3 policy, drawn with ``generator`` (None:
    the most likely action), keeping the log-probability of each action in ``log_probs``."""

    def choose(obs: dict[str, np.ndarray]) -> dict[str, int]:
        actions = {}
        with th.no_grad():
            for a, o in obs.items():
                probs = policies[a].get_distribution(th.as_tensor(o, dtype=th.float32)[None]).distribution.probs[0]
                action = draw_action(probs, generator)
                log_probs[a] = float(th.log(probs[action]))
                actions[a] = action
        return actions

    return choose


def play(
    policies: dict[str, Any],
    train_cfg: TrainConfig,
    scenario: Any,
    env_cfg: Any,
    out: Path,
    label: str,
    seed: int,
    sampled: bool,
    gamma: float,
    factory: EnvFactory,
) -> tuple[dict[str, Any], dict[str, Decisions]]:
    """One recorded episode of the policies in ``scenario``: its summary and every agent's
    decisions. ``sampled``: actions drawn with a generator seeded by ``seed``; else the most likely."""
    out.mkdir(parents=True, exist_ok=True)
    log_probs: dict[str, float] = {}
    env = DecisionRecorder(factory.evaluation(train_cfg, scenario, env_cfg, out / "sumo"), gamma, log_probs)
    generator = th.Generator().manual_seed(int(seed)) if sampled else None
    summary = run_episode(env, acting(policies, generator, log_probs), label, out, {"controller": label, "seed": seed}, seed, progress=False)
    return summary, env.decisions


def _simulated_episode(policies: dict[str, Any], train_cfg: TrainConfig, scenario: Any, env_cfg: Any, out: Path, seed: int, gamma: float, factory: EnvFactory) -> dict[str, Decisions]:
    """One simulated data episode (in a worker process when several run at once)."""
    th.set_num_threads(1)
    return play(policies, train_cfg, scenario, env_cfg, out, "simulated episode", seed, True, gamma, factory)[1]


def simulate(
    policies: dict[str, Any], train_cfg: TrainConfig, scenario: Any, env_cfg: Any, jobs: list[tuple[Path, int]], gamma: float, workers: int, factory: EnvFactory
) -> list[dict[str, Decisions]]:
    """The decisions of the simulated episodes ``jobs`` (folder, seed), in their order: one after
    the other, or ``workers`` at a time in fresh processes (one SUMO each). Every episode draws
    from its own seeded generator, so both give the same decisions."""
    if workers == 1 or len(jobs) == 1:
        return [_simulated_episode(policies, train_cfg, scenario, env_cfg, out, seed, gamma, factory) for out, seed in jobs]
    import concurrent.futures as cf
    import multiprocessing as mp

    with cf.ProcessPoolExecutor(min(workers, len(jobs)), mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(_simulated_episode, policies, train_cfg, scenario, env_cfg, out, seed, gamma, factory) for out, seed in jobs]
        return [f.result() for f in futures]
