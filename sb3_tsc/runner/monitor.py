"""Per-episode bookkeeping shared by every training mode.

:class:`EpisodeMonitor` is the outermost PettingZoo wrapper of a training env. It gives episode k
the SUMO seed ``episode_seed(seed, k)`` (so a resumed run sees the same demand draws as an
uninterrupted one), records the base env's metrics every control step, sums the rewards the
agents learn from, and hands a summary to ``on_episode_end`` when the time limit is reached.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseParallelWrapper

from sb3_tsc.metrics import EpisodeRecorder


def episode_seed(seed: int, episode: int) -> int:
    """The SUMO seed of training episode ``episode`` of a run seeded with ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1)[0] % (2**31 - 1))


class EpisodeMonitor(BaseParallelWrapper):
    """Seeds episodes, records metrics and reports each finished episode.

    Parameters
    ----------
    env:
        The (scheme-wrapped) training env.
    seed:
        Run seed.
    first_episode:
        Index of the next episode (non-zero when resuming).
    on_episode_end:
        Called with the episode summary when an episode ends.
    """

    def __init__(
        self,
        env: ParallelEnv,
        seed: int,
        first_episode: int = 0,
        on_episode_end: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        super().__init__(env)
        self.seed = seed
        self.episode = first_episode
        self.on_episode_end = on_episode_end
        self.recorder: EpisodeRecorder | None = None
        self.reward_sum = 0.0
        self.last_summary: dict[str, Any] | None = None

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
            summary = self.recorder.summary()
            summary["episode"] = self.episode
            summary["sumo_seed"] = base.episode_seed
            summary["reward_sum"] = self.reward_sum
            self.last_summary = summary
            self.episode += 1
            if self.on_episode_end is not None:
                self.on_episode_end(summary)
        return obs, rewards, terms, truncs, infos
