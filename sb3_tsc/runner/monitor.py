"""Per-episode bookkeeping shared by every training mode.

:class:`EpisodeMonitor` sits on the scheme wrapper of a training env. It gives episode k the SUMO
seed ``episode_seed(seed, k)`` (so a resumed run sees the same demand draws as an uninterrupted
one), records the base env's metrics every control step, sums the rewards the agents learn from,
and at the time limit puts the episode's summary into every agent's ``infos`` under
``"episode_summary"``, as SB3's ``Monitor`` reports ``"episode"``. Whatever drives the env (the
lockstep runner, a simulation worker, SB3's ``learn`` through SuperSuit's vector env) reads it
there with :func:`episode_summary`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from sb3_tsc.metrics import EpisodeRecorder

SUMMARY_KEY = "episode_summary"


def episode_seed(seed: int, episode: int) -> int:
    """The SUMO seed of training episode ``episode`` of a run seeded with ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1)[0] % (2**31 - 1))


def episode_summary(infos: Any) -> dict[str, Any] | None:
    """The summary a monitor left in ``infos`` (a dict per agent, or a list per sub-env), or None."""
    values = infos.values() if isinstance(infos, dict) else infos
    for info in values:
        if isinstance(info, dict) and SUMMARY_KEY in info:
            return info[SUMMARY_KEY]
    return None


class EpisodeMonitor(BaseParallelWrapper):
    """Seeds episodes, records metrics and reports each finished episode in ``infos``.

    Parameters
    ----------
    env:
        The (scheme-wrapped) training env.
    seed:
        Run seed.
    first_episode:
        Index of the next episode (non-zero when resuming); the next ``reset`` starts it.
    """

    def __init__(self, env: ParallelEnv, seed: int, first_episode: int = 0) -> None:
        super().__init__(env)
        self.seed = seed
        self.episode = first_episode
        self.recorder: EpisodeRecorder | None = None
        self.reward_sum = 0.0

    def reset(self, seed=None, options=None):
        # the episode index decides the seed; a seed passed in by a vector wrapper is ignored
        obs, infos = self.env.reset(seed=episode_seed(self.seed, self.episode), options=options)
        self.recorder = EpisodeRecorder(self.env.unwrapped.possible_agents)
        self.reward_sum = 0.0
        return obs, infos

    def step(self, actions):
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        base = self.env.unwrapped
        self.recorder.record(base.step_metrics)
        self.reward_sum += float(sum(rewards.values()))
        if not base.agents:
            summary = self.recorder.summary(begin_s=base.begin_s)
            summary["episode"] = self.episode
            summary["sumo_seed"] = base.episode_seed
            summary["reward_sum"] = self.reward_sum
            self.episode += 1
            for agent in rewards:
                infos.setdefault(agent, {})[SUMMARY_KEY] = summary
        return obs, rewards, terms, truncs, infos
