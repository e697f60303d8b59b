"""What a run set is made of: a scale (episode lengths, episodes, seeds) and its runs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Scale:
    """Episode lengths, episode count and seeds of a scale."""

    name: str
    train_episode_s: float
    train_episodes: int
    eval_episode_s: float
    seeds: tuple[int, ...]

    def describe(self) -> str:
        return (
            f"scale '{self.name}': {self.train_episodes} training episodes of {self.train_episode_s:g} s "
            f"(train demand), evaluation episodes of {self.eval_episode_s:g} s (test demand), "
            f"seeds [{', '.join(str(s) for s in self.seeds)}]"
        )


@dataclass(frozen=True)
class RunSpec:
    """One run of an experiment.

    ``key`` is its folder relative to the results root; ``kind`` is ``train`` (a training run),
    ``evaluate`` (greedy evaluation of the training run ``params['checkpoint']``), ``controller``
    (a rule-based controller), ``fine-tune`` (policies of ``params['checkpoint']`` fine-tuned
    for a "real" scenario, :mod:`sb3_tsc.reproduce.sim2real`) or ``network`` (a network and its random trips made with SUMO's
    tools); ``needs`` lists the keys that must finish first.
    """

    key: str
    kind: str
    params: dict[str, Any] = field(hash=False)
    needs: tuple[str, ...] = ()
